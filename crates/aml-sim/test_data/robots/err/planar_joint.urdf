<?xml version="1.0"?>
<robot name="arm">
  <link name="base"/>
  <link name="upper"/>
  <link name="lower"/>
  <joint name="slide_plane" type="planar"><parent link="base"/><child link="upper"/></joint>
</robot>
