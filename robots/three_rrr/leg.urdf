<?xml version='1.0' encoding='ASCII'?>
<robot name="three_rrr_leg">
  <link name="base">
    <visual name="base_visual">
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <link name="proximal">
    <inertial>
      <origin xyz="0.09 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.2"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.00054" iyz="0.0" izz="0.00054"/>
    </inertial>
    <visual name="proximal_visual">
      <geometry>
        <cylinder radius="0.006" length="0.18"/>
      </geometry>
      <origin xyz="0.09 0.0 0.0" rpy="-0.0 1.5707963267948963 0.0"/>
      <material name="link"/>
    </visual>
  </link>
  <link name="distal">
    <inertial>
      <origin xyz="0.09 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.15"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.000405" iyz="0.0" izz="0.000405"/>
    </inertial>
    <visual name="distal_visual">
      <geometry>
        <cylinder radius="0.006" length="0.18"/>
      </geometry>
      <origin xyz="0.09 0.0 0.0" rpy="-0.0 1.5707963267948963 0.0"/>
      <material name="link"/>
    </visual>
  </link>
  <link name="tip">
    <visual name="tip_visual">
      <geometry>
        <sphere radius="0.006"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <joint name="active" type="revolute">
    <parent link="base"/>
    <child link="proximal"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="10.0" velocity="20.0" lower="-6.283185307179586" upper="6.283185307179586"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="proximal"/>
    <child link="distal"/>
    <origin xyz="0.18 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="10.0" velocity="20.0" lower="-6.283185307179586" upper="6.283185307179586"/>
  </joint>
  <joint name="distal_tip" type="fixed">
    <parent link="distal"/>
    <child link="tip"/>
    <origin xyz="0.18 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <material name="link">
    <color rgba="0.25 0.45 0.75 1.0"/>
  </material>
  <material name="joint">
    <color rgba="0.85 0.35 0.2 1.0"/>
  </material>
</robot>
