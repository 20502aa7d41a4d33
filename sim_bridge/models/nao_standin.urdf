<?xml version="1.0"?>
<!--
  NAO-sized walker stand-in for the docking world (sim_bridge/worlds/docking.py).
  Not a NAO model: a kinematic body of NAO's size (about 0.57 m tall, feet 0.16 m x 0.088 m, hips
  0.10 m apart).  The base link is the torso; its origin is 0.30 m above the floor when standing.
  Each foot hangs from the torso on a planar chain (prismatic x, prismatic y, revolute yaw) so the
  world can place it anywhere on the floor with resetJointState: the walk is kinematic (steps are
  applied as pose changes), never simulated dynamically.  The leg is a rigid box on the foot.
  head_camera_link is the top camera: 0.45 m above the floor, 0.062 m ahead of the torso axis,
  x forward (the optical axis before the world's fixed head pitch is applied).
-->
<robot name="nao_standin">
  <material name="body_white"><color rgba="0.92 0.92 0.90 1"/></material>
  <material name="body_grey"><color rgba="0.35 0.36 0.40 1"/></material>
  <material name="eye_dark"><color rgba="0.05 0.05 0.08 1"/></material>

  <link name="torso">
    <inertial><origin xyz="0 0 0"/><mass value="1.05"/>
      <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.002"/></inertial>
    <visual><origin xyz="0 0 0.0"/><geometry><box size="0.09 0.14 0.16"/></geometry>
      <material name="body_white"/></visual>
    <collision><origin xyz="0 0 0.0"/><geometry><box size="0.09 0.14 0.16"/></geometry></collision>
    <!-- arms hanging at the sides, for looks and for the collision check -->
    <visual><origin xyz="0 0.085 -0.02"/><geometry><box size="0.05 0.03 0.2"/></geometry>
      <material name="body_grey"/></visual>
    <visual><origin xyz="0 -0.085 -0.02"/><geometry><box size="0.05 0.03 0.2"/></geometry>
      <material name="body_grey"/></visual>
    <collision><origin xyz="0 0.085 -0.02"/><geometry><box size="0.05 0.03 0.2"/></geometry></collision>
    <collision><origin xyz="0 -0.085 -0.02"/><geometry><box size="0.05 0.03 0.2"/></geometry></collision>
  </link>

  <link name="head">
    <inertial><origin xyz="0 0 0"/><mass value="0.6"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
    <visual><origin xyz="0 0 0"/><geometry><box size="0.12 0.13 0.16"/></geometry>
      <material name="body_white"/></visual>
    <visual><origin xyz="0.058 0 0.02"/><geometry><box size="0.006 0.09 0.02"/></geometry>
      <material name="eye_dark"/></visual>
    <collision><origin xyz="0 0 0"/><geometry><box size="0.12 0.13 0.16"/></geometry></collision>
  </link>
  <joint name="neck" type="fixed">
    <parent link="torso"/><child link="head"/><origin xyz="0 0 0.185"/>
  </joint>

  <link name="head_camera_link">
    <inertial><origin xyz="0 0 0"/><mass value="0.001"/>
      <inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial>
  </link>
  <joint name="head_camera" type="fixed">
    <parent link="head"/><child link="head_camera_link"/><origin xyz="0.062 0 -0.035"/>
  </joint>

  <!-- left foot chain: torso -> x -> y -> yaw -> foot (joint values are torso-frame offsets) -->
  <link name="l_foot_x"><inertial><mass value="0.001"/>
    <inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial></link>
  <link name="l_foot_y"><inertial><mass value="0.001"/>
    <inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial></link>
  <link name="l_foot">
    <inertial><origin xyz="0 0 0"/><mass value="0.3"/>
      <inertia ixx="0.0003" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0003"/></inertial>
    <visual><origin xyz="0 0 0"/><geometry><box size="0.16 0.088 0.03"/></geometry>
      <material name="body_grey"/></visual>
    <visual><origin xyz="-0.02 0 0.11"/><geometry><box size="0.06 0.06 0.19"/></geometry>
      <material name="body_white"/></visual>
    <collision><origin xyz="0 0 0"/><geometry><box size="0.16 0.088 0.03"/></geometry></collision>
    <collision><origin xyz="-0.02 0 0.11"/><geometry><box size="0.06 0.06 0.19"/></geometry></collision>
  </link>
  <joint name="l_foot_px" type="prismatic">
    <parent link="torso"/><child link="l_foot_x"/><origin xyz="0 0 -0.285"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="100" velocity="10"/>
  </joint>
  <joint name="l_foot_py" type="prismatic">
    <parent link="l_foot_x"/><child link="l_foot_y"/><origin xyz="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="100" velocity="10"/>
  </joint>
  <joint name="l_foot_yaw" type="revolute">
    <parent link="l_foot_y"/><child link="l_foot"/><origin xyz="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.2" upper="3.2" effort="100" velocity="10"/>
  </joint>

  <!-- right foot chain -->
  <link name="r_foot_x"><inertial><mass value="0.001"/>
    <inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial></link>
  <link name="r_foot_y"><inertial><mass value="0.001"/>
    <inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial></link>
  <link name="r_foot">
    <inertial><origin xyz="0 0 0"/><mass value="0.3"/>
      <inertia ixx="0.0003" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0003"/></inertial>
    <visual><origin xyz="0 0 0"/><geometry><box size="0.16 0.088 0.03"/></geometry>
      <material name="body_grey"/></visual>
    <visual><origin xyz="-0.02 0 0.11"/><geometry><box size="0.06 0.06 0.19"/></geometry>
      <material name="body_white"/></visual>
    <collision><origin xyz="0 0 0"/><geometry><box size="0.16 0.088 0.03"/></geometry></collision>
    <collision><origin xyz="-0.02 0 0.11"/><geometry><box size="0.06 0.06 0.19"/></geometry></collision>
  </link>
  <joint name="r_foot_px" type="prismatic">
    <parent link="torso"/><child link="r_foot_x"/><origin xyz="0 0 -0.285"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="100" velocity="10"/>
  </joint>
  <joint name="r_foot_py" type="prismatic">
    <parent link="r_foot_x"/><child link="r_foot_y"/><origin xyz="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="100" velocity="10"/>
  </joint>
  <joint name="r_foot_yaw" type="revolute">
    <parent link="r_foot_y"/><child link="r_foot"/><origin xyz="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.2" upper="3.2" effort="100" velocity="10"/>
  </joint>
</robot>
