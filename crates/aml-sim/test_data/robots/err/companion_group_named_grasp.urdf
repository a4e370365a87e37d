<?xml version="1.0"?>
<!-- A one-axis arm with a two-finger gripper: the smallest robot with finger and wrist sensors. -->
<robot name="finger_arm">
  <link name="base"/>
  <link name="hand"/>
  <link name="left_finger"/>
  <link name="right_finger"/>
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
</robot>
