<?xml version="1.0"?>
<package format="2">
  <name>dae_duplicate_cameras</name>
  <version>0.0.1</version>
  <description>A COLLADA upper arm whose two cameras share a name (assimp's validation refused it)</description>
  <maintainer email="chaindyn@example.com">chaindyn</maintainer>
  <license>BSD</license>
</package>
