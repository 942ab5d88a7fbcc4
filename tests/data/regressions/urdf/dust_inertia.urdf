<?xml version="1.0"?>
<!-- A leg: the ankle link between the two ankle joints is massless, its inertia rounding dust with
     principal moments (-1.4e-20, 0, 1.4e-20). -->
<robot name="dust_inertia">
  <link name="pelvis"/>
  <link name="thigh"><inertial><origin xyz="0 0 0.1"/><mass value="4"/><inertia ixx="0.05" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.01"/></inertial></link>
  <link name="shin"><inertial><origin xyz="0 0 0.1"/><mass value="3"/><inertia ixx="0.04" ixy="0" ixz="0" iyy="0.04" iyz="0" izz="0.008"/></inertial></link>
  <link name="ankle"><inertial><mass value="0"/><inertia ixx="0" ixy="1.4e-20" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
  <link name="foot"><inertial><origin xyz="0.05 0 -0.03"/><mass value="1"/><inertia ixx="0.002" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.004"/></inertial></link>
  <joint name="hip" type="revolute"><parent link="pelvis"/><child link="thigh"/><origin xyz="0 0 0"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="10" velocity="2"/></joint>
  <joint name="knee" type="revolute"><parent link="thigh"/><child link="shin"/><origin xyz="0 0 -0.4"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="10" velocity="2"/></joint>
  <joint name="ankle_pitch" type="revolute"><parent link="shin"/><child link="ankle"/><origin xyz="0 0 -0.4"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="10" velocity="2"/></joint>
  <joint name="ankle_roll" type="revolute"><parent link="ankle"/><child link="foot"/><origin xyz="0 0 0"/><axis xyz="1 0 0"/><limit lower="-2" upper="2" effort="10" velocity="2"/></joint>
</robot>
