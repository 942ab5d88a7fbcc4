<?xml version="1.0"?>
<!-- A 1 mg antenna welded to the fixed base through two fixed joints; its inertia has the
     eigenvalue -3.5e-8 (principal moments -3.5e-8, 1e-9, 3.7e-8). -->
<robot name="welded_milligram">
  <link name="base_link"><inertial><origin xyz="0 0 0.1"/><mass value="20"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <link name="mast"/>
  <link name="antenna"><inertial><origin xyz="0 0 0.02"/><mass value="1e-6"/><inertia ixx="1e-9" ixy="3.6e-8" ixz="0" iyy="1e-9" iyz="0" izz="1e-9"/></inertial></link>
  <link name="shoulder"><inertial><origin xyz="0 0 0.1"/><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.005"/></inertial></link>
  <link name="arm"><inertial><origin xyz="0.2 0 0"/><mass value="1.5"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.002"/></inertial></link>
  <joint name="mast_joint" type="fixed"><parent link="base_link"/><child link="mast"/><origin xyz="0.2 0.1 0.4"/></joint>
  <joint name="antenna_joint" type="fixed"><parent link="mast"/><child link="antenna"/><origin xyz="0 0 0.05"/></joint>
  <joint name="shoulder_pan" type="revolute"><parent link="base_link"/><child link="shoulder"/><origin xyz="0 0 0.5"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="10" velocity="2"/></joint>
  <joint name="shoulder_lift" type="revolute"><parent link="shoulder"/><child link="arm"/><origin xyz="0 0 0.1"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="10" velocity="2"/></joint>
</robot>
