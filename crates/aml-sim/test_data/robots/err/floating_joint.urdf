<?xml version="1.0"?>
<robot name="arm">
  <link name="base"/>
  <link name="upper"/>
  <link name="lower"/>
  <joint name="free" type="floating"><parent link="base"/><child link="upper"/></joint>
</robot>
