<?xml version="1.0"?>
<!-- The peer benchmark's arm (../shared/bench/peers/gen_urdf.py, copied unchanged but for
     this comment and the mimic below): a 6-DOF cartesian gantry arm like the RS-1 with a
     parallel gripper. The peers couple the fingers with an equality constraint (MuJoCo) or
     command them alike (PyBullet); a URDF says the same with <mimic>. Used by scripts/bench-sim
     and by the tests of another arm under `aml run -\-robot`. -->
<robot name="rs1">
  <mujoco>
    <compiler discardvisual="true" fusestatic="true" angle="radian"/>
  </mujoco>
  <link name="base_link">
    <inertial>
      <origin xyz="0.58 -0.15 1" rpy="0 0 0"/>
      <mass value="20"/>
      <inertia ixx="0.00866667" ixy="0" ixz="0" iyy="2.81933" iyz="0" izz="2.82267"/>
    </inertial>
    <visual>
      <origin xyz="0.58 -0.15 1" rpy="0 0 0"/>
      <geometry><box size="1.3 0.06 0.04"/></geometry>
      <material name="base_link_mat"><color rgba="0.3 0.3 0.3 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.58 -0.15 1" rpy="0 0 0"/>
      <geometry><box size="1.3 0.06 0.04"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.58 0.912 1" rpy="0 0 0"/>
      <geometry><box size="1.3 0.06 0.04"/></geometry>
      <material name="base_link_mat"><color rgba="0.3 0.3 0.3 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.58 0.912 1" rpy="0 0 0"/>
      <geometry><box size="1.3 0.06 0.04"/></geometry>
    </collision>
  </link>
  <link name="x_bridge">
    <inertial>
      <origin xyz="0 0.381 0" rpy="0 0 0"/>
      <mass value="6"/>
      <inertia ixx="0.5018" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.5032"/>
    </inertial>
    <visual>
      <origin xyz="0 0.381 0" rpy="0 0 0"/>
      <geometry><box size="0.08 1 0.06"/></geometry>
      <material name="x_bridge_mat"><color rgba="0.8 0.5 0.2 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0.381 0" rpy="0 0 0"/>
      <geometry><box size="0.08 1 0.06"/></geometry>
    </collision>
  </link>
  <joint name="joint_x" type="prismatic">
    <parent link="base_link"/>
    <child link="x_bridge"/>
    <origin xyz="0 0 1.05" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="1.016" effort="2000" velocity="1.5"/>
  </joint>
  <link name="y_carriage">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.00708333" ixy="0" ixz="0" iyy="0.00375" iyz="0" izz="0.00483333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.14 0.12"/></geometry>
      <material name="y_carriage_mat"><color rgba="0.2 0.5 0.8 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.14 0.12"/></geometry>
    </collision>
  </link>
  <joint name="joint_y" type="prismatic">
    <parent link="x_bridge"/>
    <child link="y_carriage"/>
    <origin xyz="0.07 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.762" effort="2000" velocity="1.5"/>
  </joint>
  <link name="z_ram">
    <inertial>
      <origin xyz="0 0 0.35" rpy="0 0 0"/>
      <mass value="3"/>
      <inertia ixx="0.1234" ixy="0" ixz="0" iyy="0.1234" iyz="0" izz="0.0018"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.35" rpy="0 0 0"/>
      <geometry><box size="0.06 0.06 0.7"/></geometry>
      <material name="z_ram_mat"><color rgba="0.2 0.8 0.3 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.35" rpy="0 0 0"/>
      <geometry><box size="0.06 0.06 0.7"/></geometry>
    </collision>
  </link>
  <joint name="joint_z" type="prismatic">
    <parent link="y_carriage"/>
    <child link="z_ram"/>
    <origin xyz="0.07 0 -0.225" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="0" upper="0.61" effort="2000" velocity="1"/>
  </joint>
  <link name="wrist_yaw_link">
    <inertial>
      <origin xyz="0 0 -0.025" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.000411667" ixy="0" ixz="0" iyy="0.000411667" iyz="0" izz="0.00049"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.05"/></geometry>
      <material name="wrist_yaw_link_mat"><color rgba="0.6 0.6 0.6 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="wrist_yaw" type="revolute">
    <parent link="z_ram"/>
    <child link="wrist_yaw_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1416" upper="3.1416" effort="50" velocity="6"/>
  </joint>
  <link name="wrist_pitch_link">
    <inertial>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.000305" iyz="0" izz="0.000445"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.05 0.08 0.06"/></geometry>
      <material name="wrist_pitch_link_mat"><color rgba="0.5 0.5 0.6 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.05 0.08 0.06"/></geometry>
    </collision>
  </link>
  <joint name="wrist_pitch" type="revolute">
    <parent link="wrist_yaw_link"/>
    <child link="wrist_pitch_link"/>
    <origin xyz="0 0 -0.06" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5708" upper="1.5708" effort="50" velocity="6"/>
  </joint>
  <link name="wrist_roll_link">
    <inertial>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="7.75e-05" ixy="0" ixz="0" iyy="7.75e-05" iyz="0" izz="0.000135"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.02"/></geometry>
      <material name="wrist_roll_link_mat"><color rgba="0.6 0.6 0.6 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.02"/></geometry>
    </collision>
  </link>
  <joint name="wrist_roll" type="revolute">
    <parent link="wrist_pitch_link"/>
    <child link="wrist_roll_link"/>
    <origin xyz="0 0 -0.06" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1416" upper="3.1416" effort="50" velocity="6"/>
  </joint>
  <link name="palm">
    <inertial>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.000363333" ixy="0" ixz="0" iyy="8.33333e-05" iyz="0" izz="0.000386667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <geometry><box size="0.04 0.1 0.03"/></geometry>
      <material name="palm_mat"><color rgba="0.3 0.3 0.3 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <geometry><box size="0.04 0.1 0.03"/></geometry>
    </collision>
  </link>
  <joint name="palm_fixed" type="fixed">
    <parent link="wrist_roll_link"/>
    <child link="palm"/>
    <origin xyz="0 0 -0.02" rpy="0 0 0"/>
  </joint>
  <link name="finger_left">
    <inertial>
      <origin xyz="0 0.005 -0.025" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1.08333e-05" ixy="0" ixz="0" iyy="1.20833e-05" iyz="0" izz="2.08333e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0.005 -0.025" rpy="0 0 0"/>
      <geometry><box size="0.02 0.01 0.05"/></geometry>
      <material name="finger_left_mat"><color rgba="0.9 0.9 0.9 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0.005 -0.025" rpy="0 0 0"/>
      <geometry><box size="0.02 0.01 0.05"/></geometry>
    </collision>
  </link>
  <joint name="finger_left_joint" type="prismatic">
    <parent link="palm"/>
    <child link="finger_left"/>
    <origin xyz="0 0 -0.03" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.038" effort="40" velocity="0.2"/>
  </joint>
  <link name="finger_right">
    <inertial>
      <origin xyz="0 -0.005 -0.025" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1.08333e-05" ixy="0" ixz="0" iyy="1.20833e-05" iyz="0" izz="2.08333e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.005 -0.025" rpy="0 0 0"/>
      <geometry><box size="0.02 0.01 0.05"/></geometry>
      <material name="finger_right_mat"><color rgba="0.9 0.9 0.9 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 -0.005 -0.025" rpy="0 0 0"/>
      <geometry><box size="0.02 0.01 0.05"/></geometry>
    </collision>
  </link>
  <joint name="finger_right_joint" type="prismatic">
    <parent link="palm"/>
    <child link="finger_right"/>
    <origin xyz="0 0 -0.03" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.038" effort="40" velocity="0.2"/>
    <mimic joint="finger_left_joint" multiplier="1" offset="0"/>
  </joint>
</robot>
