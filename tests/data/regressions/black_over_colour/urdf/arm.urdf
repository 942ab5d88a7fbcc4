<?xml version="1.0"?>
<robot name="black_over_colour">
  <material name="black"><color rgba="0 0 0 1"/></material>
  <link name="base"/>
  <link name="upper_arm">
    <inertial><origin xyz="0 0 0.15"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.002"/></inertial>
    <visual><geometry><mesh filename="package://black_over_colour/meshes/upper_arm.dae"/></geometry><material name="black"/></visual>
  </link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper_arm"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="10" velocity="2"/></joint>
</robot>
