<?xml version='1.0' encoding='ASCII'?>
<robot name="delta_ss_platform">
  <link name="root"/>
  <link name="plate">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0004825" ixy="0.0" ixz="0.0" iyy="0.0004825" iyz="0.0" izz="0.00096"/>
    </inertial>
    <visual name="plate_visual">
      <geometry>
        <cylinder radius="0.08" length="0.01"/>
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
  <link name="attach1a">
    <visual name="attach1a_visual">
      <geometry>
        <sphere radius="0.008"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <link name="attach1b">
    <visual name="attach1b_visual">
      <geometry>
        <sphere radius="0.008"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <link name="attach2a">
    <visual name="attach2a_visual">
      <geometry>
        <sphere radius="0.008"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <link name="attach2b">
    <visual name="attach2b_visual">
      <geometry>
        <sphere radius="0.008"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <link name="attach3a">
    <visual name="attach3a_visual">
      <geometry>
        <sphere radius="0.008"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <link name="attach3b">
    <visual name="attach3b_visual">
      <geometry>
        <sphere radius="0.008"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <joint name="root_plate" type="fixed">
    <parent link="root"/>
    <child link="plate"/>
    <origin xyz="-0.03958755194328479 -0.03 -0.030542195912175815" rpy="0.0 -0.6571260416174511 0.0"/>
  </joint>
  <joint name="plate_centre" type="fixed">
    <parent link="plate"/>
    <child link="centre"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="plate_attach1a" type="fixed">
    <parent link="plate"/>
    <child link="attach1a"/>
    <origin xyz="0.05 0.03 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="plate_attach1b" type="fixed">
    <parent link="plate"/>
    <child link="attach1b"/>
    <origin xyz="0.05 -0.03 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="plate_attach2a" type="fixed">
    <parent link="plate"/>
    <child link="attach2a"/>
    <origin xyz="-0.050980762113533154 0.028301270189221947 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="plate_attach2b" type="fixed">
    <parent link="plate"/>
    <child link="attach2b"/>
    <origin xyz="0.0009807621135331686 0.05830127018922193 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="plate_attach3a" type="fixed">
    <parent link="plate"/>
    <child link="attach3a"/>
    <origin xyz="0.0009807621135331686 -0.05830127018922193 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="plate_attach3b" type="fixed">
    <parent link="plate"/>
    <child link="attach3b"/>
    <origin xyz="-0.050980762113533154 -0.028301270189221947 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <material name="link">
    <color rgba="0.25 0.45 0.75 1.0"/>
  </material>
  <material name="joint">
    <color rgba="0.85 0.35 0.2 1.0"/>
  </material>
</robot>
