<?xml version="1.0"?>
<!--
  A TurtleBot 2 stand-in for the pybullet corridor world (sim_bridge/worlds/corridor.py).
  Kobuki-sized differential-drive base: 0.354 m diameter, two drive wheels of radius 0.035 m
  0.230 m apart, a front and a rear caster (frictionless spheres on the base), three plates on
  standoffs and a Kinect-like RGB-D camera on top whose optical centre is at 0.45 m above the
  floor straight above the base centre (the camera looks along the camera link's +x axis).
  The base_link frame sits on the floor under the base centre (x forward, y left, z up, REP 103);
  every inertial origin lies on the base's vertical axis so the pose pybullet reports for the
  base (its centre of mass) has the same x, y and yaw as base_link.
  Written for this project; the dimensions follow the Kobuki/TurtleBot 2 data sheets.
-->
<robot name="turtlebot2">
  <material name="kobuki_grey"><color rgba="0.15 0.15 0.16 1"/></material>
  <material name="plate_black"><color rgba="0.08 0.08 0.08 1"/></material>
  <material name="standoff_silver"><color rgba="0.7 0.7 0.72 1"/></material>
  <material name="wheel_black"><color rgba="0.05 0.05 0.05 1"/></material>
  <material name="kinect_black"><color rgba="0.1 0.1 0.1 1"/></material>

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.09" rpy="0 0 0"/>
      <mass value="5.2"/>
      <inertia ixx="0.07" ixy="0" ixz="0" iyy="0.07" iyz="0" izz="0.08"/>
    </inertial>
    <!-- Kobuki body: z 0.020 .. 0.095 -->
    <visual>
      <origin xyz="0 0 0.0575" rpy="0 0 0"/>
      <geometry><cylinder radius="0.177" length="0.075"/></geometry>
      <material name="kobuki_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0575" rpy="0 0 0"/>
      <geometry><cylinder radius="0.177" length="0.075"/></geometry>
    </collision>
    <!-- front and rear casters (friction set to zero by the world); they clear the floor by
         1 mm when the base is level, so the weight stays on the drive wheels (the Kobuki's
         wheel suspension does this) and the base rocks onto a caster by at most 0.5 deg -->
    <collision>
      <origin xyz="0.115 0 0.0185" rpy="0 0 0"/>
      <geometry><sphere radius="0.0175"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.115 0 0.0185" rpy="0 0 0"/>
      <geometry><sphere radius="0.0175"/></geometry>
    </collision>
    <!-- plates of the TurtleBot 2 stack -->
    <visual>
      <origin xyz="0 0 0.150" rpy="0 0 0"/>
      <geometry><cylinder radius="0.165" length="0.006"/></geometry>
      <material name="plate_black"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.270" rpy="0 0 0"/>
      <geometry><cylinder radius="0.165" length="0.006"/></geometry>
      <material name="plate_black"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.405" rpy="0 0 0"/>
      <geometry><cylinder radius="0.165" length="0.006"/></geometry>
      <material name="plate_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.250" rpy="0 0 0"/>
      <geometry><cylinder radius="0.165" length="0.31"/></geometry>
    </collision>
    <!-- standoffs -->
    <visual>
      <origin xyz="0.12 0.1 0.25" rpy="0 0 0"/>
      <geometry><cylinder radius="0.006" length="0.31"/></geometry>
      <material name="standoff_silver"/>
    </visual>
    <visual>
      <origin xyz="0.12 -0.1 0.25" rpy="0 0 0"/>
      <geometry><cylinder radius="0.006" length="0.31"/></geometry>
      <material name="standoff_silver"/>
    </visual>
    <visual>
      <origin xyz="-0.12 0.1 0.25" rpy="0 0 0"/>
      <geometry><cylinder radius="0.006" length="0.31"/></geometry>
      <material name="standoff_silver"/>
    </visual>
    <visual>
      <origin xyz="-0.12 -0.1 0.25" rpy="0 0 0"/>
      <geometry><cylinder radius="0.006" length="0.31"/></geometry>
      <material name="standoff_silver"/>
    </visual>
  </link>

  <link name="wheel_left_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.00005" ixy="0" ixz="0" iyy="0.00009" iyz="0" izz="0.00005"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.035" length="0.021"/></geometry>
      <material name="wheel_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.035" length="0.021"/></geometry>
    </collision>
  </link>
  <joint name="wheel_left_joint" type="continuous">
    <parent link="base_link"/>
    <child link="wheel_left_link"/>
    <origin xyz="0 0.115 0.035" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>

  <link name="wheel_right_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.00005" ixy="0" ixz="0" iyy="0.00009" iyz="0" izz="0.00005"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.035" length="0.021"/></geometry>
      <material name="wheel_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.035" length="0.021"/></geometry>
    </collision>
  </link>
  <joint name="wheel_right_joint" type="continuous">
    <parent link="base_link"/>
    <child link="wheel_right_link"/>
    <origin xyz="0 -0.115 0.035" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>

  <!-- Kinect-like RGB-D camera: 0.28 m wide bar, optical centre at 0.45 m -->
  <link name="camera_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.45"/>
      <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.003"/>
    </inertial>
    <visual>
      <origin xyz="-0.02 0 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.28 0.04"/></geometry>
      <material name="kinect_black"/>
    </visual>
    <collision>
      <origin xyz="-0.02 0 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.28 0.04"/></geometry>
    </collision>
  </link>
  <joint name="camera_joint" type="fixed">
    <parent link="base_link"/>
    <child link="camera_link"/>
    <origin xyz="0 0 0.45" rpy="0 0 0"/>
  </joint>
</robot>
