<?xml version='1.0' encoding='ASCII'?>
<robot name="three_rrr_platform">
  <link name="vertex1">
    <visual name="vertex1_visual">
      <geometry>
        <sphere radius="0.006"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <link name="plate">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.3"/>
      <inertia ixx="0.00037500000000000006" ixy="0.0" ixz="0.0" iyy="0.00037500000000000006" iyz="0.0" izz="0.0007500000000000001"/>
    </inertial>
    <visual name="plate_visual">
      <geometry>
        <cylinder radius="0.1" length="0.006"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="link"/>
    </visual>
  </link>
  <link name="centre"/>
  <link name="vertex2">
    <visual name="vertex2_visual">
      <geometry>
        <sphere radius="0.006"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <link name="vertex3">
    <visual name="vertex3_visual">
      <geometry>
        <sphere radius="0.006"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <joint name="vertex1_plate" type="fixed">
    <parent link="vertex1"/>
    <child link="plate"/>
    <origin xyz="0.1 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="plate_centre" type="fixed">
    <parent link="plate"/>
    <child link="centre"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="plate_vertex2" type="fixed">
    <parent link="plate"/>
    <child link="vertex2"/>
    <origin xyz="0.05 -0.08660254037844387 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="plate_vertex3" type="fixed">
    <parent link="plate"/>
    <child link="vertex3"/>
    <origin xyz="0.05 0.08660254037844387 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <material name="link">
    <color rgba="0.25 0.45 0.75 1.0"/>
  </material>
  <material name="joint">
    <color rgba="0.85 0.35 0.2 1.0"/>
  </material>
</robot>
