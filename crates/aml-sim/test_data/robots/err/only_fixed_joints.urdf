<?xml version="1.0"?>
<robot name="arm">
  <link name="base"/>
  <link name="upper"/>
  <link name="lower"/>
  <joint name="a" type="fixed"><parent link="base"/><child link="upper"/></joint>
  <joint name="b" type="fixed"><parent link="upper"/><child link="lower"/></joint>
</robot>
