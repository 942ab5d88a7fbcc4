<?xml version="1.0"?>
<robot name="obj_with_mtl">
  <link name="base"/>
  <link name="upper_arm">
    <inertial><origin xyz="0 0 0.15"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.002"/></inertial>
    <visual><geometry><mesh filename="package://obj_with_mtl/meshes/body.obj"/></geometry></visual>
  </link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper_arm"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="10" velocity="2"/></joint>
</robot>
