<?xml version="1.0"?>
<!-- Two RS-1 arms on one gantry, as simulated by aml: the RS-1 of ../rs1.urdf (read its notes
     for the frames, travel and speeds) with a second bridge, carriage, ram, wrist and gripper
     on the same X rails. Arm 2's links and joints are arm 1's names with a "2" (joint_x2,
     x_bridge2, ..., tool2); both bridges travel X 0..40 in along the same rails, so they
     cannot pass each other. The Y carriages are 0.1 m (3.9 in) along X here, against the
     single arm's 0.14 m, so that two wrists 5 in apart (one hand pitched to a side grasp)
     clear each other. SI units (m, rad, kg); AML numbering in dual.toml beside this file. -->
<robot name="rs1_dual">
  <link name="base_link">
    <inertial>
      <origin xyz="0.508 0.381 1" rpy="0 0 0"/>
      <mass value="20"/>
      <inertia ixx="0.00866667" ixy="0" ixz="0" iyy="2.81933" iyz="0" izz="2.82267"/>
    </inertial>
    <visual>
      <origin xyz="0.508 -0.1 1" rpy="0 0 0"/>
      <geometry><box size="1.3 0.06 0.04"/></geometry>
      <material name="base_link_color"><color rgba="0.3 0.3 0.3 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.508 -0.1 1" rpy="0 0 0"/>
      <geometry><box size="1.3 0.06 0.04"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.508 0.862 1" rpy="0 0 0"/>
      <geometry><box size="1.3 0.06 0.04"/></geometry>
      <material name="base_link_color"><color rgba="0.3 0.3 0.3 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.508 0.862 1" rpy="0 0 0"/>
      <geometry><box size="1.3 0.06 0.04"/></geometry>
    </collision>
  </link>
  <link name="x_bridge">
    <inertial>
      <origin xyz="0 0.381 0.95" rpy="0 0 0"/>
      <mass value="6"/>
      <inertia ixx="0.5018" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.5032"/>
    </inertial>
    <visual>
      <origin xyz="0 0.381 0.95" rpy="0 0 0"/>
      <geometry><box size="0.08 1 0.06"/></geometry>
      <material name="x_bridge_color"><color rgba="0.8 0.5 0.2 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0.381 0.95" rpy="0 0 0"/>
      <geometry><box size="0.08 1 0.06"/></geometry>
    </collision>
  </link>
  <joint name="joint_x" type="prismatic">
    <parent link="base_link"/>
    <child link="x_bridge"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="1.016" effort="2000" velocity="0.508"/>
  </joint>
  <link name="y_carriage">
    <inertial>
      <origin xyz="0 0 0.88" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.00541667" ixy="0" ixz="0" iyy="0.00341667" iyz="0" izz="0.00616667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.88" rpy="0 0 0"/>
      <geometry><box size="0.1 0.14 0.08"/></geometry>
      <material name="y_carriage_color"><color rgba="0.2 0.5 0.8 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.88" rpy="0 0 0"/>
      <geometry><box size="0.1 0.14 0.08"/></geometry>
    </collision>
  </link>
  <joint name="joint_y" type="prismatic">
    <parent link="x_bridge"/>
    <child link="y_carriage"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.762" effort="2000" velocity="0.508"/>
  </joint>
  <link name="z_ram">
    <inertial>
      <origin xyz="0 0 0.38" rpy="0 0 0"/>
      <mass value="3"/>
      <inertia ixx="0.123125" ixy="0" ixz="0" iyy="0.123125" iyz="0" izz="0.00125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.38" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.7"/></geometry>
      <material name="z_ram_color"><color rgba="0.2 0.8 0.3 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.38" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.7"/></geometry>
    </collision>
  </link>
  <joint name="joint_z" type="prismatic">
    <parent link="y_carriage"/>
    <child link="z_ram"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.6096" effort="2000" velocity="0.508"/>
  </joint>
  <link name="yaw_link">
    <inertial>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.000411667" ixy="0" ixz="0" iyy="0.000411667" iyz="0" izz="0.00049"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.05"/></geometry>
      <material name="yaw_link_color"><color rgba="0.6 0.6 0.6 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="wrist_yaw" type="revolute">
    <parent link="z_ram"/>
    <child link="yaw_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="2000" velocity="3.141592653589793"/>
  </joint>
  <link name="pitch_link">
    <inertial>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000241667" ixy="0" ixz="0" iyy="0.000141667" iyz="0" izz="0.000308333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <geometry><box size="0.05 0.07 0.03"/></geometry>
      <material name="pitch_link_color"><color rgba="0.6 0.6 0.6 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <geometry><box size="0.05 0.07 0.03"/></geometry>
    </collision>
  </link>
  <joint name="wrist_pitch" type="revolute">
    <parent link="yaw_link"/>
    <child link="pitch_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="2000" velocity="3.141592653589793"/>
  </joint>
  <link name="hand">
    <inertial>
      <origin xyz="0 0 -0.035" rpy="0 0 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.000757500" ixy="0" ixz="0" iyy="0.000127500" iyz="0" izz="0.000870000"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.035" rpy="0 0 0"/>
      <geometry><box size="0.04 0.1 0.01"/></geometry>
      <material name="hand_color"><color rgba="0.5 0.5 0.6 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.035" rpy="0 0 0"/>
      <geometry><box size="0.04 0.1 0.01"/></geometry>
    </collision>
  </link>
  <joint name="wrist_roll" type="revolute">
    <parent link="pitch_link"/>
    <child link="hand"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="2000" velocity="3.141592653589793"/>
  </joint>
  <link name="left_finger">
    <inertial>
      <origin xyz="0 0.005 -0.0835" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="6.39083e-05" ixy="0" ixz="0" iyy="6.64083e-05" iyz="0" izz="4.16667e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0.005 -0.0835" rpy="0 0 0"/>
      <geometry><box size="0.02 0.01 0.087"/></geometry>
      <material name="left_finger_color"><color rgba="0.9 0.9 0.9 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0.005 -0.0835" rpy="0 0 0"/>
      <geometry><box size="0.02 0.01 0.087"/></geometry>
    </collision>
  </link>
  <joint name="finger_left" type="prismatic">
    <parent link="hand"/>
    <child link="left_finger"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.0381" effort="2000" velocity="0.0254"/>
  </joint>
  <link name="right_finger">
    <inertial>
      <origin xyz="0 -0.005 -0.0835" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="6.39083e-05" ixy="0" ixz="0" iyy="6.64083e-05" iyz="0" izz="4.16667e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.005 -0.0835" rpy="0 0 0"/>
      <geometry><box size="0.02 0.01 0.087"/></geometry>
      <material name="right_finger_color"><color rgba="0.9 0.9 0.9 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 -0.005 -0.0835" rpy="0 0 0"/>
      <geometry><box size="0.02 0.01 0.087"/></geometry>
    </collision>
  </link>
  <joint name="finger_right" type="prismatic">
    <parent link="hand"/>
    <child link="right_finger"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.0381" effort="2000" velocity="0.0254"/>
    <mimic joint="finger_left" multiplier="1" offset="0"/>
  </joint>
  <link name="tool"/>
  <joint name="tool_frame" type="fixed">
    <parent link="hand"/>
    <child link="tool"/>
    <origin xyz="0 0 -0.127" rpy="3.141592653589793 0 0"/>
  </joint>

  <link name="x_bridge2">
    <inertial>
      <origin xyz="0 0.381 0.95" rpy="0 0 0"/>
      <mass value="6"/>
      <inertia ixx="0.5018" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.5032"/>
    </inertial>
    <visual>
      <origin xyz="0 0.381 0.95" rpy="0 0 0"/>
      <geometry><box size="0.08 1 0.06"/></geometry>
      <material name="x_bridge2_color"><color rgba="0.8 0.5 0.2 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0.381 0.95" rpy="0 0 0"/>
      <geometry><box size="0.08 1 0.06"/></geometry>
    </collision>
  </link>
  <joint name="joint_x2" type="prismatic">
    <parent link="base_link"/>
    <child link="x_bridge2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="1.016" effort="2000" velocity="0.508"/>
  </joint>
  <link name="y_carriage2">
    <inertial>
      <origin xyz="0 0 0.88" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.00541667" ixy="0" ixz="0" iyy="0.00341667" iyz="0" izz="0.00616667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.88" rpy="0 0 0"/>
      <geometry><box size="0.1 0.14 0.08"/></geometry>
      <material name="y_carriage2_color"><color rgba="0.2 0.5 0.8 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.88" rpy="0 0 0"/>
      <geometry><box size="0.1 0.14 0.08"/></geometry>
    </collision>
  </link>
  <joint name="joint_y2" type="prismatic">
    <parent link="x_bridge2"/>
    <child link="y_carriage2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.762" effort="2000" velocity="0.508"/>
  </joint>
  <link name="z_ram2">
    <inertial>
      <origin xyz="0 0 0.38" rpy="0 0 0"/>
      <mass value="3"/>
      <inertia ixx="0.123125" ixy="0" ixz="0" iyy="0.123125" iyz="0" izz="0.00125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.38" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.7"/></geometry>
      <material name="z_ram2_color"><color rgba="0.2 0.8 0.3 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.38" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.7"/></geometry>
    </collision>
  </link>
  <joint name="joint_z2" type="prismatic">
    <parent link="y_carriage2"/>
    <child link="z_ram2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.6096" effort="2000" velocity="0.508"/>
  </joint>
  <link name="yaw_link2">
    <inertial>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.000411667" ixy="0" ixz="0" iyy="0.000411667" iyz="0" izz="0.00049"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.05"/></geometry>
      <material name="yaw_link2_color"><color rgba="0.6 0.6 0.6 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="wrist_yaw2" type="revolute">
    <parent link="z_ram2"/>
    <child link="yaw_link2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="2000" velocity="3.141592653589793"/>
  </joint>
  <link name="pitch_link2">
    <inertial>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000241667" ixy="0" ixz="0" iyy="0.000141667" iyz="0" izz="0.000308333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <geometry><box size="0.05 0.07 0.03"/></geometry>
      <material name="pitch_link2_color"><color rgba="0.6 0.6 0.6 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <geometry><box size="0.05 0.07 0.03"/></geometry>
    </collision>
  </link>
  <joint name="wrist_pitch2" type="revolute">
    <parent link="yaw_link2"/>
    <child link="pitch_link2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="2000" velocity="3.141592653589793"/>
  </joint>
  <link name="hand2">
    <inertial>
      <origin xyz="0 0 -0.035" rpy="0 0 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.000757500" ixy="0" ixz="0" iyy="0.000127500" iyz="0" izz="0.000870000"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.035" rpy="0 0 0"/>
      <geometry><box size="0.04 0.1 0.01"/></geometry>
      <material name="hand2_color"><color rgba="0.5 0.5 0.6 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.035" rpy="0 0 0"/>
      <geometry><box size="0.04 0.1 0.01"/></geometry>
    </collision>
  </link>
  <joint name="wrist_roll2" type="revolute">
    <parent link="pitch_link2"/>
    <child link="hand2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="2000" velocity="3.141592653589793"/>
  </joint>
  <link name="left_finger2">
    <inertial>
      <origin xyz="0 0.005 -0.0835" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="6.39083e-05" ixy="0" ixz="0" iyy="6.64083e-05" iyz="0" izz="4.16667e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0.005 -0.0835" rpy="0 0 0"/>
      <geometry><box size="0.02 0.01 0.087"/></geometry>
      <material name="left_finger2_color"><color rgba="0.9 0.9 0.9 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0.005 -0.0835" rpy="0 0 0"/>
      <geometry><box size="0.02 0.01 0.087"/></geometry>
    </collision>
  </link>
  <joint name="finger_left2" type="prismatic">
    <parent link="hand2"/>
    <child link="left_finger2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.0381" effort="2000" velocity="0.0254"/>
  </joint>
  <link name="right_finger2">
    <inertial>
      <origin xyz="0 -0.005 -0.0835" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="6.39083e-05" ixy="0" ixz="0" iyy="6.64083e-05" iyz="0" izz="4.16667e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.005 -0.0835" rpy="0 0 0"/>
      <geometry><box size="0.02 0.01 0.087"/></geometry>
      <material name="right_finger2_color"><color rgba="0.9 0.9 0.9 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 -0.005 -0.0835" rpy="0 0 0"/>
      <geometry><box size="0.02 0.01 0.087"/></geometry>
    </collision>
  </link>
  <joint name="finger_right2" type="prismatic">
    <parent link="hand2"/>
    <child link="right_finger2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.0381" effort="2000" velocity="0.0254"/>
    <mimic joint="finger_left2" multiplier="1" offset="0"/>
  </joint>
  <link name="tool2"/>
  <joint name="tool_frame2" type="fixed">
    <parent link="hand2"/>
    <child link="tool2"/>
    <origin xyz="0 0 -0.127" rpy="3.141592653589793 0 0"/>
  </joint>
</robot>
