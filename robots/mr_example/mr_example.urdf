<?xml version="1.0"?>
<!-- mr_example: the 3-link open chain of the InverseDynamics worked example of Modern Robotics
     (Lynch & Park), written as a URDF. The book gives Mlist (link frames at the centres of
     mass), Glist (diagonal spatial inertias) and Slist; here every link frame sits on its
     joint axis and the inertias are placed by <inertial><origin>, which gives the same
     dynamics (README.md derives each number). Joint 1's book screw axis S1 = (1,0,1, 0,1,0)
     has |omega| = sqrt(2); normalize="false" (a chaindyn extension, docs/urdf.md) keeps it as
     the book writes it, so q = theta and tau = the book's tau exactly. Other URDF tools ignore
     the attribute and normalise the axis (then q1 = sqrt(2) theta1). -->
<robot name="mr_example">
  <material name="blue"><color rgba="0.2 0.4 0.8 1"/></material>
  <material name="grey"><color rgba="0.55 0.55 0.58 1"/></material>

  <link name="base">
    <visual>
      <geometry><mesh filename="meshes/base.obj"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <geometry><mesh filename="meshes/base.obj"/></geometry>
    </collision>
  </link>

  <joint name="joint1" type="continuous">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="-0.5 0 0.5" rpy="0 0 0"/>
    <axis xyz="1 0 1" normalize="false"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0.5 0 -0.410841" rpy="0 0 0"/>
      <mass value="3.7"/>
      <inertia ixx="0.010267" ixy="0" ixz="0" iyy="0.010267" iyz="0" izz="0.00666"/>
    </inertial>
    <visual>
      <geometry><mesh filename="meshes/link1.obj"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <geometry><mesh filename="meshes/link1.obj"/></geometry>
    </collision>
  </link>

  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.5 0.13585 -0.411" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 1 0"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="-0.000159 0 0.28" rpy="0 0 0"/>
      <mass value="8.393"/>
      <inertia ixx="0.22689" ixy="0" ixz="0" iyy="0.22689" iyz="0" izz="0.0151074"/>
    </inertial>
    <visual>
      <geometry><mesh filename="meshes/link2.obj"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <geometry><mesh filename="meshes/link2.obj"/></geometry>
    </collision>
  </link>

  <joint name="joint3" type="continuous">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 -0.1197 0.425" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>

  <link name="link3">
    <inertial>
      <origin xyz="-0.000159 0 0.25" rpy="0 0 0"/>
      <mass value="2.275"/>
      <inertia ixx="0.0494433" ixy="0" ixz="0" iyy="0.0494433" iyz="0" izz="0.004095"/>
    </inertial>
    <visual>
      <geometry><mesh filename="meshes/link3.obj"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <geometry><mesh filename="meshes/link3.obj"/></geometry>
    </collision>
  </link>

  <!-- the book's end-effector frame {4}: M34 from the centre of mass of link 3 -->
  <joint name="tip_joint" type="fixed">
    <parent link="link3"/>
    <child link="tip"/>
    <origin xyz="-0.000159 0 0.39225" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
