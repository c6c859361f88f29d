<?xml version="1.0"?>
<!--
  The bundled crab robot of uwrctl_pin (docs/crab-robot.md, "The robot": every number and
  where it comes from). A carapace (box) on a floating base and six walking legs, three per
  side: L1 (front) .. L3 (rear) on the left (+y), R1 .. R3 on the right (-y), for crab
  walking sideways along y. Each leg follows the bundled crab leg (legs/urdf_files/
  uwr_leg_3link.urdf): coxa yaw about the hip's z, femur and tibia pitch about the leg's -y
  (q > 0 lifts); at q = 0 the leg points straight out of the hip, horizontal. The hip frames
  are yawed out of the body (left +90 deg, right -90 deg), the front and rear legs splayed
  by 0.35 rad (20 deg) towards the front and the rear. A foot frame <leg>_foot (a fixed
  joint <leg>_foot_fixed) sits at the centre of a 30 mm foot sphere at the tibia's tip.
  Inertials are those of uniform solids of the collision shapes with the link's mass.
  Dry mass 45.5 kg; displaced volume 0.0291 m^3 (collision geometry); submerged weight in
  seawater (rho 1025) 34 % of the dry weight.
-->
<robot name="crab_robot">
  <material name="carapace"><color rgba="0.80 0.35 0.20 1.0"/></material>
  <material name="shell"><color rgba="0.95 0.70 0.30 1.0"/></material>
  <material name="joint"><color rgba="0.2 0.2 0.2 1.0"/></material>

  <link name="carapace">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="26"/>
      <inertia ixx="0.302467" ixy="0" ixz="0" iyy="0.563333" iyz="0" izz="0.822467"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.5 0.36 0.1"/></geometry>
      <material name="carapace"/>
    </visual>
    <collision>
      <!-- the pressure hull: volume, added mass, drag (water model) -->
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.5 0.36 0.1"/></geometry>
    </collision>
  </link>

  <!-- leg L1 -->
  <joint name="L1_coxa_yaw" type="revolute">
    <parent link="carapace"/>
    <child link="L1_coxa"/>
    <origin xyz="0.16 0.18 0" rpy="0 0 1.2207963267948965"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7" upper="0.7" effort="60" velocity="4"/>
  </joint>
  <link name="L1_coxa">
    <inertial>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.00072" ixy="0" ixz="0" iyy="0.00084" iyz="0" izz="0.00084"/>
    </inertial>
    <visual>
      <origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.08"/></geometry>
      <material name="joint"/>
    </visual>
    <collision>
      <!-- the coxa's actuator housing -->
      <origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.08"/></geometry>
    </collision>
  </link>
  <joint name="L1_femur_pitch" type="revolute">
    <parent link="L1_coxa"/>
    <child link="L1_femur"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.2" upper="1.2" effort="100" velocity="4"/>
  </joint>
  <link name="L1_femur">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.000675" ixy="0" ixz="0" iyy="0.0115875" iyz="0" izz="0.0115875"/>
    </inertial>
    <visual>
      <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.3"/></geometry>
      <material name="shell"/>
    </visual>
    <collision>
      <!-- the femur tube with the knee actuator -->
      <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.3"/></geometry>
    </collision>
  </link>
  <joint name="L1_tibia_pitch" type="revolute">
    <parent link="L1_femur"/>
    <child link="L1_tibia"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.6" upper="0.2" effort="80" velocity="4"/>
  </joint>
  <link name="L1_tibia">
    <inertial>
      <origin xyz="0.16 0 0" rpy="0 0 0"/>
      <mass value="0.7"/>
      <inertia ixx="0.0001694" ixy="0" ixz="0" iyy="0.00605803" iyz="0" izz="0.00605803"/>
    </inertial>
    <visual>
      <origin xyz="0.16 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.022" length="0.32"/></geometry>
      <material name="carapace"/>
    </visual>
    <collision>
      <!-- the tibia tube -->
      <origin xyz="0.16 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.022" length="0.32"/></geometry>
    </collision>
  </link>
  <joint name="L1_foot_fixed" type="fixed">
    <parent link="L1_tibia"/>
    <child link="L1_foot"/>
    <origin xyz="0.32 0 0" rpy="0 0 0"/>
  </joint>
  <link name="L1_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="5.4e-05" ixy="0" ixz="0" iyy="5.4e-05" iyz="0" izz="5.4e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="joint"/>
    </visual>
    <collision>
      <!-- the foot pad: seabed contact, volume -->
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
    </collision>
  </link>

  <!-- leg L2 -->
  <joint name="L2_coxa_yaw" type="revolute">
    <parent link="carapace"/>
    <child link="L2_coxa"/>
    <origin xyz="0 0.18 0" rpy="0 0 1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7" upper="0.7" effort="60" velocity="4"/>
  </joint>
  <link name="L2_coxa">
    <inertial>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.00072" ixy="0" ixz="0" iyy="0.00084" iyz="0" izz="0.00084"/>
    </inertial>
    <visual>
      <origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.08"/></geometry>
      <material name="joint"/>
    </visual>
    <collision>
      <!-- the coxa's actuator housing -->
      <origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.08"/></geometry>
    </collision>
  </link>
  <joint name="L2_femur_pitch" type="revolute">
    <parent link="L2_coxa"/>
    <child link="L2_femur"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.2" upper="1.2" effort="100" velocity="4"/>
  </joint>
  <link name="L2_femur">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.000675" ixy="0" ixz="0" iyy="0.0115875" iyz="0" izz="0.0115875"/>
    </inertial>
    <visual>
      <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.3"/></geometry>
      <material name="shell"/>
    </visual>
    <collision>
      <!-- the femur tube with the knee actuator -->
      <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.3"/></geometry>
    </collision>
  </link>
  <joint name="L2_tibia_pitch" type="revolute">
    <parent link="L2_femur"/>
    <child link="L2_tibia"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.6" upper="0.2" effort="80" velocity="4"/>
  </joint>
  <link name="L2_tibia">
    <inertial>
      <origin xyz="0.16 0 0" rpy="0 0 0"/>
      <mass value="0.7"/>
      <inertia ixx="0.0001694" ixy="0" ixz="0" iyy="0.00605803" iyz="0" izz="0.00605803"/>
    </inertial>
    <visual>
      <origin xyz="0.16 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.022" length="0.32"/></geometry>
      <material name="carapace"/>
    </visual>
    <collision>
      <!-- the tibia tube -->
      <origin xyz="0.16 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.022" length="0.32"/></geometry>
    </collision>
  </link>
  <joint name="L2_foot_fixed" type="fixed">
    <parent link="L2_tibia"/>
    <child link="L2_foot"/>
    <origin xyz="0.32 0 0" rpy="0 0 0"/>
  </joint>
  <link name="L2_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="5.4e-05" ixy="0" ixz="0" iyy="5.4e-05" iyz="0" izz="5.4e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="joint"/>
    </visual>
    <collision>
      <!-- the foot pad: seabed contact, volume -->
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
    </collision>
  </link>

  <!-- leg L3 -->
  <joint name="L3_coxa_yaw" type="revolute">
    <parent link="carapace"/>
    <child link="L3_coxa"/>
    <origin xyz="-0.16 0.18 0" rpy="0 0 1.9207963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7" upper="0.7" effort="60" velocity="4"/>
  </joint>
  <link name="L3_coxa">
    <inertial>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.00072" ixy="0" ixz="0" iyy="0.00084" iyz="0" izz="0.00084"/>
    </inertial>
    <visual>
      <origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.08"/></geometry>
      <material name="joint"/>
    </visual>
    <collision>
      <!-- the coxa's actuator housing -->
      <origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.08"/></geometry>
    </collision>
  </link>
  <joint name="L3_femur_pitch" type="revolute">
    <parent link="L3_coxa"/>
    <child link="L3_femur"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.2" upper="1.2" effort="100" velocity="4"/>
  </joint>
  <link name="L3_femur">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.000675" ixy="0" ixz="0" iyy="0.0115875" iyz="0" izz="0.0115875"/>
    </inertial>
    <visual>
      <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.3"/></geometry>
      <material name="shell"/>
    </visual>
    <collision>
      <!-- the femur tube with the knee actuator -->
      <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.3"/></geometry>
    </collision>
  </link>
  <joint name="L3_tibia_pitch" type="revolute">
    <parent link="L3_femur"/>
    <child link="L3_tibia"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.6" upper="0.2" effort="80" velocity="4"/>
  </joint>
  <link name="L3_tibia">
    <inertial>
      <origin xyz="0.16 0 0" rpy="0 0 0"/>
      <mass value="0.7"/>
      <inertia ixx="0.0001694" ixy="0" ixz="0" iyy="0.00605803" iyz="0" izz="0.00605803"/>
    </inertial>
    <visual>
      <origin xyz="0.16 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.022" length="0.32"/></geometry>
      <material name="carapace"/>
    </visual>
    <collision>
      <!-- the tibia tube -->
      <origin xyz="0.16 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.022" length="0.32"/></geometry>
    </collision>
  </link>
  <joint name="L3_foot_fixed" type="fixed">
    <parent link="L3_tibia"/>
    <child link="L3_foot"/>
    <origin xyz="0.32 0 0" rpy="0 0 0"/>
  </joint>
  <link name="L3_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="5.4e-05" ixy="0" ixz="0" iyy="5.4e-05" iyz="0" izz="5.4e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="joint"/>
    </visual>
    <collision>
      <!-- the foot pad: seabed contact, volume -->
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
    </collision>
  </link>

  <!-- leg R1 -->
  <joint name="R1_coxa_yaw" type="revolute">
    <parent link="carapace"/>
    <child link="R1_coxa"/>
    <origin xyz="0.16 -0.18 0" rpy="0 0 -1.2207963267948965"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7" upper="0.7" effort="60" velocity="4"/>
  </joint>
  <link name="R1_coxa">
    <inertial>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.00072" ixy="0" ixz="0" iyy="0.00084" iyz="0" izz="0.00084"/>
    </inertial>
    <visual>
      <origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.08"/></geometry>
      <material name="joint"/>
    </visual>
    <collision>
      <!-- the coxa's actuator housing -->
      <origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.08"/></geometry>
    </collision>
  </link>
  <joint name="R1_femur_pitch" type="revolute">
    <parent link="R1_coxa"/>
    <child link="R1_femur"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.2" upper="1.2" effort="100" velocity="4"/>
  </joint>
  <link name="R1_femur">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.000675" ixy="0" ixz="0" iyy="0.0115875" iyz="0" izz="0.0115875"/>
    </inertial>
    <visual>
      <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.3"/></geometry>
      <material name="shell"/>
    </visual>
    <collision>
      <!-- the femur tube with the knee actuator -->
      <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.3"/></geometry>
    </collision>
  </link>
  <joint name="R1_tibia_pitch" type="revolute">
    <parent link="R1_femur"/>
    <child link="R1_tibia"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.6" upper="0.2" effort="80" velocity="4"/>
  </joint>
  <link name="R1_tibia">
    <inertial>
      <origin xyz="0.16 0 0" rpy="0 0 0"/>
      <mass value="0.7"/>
      <inertia ixx="0.0001694" ixy="0" ixz="0" iyy="0.00605803" iyz="0" izz="0.00605803"/>
    </inertial>
    <visual>
      <origin xyz="0.16 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.022" length="0.32"/></geometry>
      <material name="carapace"/>
    </visual>
    <collision>
      <!-- the tibia tube -->
      <origin xyz="0.16 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.022" length="0.32"/></geometry>
    </collision>
  </link>
  <joint name="R1_foot_fixed" type="fixed">
    <parent link="R1_tibia"/>
    <child link="R1_foot"/>
    <origin xyz="0.32 0 0" rpy="0 0 0"/>
  </joint>
  <link name="R1_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="5.4e-05" ixy="0" ixz="0" iyy="5.4e-05" iyz="0" izz="5.4e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="joint"/>
    </visual>
    <collision>
      <!-- the foot pad: seabed contact, volume -->
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
    </collision>
  </link>

  <!-- leg R2 -->
  <joint name="R2_coxa_yaw" type="revolute">
    <parent link="carapace"/>
    <child link="R2_coxa"/>
    <origin xyz="0 -0.18 0" rpy="0 0 -1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7" upper="0.7" effort="60" velocity="4"/>
  </joint>
  <link name="R2_coxa">
    <inertial>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.00072" ixy="0" ixz="0" iyy="0.00084" iyz="0" izz="0.00084"/>
    </inertial>
    <visual>
      <origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.08"/></geometry>
      <material name="joint"/>
    </visual>
    <collision>
      <!-- the coxa's actuator housing -->
      <origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.08"/></geometry>
    </collision>
  </link>
  <joint name="R2_femur_pitch" type="revolute">
    <parent link="R2_coxa"/>
    <child link="R2_femur"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.2" upper="1.2" effort="100" velocity="4"/>
  </joint>
  <link name="R2_femur">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.000675" ixy="0" ixz="0" iyy="0.0115875" iyz="0" izz="0.0115875"/>
    </inertial>
    <visual>
      <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.3"/></geometry>
      <material name="shell"/>
    </visual>
    <collision>
      <!-- the femur tube with the knee actuator -->
      <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.3"/></geometry>
    </collision>
  </link>
  <joint name="R2_tibia_pitch" type="revolute">
    <parent link="R2_femur"/>
    <child link="R2_tibia"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.6" upper="0.2" effort="80" velocity="4"/>
  </joint>
  <link name="R2_tibia">
    <inertial>
      <origin xyz="0.16 0 0" rpy="0 0 0"/>
      <mass value="0.7"/>
      <inertia ixx="0.0001694" ixy="0" ixz="0" iyy="0.00605803" iyz="0" izz="0.00605803"/>
    </inertial>
    <visual>
      <origin xyz="0.16 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.022" length="0.32"/></geometry>
      <material name="carapace"/>
    </visual>
    <collision>
      <!-- the tibia tube -->
      <origin xyz="0.16 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.022" length="0.32"/></geometry>
    </collision>
  </link>
  <joint name="R2_foot_fixed" type="fixed">
    <parent link="R2_tibia"/>
    <child link="R2_foot"/>
    <origin xyz="0.32 0 0" rpy="0 0 0"/>
  </joint>
  <link name="R2_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="5.4e-05" ixy="0" ixz="0" iyy="5.4e-05" iyz="0" izz="5.4e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="joint"/>
    </visual>
    <collision>
      <!-- the foot pad: seabed contact, volume -->
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
    </collision>
  </link>

  <!-- leg R3 -->
  <joint name="R3_coxa_yaw" type="revolute">
    <parent link="carapace"/>
    <child link="R3_coxa"/>
    <origin xyz="-0.16 -0.18 0" rpy="0 0 -1.9207963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7" upper="0.7" effort="60" velocity="4"/>
  </joint>
  <link name="R3_coxa">
    <inertial>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.00072" ixy="0" ixz="0" iyy="0.00084" iyz="0" izz="0.00084"/>
    </inertial>
    <visual>
      <origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.08"/></geometry>
      <material name="joint"/>
    </visual>
    <collision>
      <!-- the coxa's actuator housing -->
      <origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.08"/></geometry>
    </collision>
  </link>
  <joint name="R3_femur_pitch" type="revolute">
    <parent link="R3_coxa"/>
    <child link="R3_femur"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.2" upper="1.2" effort="100" velocity="4"/>
  </joint>
  <link name="R3_femur">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.000675" ixy="0" ixz="0" iyy="0.0115875" iyz="0" izz="0.0115875"/>
    </inertial>
    <visual>
      <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.3"/></geometry>
      <material name="shell"/>
    </visual>
    <collision>
      <!-- the femur tube with the knee actuator -->
      <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.3"/></geometry>
    </collision>
  </link>
  <joint name="R3_tibia_pitch" type="revolute">
    <parent link="R3_femur"/>
    <child link="R3_tibia"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.6" upper="0.2" effort="80" velocity="4"/>
  </joint>
  <link name="R3_tibia">
    <inertial>
      <origin xyz="0.16 0 0" rpy="0 0 0"/>
      <mass value="0.7"/>
      <inertia ixx="0.0001694" ixy="0" ixz="0" iyy="0.00605803" iyz="0" izz="0.00605803"/>
    </inertial>
    <visual>
      <origin xyz="0.16 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.022" length="0.32"/></geometry>
      <material name="carapace"/>
    </visual>
    <collision>
      <!-- the tibia tube -->
      <origin xyz="0.16 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.022" length="0.32"/></geometry>
    </collision>
  </link>
  <joint name="R3_foot_fixed" type="fixed">
    <parent link="R3_tibia"/>
    <child link="R3_foot"/>
    <origin xyz="0.32 0 0" rpy="0 0 0"/>
  </joint>
  <link name="R3_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="5.4e-05" ixy="0" ixz="0" iyy="5.4e-05" iyz="0" izz="5.4e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="joint"/>
    </visual>
    <collision>
      <!-- the foot pad: seabed contact, volume -->
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
    </collision>
  </link>

</robot>
