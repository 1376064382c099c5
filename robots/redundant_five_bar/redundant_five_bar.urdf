<?xml version='1.0' encoding='ASCII'?>
<robot name="redundant_five_bar">
  <link name="base">
    <visual name="base_visual">
      <geometry>
        <sphere radius="0.008"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <link name="AB">
    <inertial>
      <origin xyz="0.09 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.21"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0005669999999999999" iyz="0.0" izz="0.0005669999999999999"/>
    </inertial>
    <visual name="AB_visual">
      <geometry>
        <cylinder radius="0.006" length="0.18"/>
      </geometry>
      <origin xyz="0.09 0.0 0.0" rpy="-0.0 1.5707963267948963 0.0"/>
      <material name="link"/>
    </visual>
  </link>
  <link name="BC">
    <inertial>
      <origin xyz="0.095 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.19"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0005715833333333333" iyz="0.0" izz="0.0005715833333333333"/>
    </inertial>
    <visual name="BC_visual">
      <geometry>
        <cylinder radius="0.006" length="0.19"/>
      </geometry>
      <origin xyz="0.095 0.0 0.0" rpy="-0.0 1.5707963267948963 0.0"/>
      <material name="link"/>
    </visual>
  </link>
  <link name="DE">
    <inertial>
      <origin xyz="0.105 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.2"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.000735" iyz="0.0" izz="0.000735"/>
    </inertial>
    <visual name="DE_visual">
      <geometry>
        <cylinder radius="0.006" length="0.21"/>
      </geometry>
      <origin xyz="0.105 0.0 0.0" rpy="-0.0 1.5707963267948963 0.0"/>
      <material name="link"/>
    </visual>
  </link>
  <link name="CD">
    <inertial>
      <origin xyz="0.1 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.21"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0007000000000000001" iyz="0.0" izz="0.0007000000000000001"/>
    </inertial>
    <visual name="CD_visual">
      <geometry>
        <cylinder radius="0.006" length="0.2"/>
      </geometry>
      <origin xyz="0.1 0.0 0.0" rpy="-0.0 1.5707963267948963 0.0"/>
      <material name="link"/>
    </visual>
  </link>
  <link name="FG">
    <inertial>
      <origin xyz="0.095 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.19"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0005715833333333333" iyz="0.0" izz="0.0005715833333333333"/>
    </inertial>
    <visual name="FG_visual">
      <geometry>
        <cylinder radius="0.006" length="0.19"/>
      </geometry>
      <origin xyz="0.095 0.0 0.0" rpy="-0.0 1.5707963267948963 0.0"/>
      <material name="link"/>
    </visual>
  </link>
  <link name="GC">
    <inertial>
      <origin xyz="0.105 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.21"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0007717499999999999" iyz="0.0" izz="0.0007717499999999999"/>
    </inertial>
    <visual name="GC_visual">
      <geometry>
        <cylinder radius="0.006" length="0.21"/>
      </geometry>
      <origin xyz="0.105 0.0 0.0" rpy="-0.0 1.5707963267948963 0.0"/>
      <material name="link"/>
    </visual>
  </link>
  <link name="C">
    <visual name="C_visual">
      <geometry>
        <sphere radius="0.008"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <link name="C_right"/>
  <link name="C_top"/>
  <joint name="A" type="revolute">
    <parent link="base"/>
    <child link="AB"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="10.0" velocity="20.0" lower="-6.283185307179586" upper="6.283185307179586"/>
  </joint>
  <joint name="B" type="revolute">
    <parent link="AB"/>
    <child link="BC"/>
    <origin xyz="0.18 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="10.0" velocity="20.0" lower="-6.283185307179586" upper="6.283185307179586"/>
  </joint>
  <joint name="C_tip" type="fixed">
    <parent link="BC"/>
    <child link="C"/>
    <origin xyz="0.19 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="E" type="revolute">
    <parent link="base"/>
    <child link="DE"/>
    <origin xyz="0.21 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="10.0" velocity="20.0" lower="-6.283185307179586" upper="6.283185307179586"/>
  </joint>
  <joint name="D" type="revolute">
    <parent link="DE"/>
    <child link="CD"/>
    <origin xyz="0.21 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="10.0" velocity="20.0" lower="-6.283185307179586" upper="6.283185307179586"/>
  </joint>
  <joint name="C_right_tip" type="fixed">
    <parent link="CD"/>
    <child link="C_right"/>
    <origin xyz="0.2 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="F" type="revolute">
    <parent link="base"/>
    <child link="FG"/>
    <origin xyz="0.105 0.5 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="10.0" velocity="20.0" lower="-6.283185307179586" upper="6.283185307179586"/>
  </joint>
  <joint name="G" type="revolute">
    <parent link="FG"/>
    <child link="GC"/>
    <origin xyz="0.19 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="10.0" velocity="20.0" lower="-6.283185307179586" upper="6.283185307179586"/>
  </joint>
  <joint name="C_top_tip" type="fixed">
    <parent link="GC"/>
    <child link="C_top"/>
    <origin xyz="0.21 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <material name="link">
    <color rgba="0.25 0.45 0.75 1.0"/>
  </material>
  <material name="joint">
    <color rgba="0.85 0.35 0.2 1.0"/>
  </material>
</robot>
