<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>sensorimotor_prediction</name>
  <version>0.1.0</version>
  <description>
    Robots that learn from demonstration to predict their own senses and actions: Nav-HTM route
    learning (TurtleBot 2), latency-compensating docking with an Elman predictor and CACLA (NAO),
    and HTM recall and classical conditioning of a tendon-driven arm (Myorobotics), with a
    pybullet sim bridge and MCAP rosbag2 record/replay.
  </description>
  <maintainer email="maintainers@sensorimotor-prediction.invalid">sensorimotor_prediction maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- the package's own messages (sensorimotor_interfaces/, built first by colcon) -->
  <build_depend>sensorimotor_interfaces</build_depend>
  <exec_depend>sensorimotor_interfaces</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-zstandard</exec_depend>
  <!-- Not in rosdep's default keys: installed from requirements.txt (pip). -->
  <!-- numba, pybullet, mcap, mcap-ros2-support, rosbags, threadpoolctl -->

  <test_depend>python3-pytest</test_depend>
  <test_depend>ament_flake8</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
