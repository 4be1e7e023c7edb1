<?xml version="1.0"?>
<robot name="arm7">
  <link name="base"/>
  <joint name="arm_joint_1" type="revolute">
    <parent link="base"/>
    <child link="link_1"/>
    <origin xyz="0 0 0.1000" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="200" velocity="5"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="link_1">
    <inertial>
      <origin xyz="0.02 0.01 0.1500" rpy="0 0 0"/>
      <mass value="4.0000"/>
      <inertia ixx="0.030900" ixy="0" ixz="0" iyy="0.030900" iyz="0" izz="0.001800"/>
    </inertial>
  </link>
  <joint name="arm_joint_2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0 0 0.3000" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14" upper="3.14" effort="200" velocity="5"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="link_2">
    <inertial>
      <origin xyz="0.02 0.01 0.1500" rpy="0 0 0"/>
      <mass value="3.5000"/>
      <inertia ixx="0.027037" ixy="0" ixz="0" iyy="0.027037" iyz="0" izz="0.001575"/>
    </inertial>
  </link>
  <joint name="arm_joint_3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0 0 0.3000" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="200" velocity="5"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="link_3">
    <inertial>
      <origin xyz="0.02 0.01 0.1500" rpy="0 0 0"/>
      <mass value="2.5000"/>
      <inertia ixx="0.019312" ixy="0" ixz="0" iyy="0.019312" iyz="0" izz="0.001125"/>
    </inertial>
  </link>
  <joint name="arm_joint_4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0 0 0.3000" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14" upper="3.14" effort="200" velocity="5"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="link_4">
    <inertial>
      <origin xyz="0.02 0.01 0.1250" rpy="0 0 0"/>
      <mass value="2.0000"/>
      <inertia ixx="0.010867" ixy="0" ixz="0" iyy="0.010867" iyz="0" izz="0.000900"/>
    </inertial>
  </link>
  <joint name="arm_joint_5" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0 0 0.2500" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="200" velocity="5"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="link_5">
    <inertial>
      <origin xyz="0.02 0.01 0.1000" rpy="0 0 0"/>
      <mass value="1.2000"/>
      <inertia ixx="0.004270" ixy="0" ixz="0" iyy="0.004270" iyz="0" izz="0.000540"/>
    </inertial>
  </link>
  <joint name="arm_joint_6" type="revolute">
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="0 0 0.2000" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14" upper="3.14" effort="200" velocity="5"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="link_6">
    <inertial>
      <origin xyz="0.02 0.01 0.0500" rpy="0 0 0"/>
      <mass value="0.8000"/>
      <inertia ixx="0.000847" ixy="0" ixz="0" iyy="0.000847" iyz="0" izz="0.000360"/>
    </inertial>
  </link>
  <joint name="arm_joint_7" type="revolute">
    <parent link="link_6"/>
    <child link="link_7"/>
    <origin xyz="0 0 0.1000" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="200" velocity="5"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="link_7">
    <inertial>
      <origin xyz="0.02 0.01 0.0400" rpy="0 0 0"/>
      <mass value="0.4000"/>
      <inertia ixx="0.000303" ixy="0" ixz="0" iyy="0.000303" iyz="0" izz="0.000180"/>
    </inertial>
  </link>
</robot>
