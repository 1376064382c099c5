<?xml version='1.0' encoding='ASCII'?>
<robot name="delta_leg">
  <link name="base">
    <visual name="base_visual">
      <geometry>
        <sphere radius="0.015"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0.1 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.35"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0011666666666666668" iyz="0.0" izz="0.0011666666666666668"/>
    </inertial>
    <visual name="upper_arm_visual">
      <geometry>
        <cylinder radius="0.01" length="0.2"/>
      </geometry>
      <origin xyz="0.1 0.0 0.0" rpy="-0.0 1.5707963267948963 0.0"/>
      <material name="link"/>
    </visual>
  </link>
  <link name="elbow_cross">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.02"/>
      <inertia ixx="1.1520000000000002e-06" ixy="0.0" ixz="0.0" iyy="1.1520000000000002e-06" iyz="0.0" izz="1.1520000000000002e-06"/>
    </inertial>
    <visual name="elbow_cross_visual">
      <geometry>
        <sphere radius="0.012"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <link name="forearm">
    <inertial>
      <origin xyz="0.0 0.0 -0.225" rpy="0.0 -0.0 0.0"/>
      <mass value="0.15"/>
      <inertia ixx="0.00253125" ixy="0.0" ixz="0.0" iyy="0.00253125" iyz="0.0" izz="0.0"/>
    </inertial>
    <visual name="forearm_visual">
      <geometry>
        <cylinder radius="0.006" length="0.45"/>
      </geometry>
      <origin xyz="0.0 0.0 -0.225" rpy="3.141592653589793 0.0 0.0"/>
      <material name="link"/>
    </visual>
  </link>
  <link name="wrist_cross">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.02"/>
      <inertia ixx="1.1520000000000002e-06" ixy="0.0" ixz="0.0" iyy="1.1520000000000002e-06" iyz="0.0" izz="1.1520000000000002e-06"/>
    </inertial>
    <visual name="wrist_cross_visual">
      <geometry>
        <sphere radius="0.012"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <link name="end">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.02"/>
      <inertia ixx="1.1520000000000002e-06" ixy="0.0" ixz="0.0" iyy="1.1520000000000002e-06" iyz="0.0" izz="1.1520000000000002e-06"/>
    </inertial>
    <visual name="end_visual">
      <geometry>
        <sphere radius="0.012"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="upper_arm"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="10.0" velocity="20.0" lower="-6.283185307179586" upper="6.283185307179586"/>
  </joint>
  <joint name="elbow_1" type="revolute">
    <parent link="upper_arm"/>
    <child link="elbow_cross"/>
    <origin xyz="0.2 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="10.0" velocity="20.0" lower="-6.283185307179586" upper="6.283185307179586"/>
  </joint>
  <joint name="elbow_2" type="revolute">
    <parent link="elbow_cross"/>
    <child link="forearm"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit effort="10.0" velocity="20.0" lower="-6.283185307179586" upper="6.283185307179586"/>
  </joint>
  <joint name="wrist_1" type="revolute">
    <parent link="forearm"/>
    <child link="wrist_cross"/>
    <origin xyz="0.0 0.0 -0.45" rpy="0.0 -0.0 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit effort="10.0" velocity="20.0" lower="-6.283185307179586" upper="6.283185307179586"/>
  </joint>
  <joint name="wrist_2" type="revolute">
    <parent link="wrist_cross"/>
    <child link="end"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="10.0" velocity="20.0" lower="-6.283185307179586" upper="6.283185307179586"/>
  </joint>
  <material name="link">
    <color rgba="0.25 0.45 0.75 1.0"/>
  </material>
  <material name="joint">
    <color rgba="0.85 0.35 0.2 1.0"/>
  </material>
</robot>
