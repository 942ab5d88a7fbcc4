<?xml version="1.0"?>
<robot name="t">
  <material name="red"><color rgba="1 0 0 1"/></material>
  <link name="base"><visual><geometry><mesh filename="m.stl" scale="0.5 0.5 0.5"/></geometry><material name="red"/></visual></link>
  <link name="a">
    <inertial><origin xyz="0 0 0.1" rpy="0.1 0.2 0.3"/><mass value="2"/><inertia ixx="0.02" ixy="0.001" ixz="0" iyy="0.03" iyz="0" izz="0.04"/></inertial>
    <visual><origin xyz="0 0 0.1"/><geometry><mesh filename="package://pkg/meshes/m.stl"/></geometry></visual>
    <visual><geometry><box size="0.1 0.2 0.3"/></geometry><material name="g"><color rgba="0 1 0 0.5"/></material></visual>
  </link>
  <link name="b">
    <inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <visual><geometry><cylinder radius="0.05" length="0.3"/></geometry></visual>
  </link>
  <link name="c">
    <inertial><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
    <visual><geometry><sphere radius="0.05"/></geometry></visual>
    <visual><geometry><mesh filename="file://m.stl"/></geometry></visual>
  </link>
  <link name="tool"/>
  <joint name="j1" type="continuous"><parent link="base"/><child link="a"/><origin xyz="0 0 0.2"/><axis xyz="0 0 1"/><dynamics damping="0.1" friction="0.01"/></joint>
  <joint name="j2" type="prismatic"><parent link="a"/><child link="b"/><origin xyz="0.1 0 0" rpy="0 1.5708 0"/><axis xyz="1 0 0"/><limit lower="0" upper="0.5" effort="10" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="a"/><child link="c"/><axis xyz="0 1 0"/><limit lower="-3.14" upper="3.14" effort="5" velocity="2"/><safety_controller soft_lower_limit="-3" soft_upper_limit="3" k_position="1" k_velocity="1"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="c"/><child link="tool"/><origin xyz="0 0 0.05"/></joint>
</robot>
