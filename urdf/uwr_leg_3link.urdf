<?xml version="1.0"?>
<!--
  A crab-like walking leg for N-link demos: coxa yaw (about z), femur pitch and tibia pitch
  (about -y, so q > 0 lifts). At q = 0 the femur and tibia point out along +x, horizontal.
  Masses and lengths are those of a ~10 kg hexapod's leg; gravity along -z.
-->
<robot name="uwr_leg_3link">
  <material name="hull"><color rgba="0.80 0.35 0.20 1.0"/></material>
  <material name="shell"><color rgba="0.95 0.70 0.30 1.0"/></material>
  <material name="joint"><color rgba="0.2 0.2 0.2 1.0"/></material>

  <link name="body">
    <visual>
      <origin xyz="-0.1 0 0" rpy="0 0 0"/>
      <geometry><box size="0.2 0.2 0.08"/></geometry>
      <material name="joint"/>
    </visual>
  </link>

  <joint name="coxa_yaw" type="revolute">
    <parent link="body"/>
    <child link="coxa"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.8" upper="0.8" effort="40" velocity="8"/>
  </joint>

  <link name="coxa">
    <inertial>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <mass value="0.30"/>
      <inertia ixx="0.00012" ixy="0" ixz="0" iyy="0.00030" iyz="0" izz="0.00030"/>
    </inertial>
    <visual>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <geometry><box size="0.08 0.05 0.05"/></geometry>
      <material name="hull"/>
    </visual>
    <collision>
      <!-- a 50 mm housing (water model: volume, added mass, drag) -->
      <origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.025" length="0.08"/></geometry>
    </collision>
  </link>

  <joint name="femur_pitch" type="revolute">
    <parent link="coxa"/>
    <child link="femur"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.2" upper="1.2" effort="40" velocity="8"/>
  </joint>

  <link name="femur">
    <inertial>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <mass value="0.80"/>
      <inertia ixx="0.00020" ixy="0" ixz="0" iyy="0.00427" iyz="0" izz="0.00427"/>
    </inertial>
    <visual>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.25 0.04 0.04"/></geometry>
      <material name="shell"/>
    </visual>
    <collision>
      <!-- a 40 mm tube (water model: volume, added mass, drag) -->
      <origin xyz="0.125 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.25"/></geometry>
    </collision>
  </link>

  <joint name="tibia_pitch" type="revolute">
    <parent link="femur"/>
    <child link="tibia"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.4" upper="0.2" effort="30" velocity="8"/>
  </joint>

  <link name="tibia">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="0.50"/>
      <inertia ixx="0.00008" ixy="0" ixz="0" iyy="0.00379" iyz="0" izz="0.00379"/>
    </inertial>
    <visual>
      <origin xyz="0.15 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.015" length="0.3"/></geometry>
      <material name="hull"/>
    </visual>
    <collision>
      <!-- a 30 mm tube (water model: volume, added mass, drag) -->
      <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.015" length="0.3"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.3 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
      <material name="joint"/>
    </visual>
  </link>
</robot>
