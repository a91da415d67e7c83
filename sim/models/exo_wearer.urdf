<?xml version="1.0"?>
<!--
  A 70 kg, 1.75 m adult wearing a hip-knee exoskeleton, for the exo simulator (Z up, X forward,
  Y to the left; every link frame sits at its proximal joint). This file is the one source of the
  body's dimensions: the simulator's physics, its contact model and its motion planner all read
  them from here (sim/src/body/urdf.rs).

  Wearer segments: masses, lengths, centre-of-mass locations and radii of gyration from
  D. A. Winter, "Biomechanics and Motor Control of Human Movement", 4th ed., Wiley 2009,
  Table 4.1 (segment mass / total mass, segment length / height, COM / segment length from the
  proximal end, radius of gyration about the COM / segment length):
    thigh 0.100 M, 0.245 H, 0.433, 0.323     leg (shank) 0.0465 M, 0.246 H, 0.433, 0.302
    foot 0.0145 M, 0.152 H (length), 0.50, 0.475, ankle height 0.039 H
    HAT (head, arms, trunk) 0.678 M, greater trochanter to glenohumeral joint 0.288 H, COM 0.626,
    radius of gyration 0.496; split here into the pelvis 0.142 M and the rest of the trunk.
  Lateral (x, z) moments of inertia equal the sagittal one and the axial one is a quarter of it:
  the motion is kept in the sagittal plane, so only iyy matters.

  Joints: hips and knees are the exoskeleton's actuated joints (the wearer's and the
  exoskeleton's axes coincide while the cuffs are strapped); the ankles are the wearer's only
  (the exoskeleton is hip and knee). Angles: hip and knee flexion positive, ankle dorsiflexion
  positive (docs/conventions.md). The ankle sits 0.039 H above the sole.

  Exoskeleton links carry their own inertia (links exo_*, strapped by a fixed joint to the
  wearer segment, merged with it while worn): the knee's shank link gives the gravity moment
  M g l = 1.0 kg * 9.81 * 0.3374 m = 3.31 N m of Lee & Sankai 2005 Table 1; its inertia about the
  knee, 0.1238 kg m^2, plus the actuator's reflected rotor inertia (armature 0.0462 kg m^2, set
  in sim/src/body because URDF has no field for it) gives I = 0.17 kg m^2 of Table 1. Joint
  damping and friction (<dynamics>) of the actuated joints are the Table 1 viscous
  (3.13 N m s/rad) and Coulomb (0.57 N m) coefficients of the exoskeleton's drive; the hip uses
  the same actuator and the same values. The wearer's own passive joint properties are the
  wearer model's (sim/src/wearer), not the URDF's.

  Contact sites: collision spheres named *_heel (the calcaneus under the heel pad) and *_toe
  (the forefoot under the metatarsal heads, 0.14 m ahead of the ankle) are the feet's compliant
  contacts, whose normal forces are the FRF sensors (heel = rear, toe = front); seat_* spheres
  are where the pelvis (ischial tuberosities) and the thighs rest on a chair. Visual geometry is
  for viewers (Foxglove's 3D panel) only.
-->
<robot name="exo_wearer">
  <material name="skin"><color rgba="0.85 0.68 0.55 1"/></material>
  <material name="cloth"><color rgba="0.25 0.35 0.55 1"/></material>
  <material name="shoe"><color rgba="0.20 0.20 0.20 1"/></material>
  <material name="exo"><color rgba="0.75 0.75 0.80 1"/></material>

  <link name="pelvis">
    <inertial>
      <origin xyz="0.0000 0.0000 0.0500" rpy="0 0 0"/>
      <mass value="9.9400"/>
      <inertia ixx="0.09940" ixy="0" ixz="0" iyy="0.09940" iyz="0" izz="0.02485"/>
    </inertial>
    <visual name="pelvis">
      <origin xyz="-0.0200 0 0.0500" rpy="0 0 0"/>
      <geometry><box size="0.16 0.30 0.14"/></geometry>
      <material name="cloth"/>
    </visual>
    <collision name="seat_pelvis">
      <origin xyz="-0.0500 0 -0.0300" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
  </link>
  <link name="trunk">
    <inertial>
      <origin xyz="0.0000 0.0000 0.3858" rpy="0 0 0"/>
      <mass value="37.5200"/>
      <inertia ixx="1.98014" ixy="0" ixz="0" iyy="1.98014" iyz="0" izz="0.49504"/>
    </inertial>
    <visual name="trunk">
      <origin xyz="0 0 0.3500" rpy="0 0 0"/>
      <geometry><box size="0.20 0.34 0.42"/></geometry>
      <material name="cloth"/>
    </visual>
    <visual name="head">
      <origin xyz="0 0 0.6600" rpy="0 0 0"/>
      <geometry><sphere radius="0.10"/></geometry>
      <material name="skin"/>
    </visual>
  </link>
  <joint name="pelvis_trunk" type="fixed">
    <parent link="pelvis"/><child link="trunk"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="exo_pelvis">
    <inertial>
      <origin xyz="-0.1200 0.0000 0.1000" rpy="0 0 0"/>
      <mass value="3.0000"/>
      <inertia ixx="0.05000" ixy="0" ixz="0" iyy="0.05000" iyz="0" izz="0.01250"/>
    </inertial>
    <visual name="exo_back_frame">
      <origin xyz="-0.1300 0 0.1000" rpy="0 0 0"/>
      <geometry><box size="0.04 0.36 0.26"/></geometry>
      <material name="exo"/>
    </visual>
  </link>
  <joint name="pelvis_exo" type="fixed">
    <parent link="pelvis"/><child link="exo_pelvis"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <link name="left_thigh">
    <inertial>
      <origin xyz="0.0000 0.0000 -0.1856" rpy="0 0 0"/>
      <mass value="7.0000"/>
      <inertia ixx="0.13425" ixy="0" ixz="0" iyy="0.13425" iyz="0" izz="0.03356"/>
    </inertial>
    <visual name="left_thigh">
      <origin xyz="0 0 -0.2144" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.4287"/></geometry>
      <material name="cloth"/>
    </visual>
    <collision name="seat_left_thigh_near">
      <origin xyz="0 0 -0.1200" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="seat_left_thigh_far">
      <origin xyz="0 0 -0.3200" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry>
    </collision>
  </link>
  <joint name="left_hip" type="revolute">
    <parent link="pelvis"/><child link="left_thigh"/>
    <origin xyz="0 0.09 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.6" upper="2.2" effort="150" velocity="10"/>
    <dynamics damping="3.13" friction="0.57"/>
  </joint>
  <link name="left_exo_thigh">
    <inertial>
      <origin xyz="0.0000 0.0000 -0.2000" rpy="0 0 0"/>
      <mass value="1.5000"/>
      <inertia ixx="0.02000" ixy="0" ixz="0" iyy="0.02000" iyz="0" izz="0.00500"/>
    </inertial>
    <visual name="left_exo_thigh">
      <origin xyz="0 0.0850 -0.2000" rpy="0 0 0"/>
      <geometry><box size="0.04 0.02 0.40"/></geometry>
      <material name="exo"/>
    </visual>
  </link>
  <joint name="left_thigh_exo" type="fixed">
    <parent link="left_thigh"/><child link="left_exo_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="left_shank">
    <inertial>
      <origin xyz="0.0000 0.0000 -0.1864" rpy="0 0 0"/>
      <mass value="3.2550"/>
      <inertia ixx="0.05502" ixy="0" ixz="0" iyy="0.05502" iyz="0" izz="0.01375"/>
    </inertial>
    <visual name="left_shank">
      <origin xyz="0 0 -0.2152" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.4305"/></geometry>
      <material name="skin"/>
    </visual>
  </link>
  <joint name="left_knee" type="revolute">
    <parent link="left_thigh"/><child link="left_shank"/>
    <origin xyz="0 0 -0.4287" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="2.3" effort="150" velocity="10"/>
    <dynamics damping="3.13" friction="0.57"/>
  </joint>
  <link name="left_exo_shank">
    <inertial>
      <origin xyz="0.0000 0.0000 -0.3374" rpy="0 0 0"/>
      <mass value="1.0000"/>
      <inertia ixx="0.01000" ixy="0" ixz="0" iyy="0.01000" iyz="0" izz="0.00250"/>
    </inertial>
    <visual name="left_exo_shank">
      <origin xyz="0 0.0650 -0.1900" rpy="0 0 0"/>
      <geometry><box size="0.04 0.02 0.38"/></geometry>
      <material name="exo"/>
    </visual>
  </link>
  <joint name="left_shank_exo" type="fixed">
    <parent link="left_shank"/><child link="left_exo_shank"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="left_foot">
    <inertial>
      <origin xyz="0.0665 0.0000 -0.0341" rpy="0 0 0"/>
      <mass value="1.0150"/>
      <inertia ixx="0.01620" ixy="0" ixz="0" iyy="0.01620" iyz="0" izz="0.00405"/>
    </inertial>
    <visual name="left_foot">
      <origin xyz="0.0665 0 -0.0430" rpy="0 0 0"/>
      <geometry><box size="0.266 0.09 0.05"/></geometry>
      <material name="shoe"/>
    </visual>
    <collision name="left_heel">
      <origin xyz="-0.0450 0 -0.0433" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
    <collision name="left_toe">
      <origin xyz="0.1400 0 -0.0483" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
    </collision>
  </link>
  <joint name="left_ankle" type="revolute">
    <parent link="left_shank"/><child link="left_foot"/>
    <origin xyz="0 0 -0.4305" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.70" upper="0.45" effort="250" velocity="10"/>
    <dynamics damping="0" friction="0"/>
  </joint>

  <link name="right_thigh">
    <inertial>
      <origin xyz="0.0000 0.0000 -0.1856" rpy="0 0 0"/>
      <mass value="7.0000"/>
      <inertia ixx="0.13425" ixy="0" ixz="0" iyy="0.13425" iyz="0" izz="0.03356"/>
    </inertial>
    <visual name="right_thigh">
      <origin xyz="0 0 -0.2144" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.4287"/></geometry>
      <material name="cloth"/>
    </visual>
    <collision name="seat_right_thigh_near">
      <origin xyz="0 0 -0.1200" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="seat_right_thigh_far">
      <origin xyz="0 0 -0.3200" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry>
    </collision>
  </link>
  <joint name="right_hip" type="revolute">
    <parent link="pelvis"/><child link="right_thigh"/>
    <origin xyz="0 -0.09 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.6" upper="2.2" effort="150" velocity="10"/>
    <dynamics damping="3.13" friction="0.57"/>
  </joint>
  <link name="right_exo_thigh">
    <inertial>
      <origin xyz="0.0000 0.0000 -0.2000" rpy="0 0 0"/>
      <mass value="1.5000"/>
      <inertia ixx="0.02000" ixy="0" ixz="0" iyy="0.02000" iyz="0" izz="0.00500"/>
    </inertial>
    <visual name="right_exo_thigh">
      <origin xyz="0 -0.0850 -0.2000" rpy="0 0 0"/>
      <geometry><box size="0.04 0.02 0.40"/></geometry>
      <material name="exo"/>
    </visual>
  </link>
  <joint name="right_thigh_exo" type="fixed">
    <parent link="right_thigh"/><child link="right_exo_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="right_shank">
    <inertial>
      <origin xyz="0.0000 0.0000 -0.1864" rpy="0 0 0"/>
      <mass value="3.2550"/>
      <inertia ixx="0.05502" ixy="0" ixz="0" iyy="0.05502" iyz="0" izz="0.01375"/>
    </inertial>
    <visual name="right_shank">
      <origin xyz="0 0 -0.2152" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.4305"/></geometry>
      <material name="skin"/>
    </visual>
  </link>
  <joint name="right_knee" type="revolute">
    <parent link="right_thigh"/><child link="right_shank"/>
    <origin xyz="0 0 -0.4287" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="2.3" effort="150" velocity="10"/>
    <dynamics damping="3.13" friction="0.57"/>
  </joint>
  <link name="right_exo_shank">
    <inertial>
      <origin xyz="0.0000 0.0000 -0.3374" rpy="0 0 0"/>
      <mass value="1.0000"/>
      <inertia ixx="0.01000" ixy="0" ixz="0" iyy="0.01000" iyz="0" izz="0.00250"/>
    </inertial>
    <visual name="right_exo_shank">
      <origin xyz="0 -0.0650 -0.1900" rpy="0 0 0"/>
      <geometry><box size="0.04 0.02 0.38"/></geometry>
      <material name="exo"/>
    </visual>
  </link>
  <joint name="right_shank_exo" type="fixed">
    <parent link="right_shank"/><child link="right_exo_shank"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="right_foot">
    <inertial>
      <origin xyz="0.0665 0.0000 -0.0341" rpy="0 0 0"/>
      <mass value="1.0150"/>
      <inertia ixx="0.01620" ixy="0" ixz="0" iyy="0.01620" iyz="0" izz="0.00405"/>
    </inertial>
    <visual name="right_foot">
      <origin xyz="0.0665 0 -0.0430" rpy="0 0 0"/>
      <geometry><box size="0.266 0.09 0.05"/></geometry>
      <material name="shoe"/>
    </visual>
    <collision name="right_heel">
      <origin xyz="-0.0450 0 -0.0433" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
    <collision name="right_toe">
      <origin xyz="0.1400 0 -0.0483" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
    </collision>
  </link>
  <joint name="right_ankle" type="revolute">
    <parent link="right_shank"/><child link="right_foot"/>
    <origin xyz="0 0 -0.4305" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.70" upper="0.45" effort="250" velocity="10"/>
    <dynamics damping="0" friction="0"/>
  </joint>
</robot>
