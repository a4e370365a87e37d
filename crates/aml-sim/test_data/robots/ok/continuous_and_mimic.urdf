<?xml version="1.0"?>
<robot name="turret">
  <link name="base"/>
  <link name="turntable"><collision><geometry><cylinder radius="0.2" length="0.1"/></geometry></collision></link>
  <link name="slider"><collision><origin xyz="0 0 0.1" rpy="0 0 0"/><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="twin"/>
  <joint name="spin" type="continuous"><parent link="base"/><child link="turntable"/><axis xyz="0 0 1"/><limit effort="1" velocity="2"/></joint>
  <joint name="reach-out" type="prismatic"><parent link="turntable"/><child link="slider"/><origin xyz="0.1 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/><limit lower="0" upper="0.5" effort="1" velocity="0.25"/></joint>
  <joint name="twin_slide" type="prismatic"><parent link="turntable"/><child link="twin"/><axis xyz="-1 0 0"/><limit lower="0" upper="0.5" effort="1" velocity="0.25"/><mimic joint="reach-out"/></joint>
</robot>
