<?xml version="1.0"?>
<robot name="arm">
  <link name="base"><collision><geometry><box size="1e20 1 1"/></geometry></collision></link>
  <link name="upper"/>
  <joint name="a" type="revolute"><parent link="base"/><child link="upper"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
