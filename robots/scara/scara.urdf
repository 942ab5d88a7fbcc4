<?xml version="1.0"?>
<!-- scara: a generic 4-axis SCARA arm (RRPR) of the 600 mm reach class: shoulder and elbow
     about vertical axes (arms 0.325 m and 0.275 m), a prismatic quill moving down (stroke
     0.15 m) and a tool roll joint. Illustrative numbers (masses and inertias of uniform boxes
     and cylinders), not a particular product; see README.md. Exercises: a prismatic joint,
     joint axes pointing down (0 0 -1), <dynamics damping friction>, package:// COLLADA meshes. -->
<robot name="scara">
  <material name="scara_white"><color rgba="0.9 0.9 0.88 1"/></material>
  <material name="scara_steel"><color rgba="0.6 0.62 0.66 1"/></material>

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.175" rpy="0 0 0"/>
      <mass value="10"/>
      <inertia ixx="0.122333" ixy="0" ixz="0" iyy="0.122333" iyz="0" izz="0.0405"/>
    </inertial>
    <visual>
      <geometry><mesh filename="package://scara/meshes/base.dae"/></geometry>
      <material name="scara_white"/>
    </visual>
    <collision>
      <geometry><mesh filename="package://scara/meshes/base.dae"/></geometry>
    </collision>
  </link>

  <joint name="shoulder" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="100" velocity="6.0"/>
    <dynamics damping="0.2" friction="0.8"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0.16 0 0" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.00693333" ixy="0" ixz="0" iyy="0.0609333" iyz="0" izz="0.0636"/>
    </inertial>
    <visual>
      <geometry><mesh filename="package://scara/meshes/link1.dae"/></geometry>
      <material name="scara_white"/>
    </visual>
    <collision>
      <geometry><mesh filename="package://scara/meshes/link1.dae"/></geometry>
    </collision>
  </link>

  <joint name="elbow" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.325 0 0.09" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="50" velocity="6.0"/>
    <dynamics damping="0.1" friction="0.5"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.14 0 0" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.003725" ixy="0" ixz="0" iyy="0.03185" iyz="0" izz="0.033125"/>
    </inertial>
    <visual>
      <geometry><mesh filename="package://scara/meshes/link2.dae"/></geometry>
      <material name="scara_white"/>
    </visual>
    <collision>
      <geometry><mesh filename="package://scara/meshes/link2.dae"/></geometry>
    </collision>
  </link>

  <!-- the quill: prismatic, positive q moves the tool down -->
  <joint name="quill" type="prismatic">
    <parent link="link2"/>
    <child link="quill_link"/>
    <origin xyz="0.275 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="0" upper="0.15" effort="150" velocity="1.1"/>
    <dynamics damping="5.0" friction="2.0"/>
  </joint>

  <link name="quill_link">
    <inertial>
      <origin xyz="0 0 -0.075" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.00819547" ixy="0" ixz="0" iyy="0.00819547" iyz="0" izz="5.76e-05"/>
    </inertial>
    <visual>
      <geometry><mesh filename="package://scara/meshes/quill.dae"/></geometry>
      <material name="scara_steel"/>
    </visual>
    <collision>
      <geometry><mesh filename="package://scara/meshes/quill.dae"/></geometry>
    </collision>
  </link>

  <joint name="wrist" type="revolute">
    <parent link="quill_link"/>
    <child link="flange"/>
    <origin xyz="0 0 -0.25" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-6.2832" upper="6.2832" effort="10" velocity="12.0"/>
    <dynamics damping="0.01" friction="0.05"/>
  </joint>

  <link name="flange">
    <inertial>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="9e-05" ixy="0" ixz="0" iyy="9e-05" iyz="0" izz="0.000135"/>
    </inertial>
    <visual>
      <geometry><mesh filename="package://scara/meshes/flange.dae"/></geometry>
      <material name="scara_steel"/>
    </visual>
    <collision>
      <geometry><mesh filename="package://scara/meshes/flange.dae"/></geometry>
    </collision>
  </link>

  <joint name="tool_joint" type="fixed">
    <parent link="flange"/>
    <child link="tool0"/>
    <origin xyz="0 0 -0.04" rpy="0 0 0"/>
  </joint>
  <link name="tool0"/>
</robot>
