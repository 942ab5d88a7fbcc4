<?xml version="1.0"?>
<package format="2">
  <name>collada_y_up</name>
  <version>0.0.1</version>
  <description>A COLLADA mesh that declares Y_UP but is authored in the link frame's Z-up coordinates, as rviz draws it</description>
  <maintainer email="chaindyn@example.com">chaindyn</maintainer>
  <license>BSD</license>
</package>
