<?xml version='1.0' encoding='ASCII'?>
<robot name="delta_platform">
  <link name="attach1"/>
  <link name="plate">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.4"/>
      <inertia ixx="0.00025333333333333344" ixy="0.0" ixz="0.0" iyy="0.00025333333333333344" iyz="0.0" izz="0.0005000000000000001"/>
    </inertial>
    <visual name="plate_visual">
      <geometry>
        <cylinder radius="0.05" length="0.01"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="link"/>
    </visual>
  </link>
  <link name="centre">
    <visual name="centre_visual">
      <geometry>
        <sphere radius="0.008"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <link name="attach2"/>
  <link name="attach3"/>
  <joint name="attach1_plate" type="fixed">
    <parent link="attach1"/>
    <child link="plate"/>
    <origin xyz="-0.05 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="plate_centre" type="fixed">
    <parent link="plate"/>
    <child link="centre"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="plate_attach2" type="fixed">
    <parent link="plate"/>
    <child link="attach2"/>
    <origin xyz="-0.02499999999999999 0.04330127018922194 0.0" rpy="0.0 -0.0 2.0943951023931953"/>
  </joint>
  <joint name="plate_attach3" type="fixed">
    <parent link="plate"/>
    <child link="attach3"/>
    <origin xyz="-0.02499999999999999 -0.04330127018922194 0.0" rpy="0.0 0.0 -2.0943951023931953"/>
  </joint>
  <material name="link">
    <color rgba="0.25 0.45 0.75 1.0"/>
  </material>
  <material name="joint">
    <color rgba="0.85 0.35 0.2 1.0"/>
  </material>
</robot>
