<?xml version="1.0"?>
<!--
  The two-link underwater walking robot leg of the paper's Sect. 4.

  Joint angles are measured from the horizontal in the vertical x-z plane (gravity along -z,
  use g = 9.8 as the paper does): both joints turn about -y, so q > 0 lifts the link.

  Link 1 cannot be taken literally: m1 = 1.02 kg at l1/2 = 0.5 m with J1 = 0.21 kg m^2 about
  joint 1 needs a negative inertia about its centre of mass. Only its first moment about
  joint 1 (0.5 m1 l1 = 0.51 kg m) and its second moment (J1 = 0.21 kg m^2) enter the 2-DoF
  dynamics, so this link 1 carries m' = 2.04 kg at c' = 0.25 m with Iyy = 0.0825 kg m^2:
  m' c' = 0.51 and m' c'^2 + Iyy = 0.21. M, C and g equal the printed ones exactly.
  Link 2 is as printed: m2 = 1.12 kg at l2/2 = 0.5 m, J2 = 0.42 kg m^2 about its centre.
-->
<robot name="uwr_leg_2link">
  <material name="hull"><color rgba="0.85 0.55 0.15 1.0"/></material>
  <material name="shell"><color rgba="0.20 0.45 0.75 1.0"/></material>
  <material name="joint"><color rgba="0.2 0.2 0.2 1.0"/></material>

  <link name="body">
    <visual>
      <origin xyz="-0.15 0 0" rpy="0 0 0"/>
      <geometry><box size="0.3 0.3 0.2"/></geometry>
      <material name="joint"/>
    </visual>
  </link>

  <joint name="J1" type="revolute">
    <parent link="body"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="500" velocity="30"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="2.04"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.0825" iyz="0" izz="0.0825"/>
    </inertial>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <geometry><box size="1.0 0.08 0.08"/></geometry>
      <material name="hull"/>
    </visual>
    <collision>
      <!-- a 30 mm tube along the link (water model: volume, added mass, drag) -->
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.015" length="1.0"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.07" length="0.12"/></geometry>
      <material name="joint"/>
    </visual>
  </link>

  <joint name="J2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="500" velocity="30"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="1.12"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.42" iyz="0" izz="0.42"/>
    </inertial>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <geometry><box size="1.0 0.06 0.06"/></geometry>
      <material name="shell"/>
    </visual>
    <collision>
      <!-- a 30 mm tube along the link (water model: volume, added mass, drag) -->
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.015" length="1.0"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.06" length="0.1"/></geometry>
      <material name="joint"/>
    </visual>
    <visual>
      <origin xyz="1.0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="joint"/>
    </visual>
  </link>
</robot>
