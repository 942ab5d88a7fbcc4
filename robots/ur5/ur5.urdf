<?xml version="1.0"?>
<!-- ur5: Universal Robots UR5 (6 DOF). Kinematics = UR's published DH parameters
     (d1 = 0.089159, a2 = -0.425, a3 = -0.39225, d4 = 0.10915, d5 = 0.09465, d6 = 0.0823 m)
     in the joint-frame layout of ROS-Industrial's ur_description; link masses from UR's
     published dynamics parameters; centres of mass and inertias approximated by uniform
     solid cylinders (see README.md). Meshes via package://ur5/... (binary STL). -->
<robot name="ur5">
  <material name="ur_blue"><color rgba="0.45 0.65 0.85 1"/></material>
  <material name="ur_grey"><color rgba="0.75 0.76 0.78 1"/></material>
  <material name="ur_dark"><color rgba="0.25 0.25 0.27 1"/></material>

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.0375" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.0075" ixy="0" ixz="0" iyy="0.0075" iyz="0" izz="0.01125"/>
    </inertial>
    <visual>
      <geometry><mesh filename="package://ur5/meshes/base.stl"/></geometry>
      <material name="ur_dark"/>
    </visual>
    <collision>
      <geometry><mesh filename="package://ur5/meshes/base.stl"/></geometry>
    </collision>
  </link>

  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0.089159" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28318530718" upper="6.28318530718" effort="150" velocity="3.15"/>
    <dynamics damping="0" friction="0"/>
  </joint>

  <link name="shoulder_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="3.7"/>
      <inertia ixx="0.0102675" ixy="0" ixz="0" iyy="0.0102675" iyz="0" izz="0.00666"/>
    </inertial>
    <visual>
      <geometry><mesh filename="package://ur5/meshes/shoulder.stl"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <collision>
      <geometry><mesh filename="package://ur5/meshes/shoulder.stl"/></geometry>
    </collision>
  </link>

  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0.13585 0" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.28318530718" upper="6.28318530718" effort="150" velocity="3.15"/>
    <dynamics damping="0" friction="0"/>
  </joint>

  <link name="upper_arm_link">
    <inertial>
      <origin xyz="0 0 0.2125" rpy="0 0 0"/>
      <mass value="8.393"/>
      <inertia ixx="0.131578" ixy="0" ixz="0" iyy="0.131578" iyz="0" izz="0.0104913"/>
    </inertial>
    <visual>
      <geometry><mesh filename="package://ur5/meshes/upperarm.stl"/></geometry>
      <material name="ur_grey"/>
    </visual>
    <collision>
      <geometry><mesh filename="package://ur5/meshes/upperarm.stl"/></geometry>
    </collision>
  </link>

  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="0 -0.1197 0.425" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14159265359" upper="3.14159265359" effort="150" velocity="3.15"/>
    <dynamics damping="0" friction="0"/>
  </joint>

  <link name="forearm_link">
    <inertial>
      <origin xyz="0 0 0.196125" rpy="0 0 0"/>
      <mass value="2.33"/>
      <inertia ixx="0.0308065" ixy="0" ixz="0" iyy="0.0308065" iyz="0" izz="0.001864"/>
    </inertial>
    <visual>
      <geometry><mesh filename="package://ur5/meshes/forearm.stl"/></geometry>
      <material name="ur_grey"/>
    </visual>
    <collision>
      <geometry><mesh filename="package://ur5/meshes/forearm.stl"/></geometry>
    </collision>
  </link>

  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="0 0 0.39225" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.28318530718" upper="6.28318530718" effort="28" velocity="3.2"/>
    <dynamics damping="0" friction="0"/>
  </joint>

  <link name="wrist_1_link">
    <inertial>
      <origin xyz="0 0.08 0" rpy="0 0 0"/>
      <mass value="1.219"/>
      <inertia ixx="0.00163295" ixy="0" ixz="0" iyy="0.00163295" iyz="0" izz="0.00123424"/>
    </inertial>
    <visual>
      <geometry><mesh filename="package://ur5/meshes/wrist1.stl"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <collision>
      <geometry><mesh filename="package://ur5/meshes/wrist1.stl"/></geometry>
    </collision>
  </link>

  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 0.093 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28318530718" upper="6.28318530718" effort="28" velocity="3.2"/>
    <dynamics damping="0" friction="0"/>
  </joint>

  <link name="wrist_2_link">
    <inertial>
      <origin xyz="0 0 0.08" rpy="0 0 0"/>
      <mass value="1.219"/>
      <inertia ixx="0.00143994" ixy="0" ixz="0" iyy="0.00123424" iyz="0" izz="0.00143994"/>
    </inertial>
    <visual>
      <geometry><mesh filename="package://ur5/meshes/wrist2.stl"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <collision>
      <geometry><mesh filename="package://ur5/meshes/wrist2.stl"/></geometry>
    </collision>
  </link>

  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0 0.09465" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.28318530718" upper="6.28318530718" effort="28" velocity="3.2"/>
    <dynamics damping="0" friction="0"/>
  </joint>

  <link name="wrist_3_link">
    <inertial>
      <origin xyz="0 0.07 0" rpy="0 0 0"/>
      <mass value="0.1879"/>
      <inertia ixx="7.31557e-05" ixy="0" ixz="0" iyy="9.62048e-05" iyz="0" izz="7.31557e-05"/>
    </inertial>
    <visual>
      <geometry><mesh filename="package://ur5/meshes/wrist3.stl"/></geometry>
      <material name="ur_dark"/>
    </visual>
    <collision>
      <geometry><mesh filename="package://ur5/meshes/wrist3.stl"/></geometry>
    </collision>
  </link>

  <!-- tool0: the tool flange frame (z out of the flange), as in ur_description -->
  <joint name="wrist_3_link-tool0_fixed_joint" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="tool0"/>
    <origin xyz="0 0.0823 0" rpy="-1.5707963267948966 0 0"/>
  </joint>
  <link name="tool0"/>
</robot>
