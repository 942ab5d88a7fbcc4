<?xml version="1.0"?>
<!-- A gripper: the right finger's <mimic> names "finger_joint_typo", which does not exist. -->
<robot name="mimic_missing_leader">
  <link name="palm"/>
  <link name="left_finger"><inertial><origin xyz="0 0.02 0.03"/><mass value="0.05"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-6"/></inertial></link>
  <link name="right_finger"><inertial><origin xyz="0 -0.02 0.03"/><mass value="0.05"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger_joint" type="revolute"><parent link="palm"/><child link="left_finger"/><origin xyz="0 0.02 0"/><axis xyz="1 0 0"/><limit lower="-2" upper="2" effort="10" velocity="2"/></joint>
  <joint name="right_finger_joint" type="revolute"><parent link="palm"/><child link="right_finger"/><origin xyz="0 -0.02 0"/><axis xyz="1 0 0"/><limit lower="-2" upper="2" effort="10" velocity="2"/><mimic joint="finger_joint_typo" multiplier="-1"/></joint>
</robot>
