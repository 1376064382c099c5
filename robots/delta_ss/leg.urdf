<?xml version='1.0' encoding='ASCII'?>
<robot name="delta_ss_leg">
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
      <origin xyz="0.125 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0015624999999999999" iyz="0.0" izz="0.0015624999999999999"/>
    </inertial>
    <visual name="upper_arm_visual">
      <geometry>
        <cylinder radius="0.012" length="0.25"/>
      </geometry>
      <origin xyz="0.125 0.0 0.0" rpy="-0.0 1.5707963267948963 0.0"/>
      <material name="link"/>
    </visual>
  </link>
  <link name="arm_tip"/>
  <link name="forearm_a">
    <inertial>
      <origin xyz="0.0 0.0 -0.3" rpy="0.0 -0.0 0.0"/>
      <mass value="0.08"/>
      <inertia ixx="0.0024" ixy="0.0" ixz="0.0" iyy="0.0024" iyz="0.0" izz="0.0"/>
    </inertial>
    <visual name="forearm_a_visual">
      <geometry>
        <cylinder radius="0.005" length="0.6"/>
      </geometry>
      <origin xyz="0.0 0.0 -0.3" rpy="3.141592653589793 0.0 0.0"/>
      <material name="link"/>
    </visual>
  </link>
  <link name="forearm_b">
    <inertial>
      <origin xyz="0.0 0.0 -0.3" rpy="0.0 -0.0 0.0"/>
      <mass value="0.08"/>
      <inertia ixx="0.0024" ixy="0.0" ixz="0.0" iyy="0.0024" iyz="0.0" izz="0.0"/>
    </inertial>
    <visual name="forearm_b_visual">
      <geometry>
        <cylinder radius="0.005" length="0.6"/>
      </geometry>
      <origin xyz="0.0 0.0 -0.3" rpy="3.141592653589793 0.0 0.0"/>
      <material name="link"/>
    </visual>
  </link>
  <link name="tip_a">
    <visual name="tip_a_visual">
      <geometry>
        <sphere radius="0.008"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <link name="tip_b">
    <visual name="tip_b_visual">
      <geometry>
        <sphere radius="0.008"/>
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
  <joint name="upper_arm_tip" type="fixed">
    <parent link="upper_arm"/>
    <child link="arm_tip"/>
    <origin xyz="0.25 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="elbow_a" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm_a"/>
    <origin xyz="0.25 0.03 0.0" rpy="0.0 0.13352726601915232 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="10.0" velocity="20.0" lower="-6.283185307179586" upper="6.283185307179586"/>
  </joint>
  <joint name="elbow_b" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm_b"/>
    <origin xyz="0.25 -0.03 0.0" rpy="0.0 0.13352726601915232 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="10.0" velocity="20.0" lower="-6.283185307179586" upper="6.283185307179586"/>
  </joint>
  <joint name="forearm_a_tip" type="fixed">
    <parent link="forearm_a"/>
    <child link="tip_a"/>
    <origin xyz="0.0 0.0 -0.6" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="forearm_b_tip" type="fixed">
    <parent link="forearm_b"/>
    <child link="tip_b"/>
    <origin xyz="0.0 0.0 -0.6" rpy="0.0 -0.0 0.0"/>
  </joint>
  <material name="link">
    <color rgba="0.25 0.45 0.75 1.0"/>
  </material>
  <material name="joint">
    <color rgba="0.85 0.35 0.2 1.0"/>
  </material>
</robot>
