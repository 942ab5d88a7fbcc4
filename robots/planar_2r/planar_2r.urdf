<?xml version="1.0"?>
<!-- planar_2r: the textbook planar 2R arm (Modern Robotics 8.1.1): two revolute joints about -y
     (positive q lifts the arm in the x-z plane against gravity -z), links L1 = 0.5 m and
     L2 = 0.4 m along x, point masses m1 = 1.5 kg and m2 = 1.0 kg at the link ends.
     See README.md for the closed forms. -->
<robot name="planar_2r">
  <material name="steel"><color rgba="0.62 0.64 0.68 1"/></material>
  <material name="orange"><color rgba="0.95 0.45 0.1 1"/></material>

  <link name="base_link">
    <visual>
      <geometry><mesh filename="meshes/base_link.stl"/></geometry>
      <material name="steel"/>
    </visual>
    <collision>
      <geometry><mesh filename="meshes/base_link.stl"/></geometry>
    </collision>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="50" velocity="5"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <geometry><mesh filename="meshes/link1.stl"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <geometry><mesh filename="meshes/link1.stl"/></geometry>
    </collision>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="30" velocity="5"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.4 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.08 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/link2.stl"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 -0.08 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/link2.stl"/></geometry>
    </collision>
  </link>

  <!-- the end-effector frame {3}: the tip of link 2 -->
  <joint name="tip_joint" type="fixed">
    <parent link="link2"/>
    <child link="tip"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
  </joint>

  <link name="tip">
    <visual>
      <geometry><sphere radius="0.015"/></geometry>
      <material name="tip_red"><color rgba="0.85 0.1 0.1 1"/></material>
    </visual>
    <collision>
      <geometry><sphere radius="0.015"/></geometry>
    </collision>
  </link>
</robot>
