<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tf2_msgs</name>
  <version>0.36.0</version>
  <description>
    The TFMessage type of ROS 2's tf2_msgs, for set-ups from PyPI wheels, where tf2_msgs is not
    packaged (the Makefile builds it; a ROS install from apt has the real package and never sees
    this folder). Same field names and types, so the same RIHS01 type hash: /tf and /tf_static
    interoperate with RViz, Foxglove and tf2 on other machines.
  </description>
  <maintainer email="maintainers@sensorimotor-prediction.invalid">sensorimotor_prediction maintainers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>geometry_msgs</depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
