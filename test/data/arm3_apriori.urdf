<?xml version="1.0"?>
<robot name="arm3_apriori">
  <link name="base"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="link_1"/>
    <origin xyz="0 0 0.1000" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="200" velocity="5"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="link_1">
    <inertial>
      <origin xyz="0.02 0.01 0.2000" rpy="0 0 0"/>
      <mass value="3.7500"/>
      <inertia ixx="0.050844" ixy="0" ixz="0" iyy="0.050844" iyz="0" izz="0.001687"/>
    </inertial>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0 0 0.4000" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14" upper="3.14" effort="200" velocity="5"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="link_2">
    <inertial>
      <origin xyz="0.02 0.01 0.1750" rpy="0 0 0"/>
      <mass value="1.6000"/>
      <inertia ixx="0.016693" ixy="0" ixz="0" iyy="0.016693" iyz="0" izz="0.000720"/>
    </inertial>
  </link>
  <joint name="wrist" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0 0 0.3500" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14" upper="3.14" effort="200" velocity="5"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="link_3">
    <inertial>
      <origin xyz="0.02 0.01 0.1000" rpy="0 0 0"/>
      <mass value="1.3000"/>
      <inertia ixx="0.004626" ixy="0" ixz="0" iyy="0.004626" iyz="0" izz="0.000585"/>
    </inertial>
  </link>
</robot>
