<?xml version='1.0' encoding='ASCII'?>
<robot name="stewart_platform">
  <link name="attach1"/>
  <link name="plate">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="3.0"/>
      <inertia ixx="0.016975" ixy="0.0" ixz="0.0" iyy="0.016975" iyz="0.0" izz="0.03375"/>
    </inertial>
    <visual name="plate_visual">
      <geometry>
        <cylinder radius="0.15" length="0.02"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="link"/>
    </visual>
  </link>
  <link name="centre">
    <visual name="centre_visual">
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <link name="attach2"/>
  <link name="attach3"/>
  <link name="attach4"/>
  <link name="attach5"/>
  <link name="attach6"/>
  <joint name="attach1_plate" type="fixed">
    <parent link="attach1"/>
    <child link="plate"/>
    <origin xyz="-0.10606601717798213 0.10606601717798211 -0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="plate_centre" type="fixed">
    <parent link="plate"/>
    <child link="centre"/>
    <origin xyz="0.0 0.0 0.05" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="attach1_attach2" type="fixed">
    <parent link="attach1"/>
    <child link="attach2"/>
    <origin xyz="0.0 0.21213203435596423 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="attach1_attach3" type="fixed">
    <parent link="attach1"/>
    <child link="attach3"/>
    <origin xyz="-0.06724316041260402 0.2509548911213424 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="attach1_attach4" type="fixed">
    <parent link="attach1"/>
    <child link="attach4"/>
    <origin xyz="-0.25095489112134234 0.14488887394336025 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="attach1_attach5" type="fixed">
    <parent link="attach1"/>
    <child link="attach5"/>
    <origin xyz="-0.2509548911213424 0.067243160412604 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="attach1_attach6" type="fixed">
    <parent link="attach1"/>
    <child link="attach6"/>
    <origin xyz="-0.06724316041260409 -0.03882285676537814 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <material name="link">
    <color rgba="0.25 0.45 0.75 1.0"/>
  </material>
  <material name="joint">
    <color rgba="0.85 0.35 0.2 1.0"/>
  </material>
</robot>
