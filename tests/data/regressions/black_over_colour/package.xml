<?xml version="1.0"?>
<package format="2">
  <name>black_over_colour</name>
  <version>0.0.1</version>
  <description>A URDF whose <material> says black over a COLLADA mesh with its own colour</description>
  <maintainer email="chaindyn@example.com">chaindyn</maintainer>
  <license>BSD</license>
</package>
