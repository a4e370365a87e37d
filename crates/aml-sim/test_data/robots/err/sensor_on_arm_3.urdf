<?xml version="1.0"?>
<!-- Two one-axis arms on one base, each with a two-finger gripper: the smallest robot with
     two arms (robots/dual is the full one). -->
<robot name="two_lifts">
  <link name="base"/>
  <link name="hand"/>
  <link name="left_finger"/>
  <link name="right_finger"/>
  <link name="hand2"/>
  <link name="left_finger2"/>
  <link name="right_finger2"/>
  <joint name="lift" type="prismatic">
    <parent link="base"/><child link="hand"/>
    <axis xyz="0 0 1"/><limit lower="0" upper="0.5" velocity="0.2" effort="100"/>
  </joint>
  <joint name="grip" type="prismatic">
    <parent link="hand"/><child link="left_finger"/>
    <axis xyz="0 1 0"/><limit lower="0" upper="0.04" velocity="0.05" effort="10"/>
  </joint>
  <joint name="grip_mirror" type="prismatic">
    <parent link="hand"/><child link="right_finger"/>
    <axis xyz="0 -1 0"/><limit lower="0" upper="0.04" velocity="0.05" effort="10"/>
    <mimic joint="grip"/>
  </joint>
  <joint name="lift2" type="prismatic">
    <parent link="base"/><child link="hand2"/>
    <origin xyz="0.5 0 0"/>
    <axis xyz="0 0 1"/><limit lower="0" upper="0.5" velocity="0.2" effort="100"/>
  </joint>
  <joint name="grip2" type="prismatic">
    <parent link="hand2"/><child link="left_finger2"/>
    <axis xyz="0 1 0"/><limit lower="0" upper="0.04" velocity="0.05" effort="10"/>
  </joint>
  <joint name="grip_mirror2" type="prismatic">
    <parent link="hand2"/><child link="right_finger2"/>
    <axis xyz="0 -1 0"/><limit lower="0" upper="0.04" velocity="0.05" effort="10"/>
    <mimic joint="grip2"/>
  </joint>
</robot>
