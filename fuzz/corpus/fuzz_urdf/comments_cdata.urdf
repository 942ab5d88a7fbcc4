<?xml version="1.0" encoding="UTF-8"?>
<!-- a comment <link name="x"/> -->
<robot name="c" xmlns:xacro="http://ros.org/wiki/xacro"><link name="base" note="a&gt;b &amp; &#65;"><![CDATA[ <not/> ]]></link><link name="a"><inertial><mass value="1e0"/><inertia ixx="+1e-2" ixy="0" ixz="0" iyy=".01" iyz="-0" izz="0.01"/></inertial></link><joint name="j" type="revolute"><parent link="base"/><child link="a"/><mimic joint="x" multiplier="1" offset="0"/><limit lower="-1" upper="1" effort="1" velocity="1"/><calibration rising="0"/></joint></robot>
