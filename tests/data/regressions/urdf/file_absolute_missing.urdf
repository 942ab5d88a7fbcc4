<?xml version="1.0"?>
<!-- A mesh named by an absolute path on the vendor's machine. -->
<robot name="file_absolute_missing">
  <link name="base"/>
  <link name="arm"><inertial><origin xyz="0 0 0.1"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.002"/></inertial><visual><geometry><mesh filename="file:///home/vendor/catkin_ws/src/bot_description/meshes/arm.stl"/></geometry></visual></link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="arm"/><origin xyz="0 0 0.1"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="10" velocity="2"/></joint>
</robot>
