<?xml version="1.0"?>
<package format="2">
  <name>obj_with_mtl</name>
  <version>0.0.1</version>
  <description>An OBJ mesh whose colour is in the MTL file beside it, with a texture the MTL names</description>
  <maintainer email="chaindyn@example.com">chaindyn</maintainer>
  <license>BSD</license>
</package>
