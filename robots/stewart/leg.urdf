<?xml version='1.0' encoding='ASCII'?>
<robot name="stewart_leg">
  <link name="base">
    <visual name="base_visual">
      <geometry>
        <sphere radius="0.015"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <link name="cylinder">
    <inertial>
      <origin xyz="0.0 0.0 0.15" rpy="0.0 -0.0 0.0"/>
      <mass value="0.35"/>
      <inertia ixx="0.002625" ixy="0.0" ixz="0.0" iyy="0.002625" iyz="0.0" izz="0.0"/>
    </inertial>
    <visual name="cylinder_visual">
      <geometry>
        <cylinder radius="0.015" length="0.3"/>
      </geometry>
      <origin xyz="0.0 0.0 0.15" rpy="0.0 -0.0 0.0"/>
      <material name="link"/>
    </visual>
  </link>
  <link name="cylinder_end"/>
  <link name="piston">
    <inertial>
      <origin xyz="0.0 0.0 -0.15" rpy="0.0 -0.0 0.0"/>
      <mass value="0.2"/>
      <inertia ixx="0.0014999999999999998" ixy="0.0" ixz="0.0" iyy="0.0014999999999999998" iyz="0.0" izz="0.0"/>
    </inertial>
    <visual name="piston_visual">
      <geometry>
        <cylinder radius="0.008" length="0.3"/>
      </geometry>
      <origin xyz="0.0 0.0 -0.15" rpy="0.0 -0.0 0.0"/>
      <material name="link"/>
    </visual>
  </link>
  <link name="piston_foot"/>
  <joint name="u" type="revolute">
    <parent link="base"/>
    <child link="cylinder"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit effort="10.0" velocity="20.0" lower="-6.283185307179586" upper="6.283185307179586"/>
  </joint>
  <joint name="cylinder_top" type="fixed">
    <parent link="cylinder"/>
    <child link="cylinder_end"/>
    <origin xyz="0.0 0.0 0.3" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="slider" type="prismatic">
    <parent link="cylinder"/>
    <child link="piston"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="10.0" velocity="20.0" lower="-6.283185307179586" upper="6.283185307179586"/>
  </joint>
  <joint name="piston_bottom" type="fixed">
    <parent link="piston"/>
    <child link="piston_foot"/>
    <origin xyz="0.0 0.0 -0.3" rpy="0.0 -0.0 0.0"/>
  </joint>
  <material name="link">
    <color rgba="0.25 0.45 0.75 1.0"/>
  </material>
  <material name="joint">
    <color rgba="0.85 0.35 0.2 1.0"/>
  </material>
</robot>
