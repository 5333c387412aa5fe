<?xml version="1.0"?>
<!--
  Fujitsu HOAP-1 (20 DOF, 48 cm, 6 kg) for evohum.

  Sources and trust tags ([O] official, [M] S4 HOAP-1 third-party model, [H2] HOAP-2,
  [H3] HOAP-3, [E] estimate): the per-number table and the sources are in
  models/README.md.  Generated values are rounded; units SI (m, kg, rad, N m, rad/s).

  Conventions (docs/architecture.md): x forward, y left, z up.  Every link frame has the
  torso's orientation in the zero pose (legs straight, arms pointing forward horizontally),
  so every joint axis is a unit x, y or z.  Pitch joints turn about +y (+ swings the distal
  segment backward / an arm held forward downward), roll about +x, yaw about +z.
  The torso frame origin is the "waist": the midpoint between the hip joints, 237 mm above
  the sole in the zero pose (97 thigh + 100 shank + 40 ankle-to-sole [M]).

  Joint limits: HOAP-1 ranges [M] (S4).  effort = proposed HOAP-1 torque clamp [E from H3]:
  4.5 N m hip roll, knee, ankle pitch; 3 N m the others.  velocity = 5 rad/s [E from H2].

  Masses: S4 [M] per segment; the small links between coincident axes carry part of their
  segment's mass so that no directly jointed pair exceeds 20:1 (ODE QuickStep), see README.
-->
<robot name="hoap1">
  <!-- MuJoCo-only import options; urdfdom ignores this element. -->
  <mujoco>
    <compiler discardvisual="true" fusestatic="false"/>
  </mujoco>

  <material name="hoap_white"><color rgba="0.85 0.85 0.88 1"/></material>
  <material name="hoap_blue"><color rgba="0.25 0.35 0.75 1"/></material>
  <material name="hoap_dark"><color rgba="0.25 0.25 0.28 1"/></material>

  <link name="torso">
    <inertial>
      <!-- mass: 2.3674 [M] (S4 torso + pelvis + head; HOAP-2 chest 2.376 [H2]) + 0.115 [E] so the robot totals 6.0 kg [O] -->
      <!-- CoM 114 mm above the hip line [M]; sagittal 0 [E] (S4 gives |27| mm, sign unclear; HOAP-2 +4 mm [H2]); inertia about the CoM: the body/head/backpack boxes at uniform density, about the CoM [E] (HOAP-2 chest 0.0086/0.0113/0.0098 [H2]) -->
      <origin xyz="0 0 0.114" rpy="0 0 0"/>
      <mass value="2.4824"/>
      <inertia ixx="0.008823" ixy="0" ixz="0.0001369" iyy="0.01104" iyz="0" izz="0.007678"/>
    </inertial>
    <!-- body: chest + pelvis block: x -40..+60, |y| <= 62, z 40..176 above the hip line [E, HOAP-2 front block 100 deep H2] -->
    <collision name="body">
      <origin xyz="0.01 0 0.108" rpy="0 0 0"/>
      <geometry><box size="0.1 0.124 0.136"/></geometry>
    </collision>
    <visual name="body">
      <origin xyz="0.01 0 0.108" rpy="0 0 0"/>
      <geometry><box size="0.1 0.124 0.136"/></geometry>
      <material name="hoap_white"/>
    </visual>
    <!-- head: head 70 mm cube [E], top at 246 above the hip line = 483 above the sole [O] -->
    <collision name="head">
      <origin xyz="0 0 0.211" rpy="0 0 0"/>
      <geometry><box size="0.07 0.07 0.07"/></geometry>
    </collision>
    <visual name="head">
      <origin xyz="0 0 0.211" rpy="0 0 0"/>
      <geometry><box size="0.07 0.07 0.07"/></geometry>
      <material name="hoap_white"/>
    </visual>
    <!-- backpack: battery pack on the back: x -100..-40, z 60..170 [E, HOAP-2 backpack 63 deep H2] -->
    <collision name="backpack">
      <origin xyz="-0.07 0 0.115" rpy="0 0 0"/>
      <geometry><box size="0.06 0.11 0.11"/></geometry>
    </collision>
    <visual name="backpack">
      <origin xyz="-0.07 0 0.115" rpy="0 0 0"/>
      <geometry><box size="0.06 0.11 0.11"/></geometry>
      <material name="hoap_white"/>
    </visual>
  </link>

  <!-- ======== right_hip_yaw_link ======== -->
  <link name="right_hip_yaw_link">
    <inertial>
      <!-- mass: 0.140 kg [E]: taken out of the S4 thigh (0.717 [M]); >= torso/20 so the torso:link ratio is 17.7 (HOAP-2 hip-yaw link 0.039 [H2], HOAP-3 0.059 [H3]) -->
      <!-- CoM at the box centre [E]; inertia about the CoM: uniform box of the collision box [E] -->
      <origin xyz="0 0 0.044" rpy="0 0 0"/>
      <mass value="0.14"/>
      <inertia ixx="2.539e-05" ixy="0" ixz="0" iyy="2.539e-05" iyz="0" izz="3.733e-05"/>
    </inertial>
    <!-- right_hip_yaw_link_box: yaw bracket 40x40x24 [E], z 32..56 mm above the hip centre, inside the pelvis, so the thigh clears it up to ~103 deg of hip flexion -->
    <collision name="right_hip_yaw_link_box">
      <origin xyz="0 0 0.044" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.024"/></geometry>
    </collision>
    <visual name="right_hip_yaw_link_box">
      <origin xyz="0 0 0.044" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.024"/></geometry>
      <material name="hoap_dark"/>
    </visual>
  </link>
  <!-- right_hip_yaw: hip centre 39 mm lateral [M] (S1, S6 agree); the hip line is the torso origin. R -90..+30 / L -30..+90 deg [M] -->
  <joint name="right_hip_yaw" type="revolute">
    <parent link="torso"/>
    <child link="right_hip_yaw_link"/>
    <origin xyz="0 -0.039 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.570796" upper="0.523599" effort="3" velocity="5"/>
  </joint>

  <!-- ======== right_hip_roll_link ======== -->
  <link name="right_hip_roll_link">
    <inertial>
      <!-- mass: 0.190 kg [E]: taken out of the S4 thigh (HOAP-3 hip-roll link 0.210 [H3]; HOAP-2 hip-pitch link 0.439 [H2]) -->
      <!-- CoM on the coincident hip axes [E]; inertia about the CoM: uniform box of the collision box [E] -->
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.19"/>
      <inertia ixx="5.067e-05" ixy="0" ixz="0" iyy="5.067e-05" iyz="0" izz="5.067e-05"/>
    </inertial>
    <!-- right_hip_roll_link_box: roll/pitch motor block 40 mm cube on the hip centre [E]; 20 mm below the torso body box -->
    <collision name="right_hip_roll_link_box">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.04"/></geometry>
    </collision>
    <visual name="right_hip_roll_link_box">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.04"/></geometry>
      <material name="hoap_dark"/>
    </visual>
  </link>
  <!-- right_hip_roll: coincident hip axes [M]. R -30..+20 / L -20..+30 deg [M] (30 abduction) -->
  <joint name="right_hip_roll" type="revolute">
    <parent link="right_hip_yaw_link"/>
    <child link="right_hip_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.523599" upper="0.349066" effort="4.5" velocity="5"/>
  </joint>

  <!-- ======== right_thigh ======== -->
  <link name="right_thigh">
    <inertial>
      <!-- mass: 0.387 kg = 0.717 [M] - 0.140 - 0.190 (hip links) -->
      <!-- CoM 90 mm below the hip [E]: moved down towards the knee motor so the thigh+hip-links group CoM stays near the S4 48.1 mm [M] (group CoM 39.6 mm); S4 off-axis 4.3 mm (direction unknown) dropped; inertia about the CoM: uniform box of the collision box [E] -->
      <origin xyz="0 0 -0.09" rpy="0 0 0"/>
      <mass value="0.387"/>
      <inertia ixx="0.0003773" ixy="0" ixz="0" iyy="0.0003418" iyz="0" izz="0.0001967"/>
    </inertial>
    <!-- right_thigh_box: 50x60 [E] (spec 3d), z -15..-105 (knee at -97 [M]); top kept 15 mm under the hip centre so it sweeps clear of the torso -->
    <collision name="right_thigh_box">
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <geometry><box size="0.05 0.06 0.09"/></geometry>
    </collision>
    <visual name="right_thigh_box">
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <geometry><box size="0.05 0.06 0.09"/></geometry>
      <material name="hoap_blue"/>
    </visual>
  </link>
  <!-- right_hip_pitch: -115..+70 deg [M], -115 = full flexion (thigh forward) [E sign] -->
  <joint name="right_hip_pitch" type="revolute">
    <parent link="right_hip_roll_link"/>
    <child link="right_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.007129" upper="1.221730" effort="3" velocity="5"/>
  </joint>

  <!-- ======== right_shank ======== -->
  <link name="right_shank">
    <inertial>
      <!-- mass: 0.286 kg [M] S4 (HOAP-2 0.2858 [H2] agrees); inertia diag from HOAP-2 shank [H2] -->
      <!-- CoM 42.6 mm below the knee [M], 10.6 mm off-axis [M] placed forward as in HOAP-2 (12 mm forward [H2]); inertia about the CoM: [H2] -->
      <origin xyz="0.0106 0 -0.0426" rpy="0 0 0"/>
      <mass value="0.286"/>
      <inertia ixx="0.00053" ixy="0" ixz="0" iyy="0.00053" iyz="0" izz="0.00011"/>
    </inertial>
    <!-- right_shank_box: 55x60 [E] (HOAP-2 55x63 [H2]), z +10..-72 from the knee: bottom 28 mm above the ankle axis so ankle pitch +-60 with roll +-18 clears the foot -->
    <collision name="right_shank_box">
      <origin xyz="0 0 -0.031" rpy="0 0 0"/>
      <geometry><box size="0.055 0.06 0.082"/></geometry>
    </collision>
    <visual name="right_shank_box">
      <origin xyz="0 0 -0.031" rpy="0 0 0"/>
      <geometry><box size="0.055 0.06 0.082"/></geometry>
      <material name="hoap_blue"/>
    </visual>
  </link>
  <!-- right_knee: thigh 97 mm [M]. 0..+120 deg [M], + bends -->
  <joint name="right_knee" type="revolute">
    <parent link="right_thigh"/>
    <child link="right_shank"/>
    <origin xyz="0 0 -0.097" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.000000" upper="2.094395" effort="4.5" velocity="5"/>
  </joint>

  <!-- ======== right_ankle_link ======== -->
  <link name="right_ankle_link">
    <inertial>
      <!-- mass: 0.160 kg [E]: taken out of the S4 foot (0.321 [M]); HOAP-2 ankle-pitch link 0.171 [H2], HOAP-3 0.195 [H3] -->
      <!-- CoM on the coincident ankle axes [E]; inertia about the CoM: uniform box of the collision box [E] -->
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.16"/>
      <inertia ixx="4.715e-05" ixy="0" ixz="0" iyy="3.861e-05" iyz="0" izz="4.309e-05"/>
    </inertial>
    <!-- right_ankle_link_box: ankle U-bracket 36x44x40 [E] on the ankle centre (bridges the shank and the foot plate) -->
    <collision name="right_ankle_link_box">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.036 0.044 0.04"/></geometry>
    </collision>
    <visual name="right_ankle_link_box">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.036 0.044 0.04"/></geometry>
      <material name="hoap_dark"/>
    </visual>
  </link>
  <!-- right_ankle_pitch: shank 100 mm [M]. -60..+60 deg [M] -->
  <joint name="right_ankle_pitch" type="revolute">
    <parent link="right_shank"/>
    <child link="right_ankle_link"/>
    <origin xyz="0 0 -0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.047198" upper="1.047198" effort="4.5" velocity="5"/>
  </joint>

  <!-- ======== right_foot ======== -->
  <link name="right_foot">
    <inertial>
      <!-- mass: 0.161 kg = 0.321 [M] - 0.160 (ankle link); HOAP-2 foot 0.137 + sole sensor 0.020 [H2] -->
      <!-- CoM 16.8 mm below the ankle [E] so the ankle-link+foot group CoM is 8.4 mm below the ankle [M]; S4 off-axis 3.1 mm (direction unknown) dropped; inertia about the CoM: uniform 95x62x40 box, the envelope of plate + roll bracket [E] -->
      <origin xyz="0 0 -0.0168" rpy="0 0 0"/>
      <mass value="0.161"/>
      <inertia ixx="7.304e-05" ixy="0" ixz="0" iyy="0.0001426" iyz="0" izz="0.0001727"/>
    </inertial>
    <!-- right_foot_box: sole 95x62 [H2] (HOAP-2 sole plate 94x62, box 95x65), centre 10 mm forward of the ankle [H2]; sole 40 mm below the ankle axis [M] (HOAP-3 40 [H3]); plate 20 mm thick [E] so its top is 20 mm below the ankle axis -->
    <collision name="right_foot_box">
      <origin xyz="0.01 0 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.095 0.062 0.02"/></geometry>
    </collision>
    <visual name="right_foot_box">
      <origin xyz="0.01 0 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.095 0.062 0.02"/></geometry>
      <material name="hoap_blue"/>
    </visual>
  </link>
  <!-- right_ankle_roll: coincident ankle axes [M]. -18..+18 deg [M] -->
  <joint name="right_ankle_roll" type="revolute">
    <parent link="right_ankle_link"/>
    <child link="right_foot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.314159" upper="0.314159" effort="3" velocity="5"/>
  </joint>

  <!-- ======== right_shoulder_link ======== -->
  <link name="right_shoulder_link">
    <inertial>
      <!-- mass: 0.140 kg [E]: taken out of the S4 upper arm (0.314 [M]); >= torso/20 (ratio 17.7); HOAP-2 arm j1 link 0.199 [H2] -->
      <!-- CoM at the box centre [E]; inertia about the CoM: uniform box of the collision box [E] -->
      <origin xyz="0 0.015 0" rpy="0 0 0"/>
      <mass value="0.14"/>
      <inertia ixx="2.562e-05" ixy="0" ixz="0" iyy="3.024e-05" iyz="0" izz="2.562e-05"/>
    </inertial>
    <!-- right_shoulder_link_box: shoulder-pitch output bracket 36x30x36 [E], on the inboard side of the joint (may touch the torso: directly jointed) -->
    <collision name="right_shoulder_link_box">
      <origin xyz="0 0.015 0" rpy="0 0 0"/>
      <geometry><box size="0.036 0.03 0.036"/></geometry>
    </collision>
    <visual name="right_shoulder_link_box">
      <origin xyz="0 0.015 0" rpy="0 0 0"/>
      <geometry><box size="0.036 0.03 0.036"/></geometry>
      <material name="hoap_dark"/>
    </visual>
  </link>
  <!-- right_shoulder_pitch: shoulder 90 mm lateral, 150 above the hip line (120 above the chest origin, which is 30 above the hips) [M]. -90..+150 deg [M]; +90 = arm hanging down -->
  <joint name="right_shoulder_pitch" type="revolute">
    <parent link="torso"/>
    <child link="right_shoulder_link"/>
    <origin xyz="0 -0.09 0.15" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.570796" upper="2.617994" effort="3" velocity="5"/>
  </joint>

  <!-- ======== right_shoulder_roll_link ======== -->
  <link name="right_shoulder_roll_link">
    <inertial>
      <!-- mass: 0.075 kg [E]: taken out of the S4 upper arm; HOAP-2 arm j2 link 0.201 [H2] -->
      <!-- CoM on the coincident shoulder axes [E]; inertia about the CoM: uniform box of the collision box [E] -->
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.075"/>
      <inertia ixx="1.28e-05" ixy="0" ixz="0" iyy="1.28e-05" iyz="0" izz="1.28e-05"/>
    </inertial>
    <!-- right_shoulder_roll_link_box: roll/yaw motor block 32 mm cube on the shoulder centre [E]; 12 mm outside the torso body box -->
    <collision name="right_shoulder_roll_link_box">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.032 0.032 0.032"/></geometry>
    </collision>
    <visual name="right_shoulder_roll_link_box">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.032 0.032 0.032"/></geometry>
      <material name="hoap_dark"/>
    </visual>
  </link>
  <!-- right_shoulder_roll: coincident shoulder axes [E]; axis z with the arm forward (x with it down). R -95..0 / L 0..+95 deg [M], abduction only -->
  <joint name="right_shoulder_roll" type="revolute">
    <parent link="right_shoulder_link"/>
    <child link="right_shoulder_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.658063" upper="0.000000" effort="3" velocity="5"/>
  </joint>

  <!-- ======== right_upper_arm ======== -->
  <link name="right_upper_arm">
    <inertial>
      <!-- mass: 0.099 kg = 0.314 [M] - 0.140 - 0.075 (shoulder links) -->
      <!-- CoM 86 mm out [E] so the shoulder-links+upper-arm group CoM is 27 mm from the shoulder [M]; S4 16/7 mm off-axis (frame unclear) dropped; inertia about the CoM: uniform box of the collision box [E] -->
      <origin xyz="0.086 0 0" rpy="0 0 0"/>
      <mass value="0.099"/>
      <inertia ixx="2.138e-05" ixy="0" ixz="0" iyy="8.672e-05" iyz="0" izz="8.672e-05"/>
    </inertial>
    <!-- right_upper_arm_box: 36x36 [E] (narrower than spec 3d's 40 so it clears the torso by 10 mm), x 24..120 from the shoulder; elbow at 115 [M] -->
    <collision name="right_upper_arm_box">
      <origin xyz="0.072 0 0" rpy="0 0 0"/>
      <geometry><box size="0.096 0.036 0.036"/></geometry>
    </collision>
    <visual name="right_upper_arm_box">
      <origin xyz="0.072 0 0" rpy="0 0 0"/>
      <geometry><box size="0.096 0.036 0.036"/></geometry>
      <material name="hoap_blue"/>
    </visual>
  </link>
  <!-- right_upper_arm_yaw: along the upper arm (x with the arm forward). -90..+90 deg [M] -->
  <joint name="right_upper_arm_yaw" type="revolute">
    <parent link="right_shoulder_roll_link"/>
    <child link="right_upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.570796" upper="1.570796" effort="3" velocity="5"/>
  </joint>

  <!-- ======== right_forearm ======== -->
  <link name="right_forearm">
    <inertial>
      <!-- mass: 0.121 kg [M] S4 (forearm + fixed hand) -->
      <!-- CoM 22.6 mm from the elbow along the forearm [M]; inertia about the CoM: uniform box of the collision box [E] -->
      <origin xyz="0.0226 0 0" rpy="0 0 0"/>
      <mass value="0.121"/>
      <inertia ixx="2.614e-05" ixy="0" ixz="0" iyy="0.0001351" iyz="0" izz="0.0001351"/>
    </inertial>
    <!-- right_forearm_box: 36x36x110 [E]: elbow to hand tip 110 mm (spec 3d [E]; S4 72 flagged doubtful; HOAP-2 100 to the wrist + gripper [H2]; HOAP-3 171 [H3]) -->
    <collision name="right_forearm_box">
      <origin xyz="0.055 0 0" rpy="0 0 0"/>
      <geometry><box size="0.11 0.036 0.036"/></geometry>
    </collision>
    <visual name="right_forearm_box">
      <origin xyz="0.055 0 0" rpy="0 0 0"/>
      <geometry><box size="0.11 0.036 0.036"/></geometry>
      <material name="hoap_blue"/>
    </visual>
  </link>
  <!-- right_elbow: upper arm 115 mm [M] (S4 notes a possible missing 10 mm). -90..+1 deg [M], -90 = fully bent -->
  <joint name="right_elbow" type="revolute">
    <parent link="right_upper_arm"/>
    <child link="right_forearm"/>
    <origin xyz="0.115 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.570796" upper="0.017453" effort="3" velocity="5"/>
  </joint>

  <!-- ======== left_hip_yaw_link ======== -->
  <link name="left_hip_yaw_link">
    <inertial>
      <!-- mass: 0.140 kg [E]: taken out of the S4 thigh (0.717 [M]); >= torso/20 so the torso:link ratio is 17.7 (HOAP-2 hip-yaw link 0.039 [H2], HOAP-3 0.059 [H3]) -->
      <!-- CoM at the box centre [E]; inertia about the CoM: uniform box of the collision box [E] -->
      <origin xyz="0 0 0.044" rpy="0 0 0"/>
      <mass value="0.14"/>
      <inertia ixx="2.539e-05" ixy="0" ixz="0" iyy="2.539e-05" iyz="0" izz="3.733e-05"/>
    </inertial>
    <!-- left_hip_yaw_link_box: yaw bracket 40x40x24 [E], z 32..56 mm above the hip centre, inside the pelvis, so the thigh clears it up to ~103 deg of hip flexion -->
    <collision name="left_hip_yaw_link_box">
      <origin xyz="0 0 0.044" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.024"/></geometry>
    </collision>
    <visual name="left_hip_yaw_link_box">
      <origin xyz="0 0 0.044" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.024"/></geometry>
      <material name="hoap_dark"/>
    </visual>
  </link>
  <!-- left_hip_yaw: hip centre 39 mm lateral [M] (S1, S6 agree); the hip line is the torso origin. R -90..+30 / L -30..+90 deg [M] -->
  <joint name="left_hip_yaw" type="revolute">
    <parent link="torso"/>
    <child link="left_hip_yaw_link"/>
    <origin xyz="0 0.039 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.523599" upper="1.570796" effort="3" velocity="5"/>
  </joint>

  <!-- ======== left_hip_roll_link ======== -->
  <link name="left_hip_roll_link">
    <inertial>
      <!-- mass: 0.190 kg [E]: taken out of the S4 thigh (HOAP-3 hip-roll link 0.210 [H3]; HOAP-2 hip-pitch link 0.439 [H2]) -->
      <!-- CoM on the coincident hip axes [E]; inertia about the CoM: uniform box of the collision box [E] -->
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.19"/>
      <inertia ixx="5.067e-05" ixy="0" ixz="0" iyy="5.067e-05" iyz="0" izz="5.067e-05"/>
    </inertial>
    <!-- left_hip_roll_link_box: roll/pitch motor block 40 mm cube on the hip centre [E]; 20 mm below the torso body box -->
    <collision name="left_hip_roll_link_box">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.04"/></geometry>
    </collision>
    <visual name="left_hip_roll_link_box">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.04"/></geometry>
      <material name="hoap_dark"/>
    </visual>
  </link>
  <!-- left_hip_roll: coincident hip axes [M]. R -30..+20 / L -20..+30 deg [M] (30 abduction) -->
  <joint name="left_hip_roll" type="revolute">
    <parent link="left_hip_yaw_link"/>
    <child link="left_hip_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.349066" upper="0.523599" effort="4.5" velocity="5"/>
  </joint>

  <!-- ======== left_thigh ======== -->
  <link name="left_thigh">
    <inertial>
      <!-- mass: 0.387 kg = 0.717 [M] - 0.140 - 0.190 (hip links) -->
      <!-- CoM 90 mm below the hip [E]: moved down towards the knee motor so the thigh+hip-links group CoM stays near the S4 48.1 mm [M] (group CoM 39.6 mm); S4 off-axis 4.3 mm (direction unknown) dropped; inertia about the CoM: uniform box of the collision box [E] -->
      <origin xyz="0 0 -0.09" rpy="0 0 0"/>
      <mass value="0.387"/>
      <inertia ixx="0.0003773" ixy="0" ixz="0" iyy="0.0003418" iyz="0" izz="0.0001967"/>
    </inertial>
    <!-- left_thigh_box: 50x60 [E] (spec 3d), z -15..-105 (knee at -97 [M]); top kept 15 mm under the hip centre so it sweeps clear of the torso -->
    <collision name="left_thigh_box">
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <geometry><box size="0.05 0.06 0.09"/></geometry>
    </collision>
    <visual name="left_thigh_box">
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <geometry><box size="0.05 0.06 0.09"/></geometry>
      <material name="hoap_blue"/>
    </visual>
  </link>
  <!-- left_hip_pitch: -115..+70 deg [M], -115 = full flexion (thigh forward) [E sign] -->
  <joint name="left_hip_pitch" type="revolute">
    <parent link="left_hip_roll_link"/>
    <child link="left_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.007129" upper="1.221730" effort="3" velocity="5"/>
  </joint>

  <!-- ======== left_shank ======== -->
  <link name="left_shank">
    <inertial>
      <!-- mass: 0.286 kg [M] S4 (HOAP-2 0.2858 [H2] agrees); inertia diag from HOAP-2 shank [H2] -->
      <!-- CoM 42.6 mm below the knee [M], 10.6 mm off-axis [M] placed forward as in HOAP-2 (12 mm forward [H2]); inertia about the CoM: [H2] -->
      <origin xyz="0.0106 0 -0.0426" rpy="0 0 0"/>
      <mass value="0.286"/>
      <inertia ixx="0.00053" ixy="0" ixz="0" iyy="0.00053" iyz="0" izz="0.00011"/>
    </inertial>
    <!-- left_shank_box: 55x60 [E] (HOAP-2 55x63 [H2]), z +10..-72 from the knee: bottom 28 mm above the ankle axis so ankle pitch +-60 with roll +-18 clears the foot -->
    <collision name="left_shank_box">
      <origin xyz="0 0 -0.031" rpy="0 0 0"/>
      <geometry><box size="0.055 0.06 0.082"/></geometry>
    </collision>
    <visual name="left_shank_box">
      <origin xyz="0 0 -0.031" rpy="0 0 0"/>
      <geometry><box size="0.055 0.06 0.082"/></geometry>
      <material name="hoap_blue"/>
    </visual>
  </link>
  <!-- left_knee: thigh 97 mm [M]. 0..+120 deg [M], + bends -->
  <joint name="left_knee" type="revolute">
    <parent link="left_thigh"/>
    <child link="left_shank"/>
    <origin xyz="0 0 -0.097" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.000000" upper="2.094395" effort="4.5" velocity="5"/>
  </joint>

  <!-- ======== left_ankle_link ======== -->
  <link name="left_ankle_link">
    <inertial>
      <!-- mass: 0.160 kg [E]: taken out of the S4 foot (0.321 [M]); HOAP-2 ankle-pitch link 0.171 [H2], HOAP-3 0.195 [H3] -->
      <!-- CoM on the coincident ankle axes [E]; inertia about the CoM: uniform box of the collision box [E] -->
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.16"/>
      <inertia ixx="4.715e-05" ixy="0" ixz="0" iyy="3.861e-05" iyz="0" izz="4.309e-05"/>
    </inertial>
    <!-- left_ankle_link_box: ankle U-bracket 36x44x40 [E] on the ankle centre (bridges the shank and the foot plate) -->
    <collision name="left_ankle_link_box">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.036 0.044 0.04"/></geometry>
    </collision>
    <visual name="left_ankle_link_box">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.036 0.044 0.04"/></geometry>
      <material name="hoap_dark"/>
    </visual>
  </link>
  <!-- left_ankle_pitch: shank 100 mm [M]. -60..+60 deg [M] -->
  <joint name="left_ankle_pitch" type="revolute">
    <parent link="left_shank"/>
    <child link="left_ankle_link"/>
    <origin xyz="0 0 -0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.047198" upper="1.047198" effort="4.5" velocity="5"/>
  </joint>

  <!-- ======== left_foot ======== -->
  <link name="left_foot">
    <inertial>
      <!-- mass: 0.161 kg = 0.321 [M] - 0.160 (ankle link); HOAP-2 foot 0.137 + sole sensor 0.020 [H2] -->
      <!-- CoM 16.8 mm below the ankle [E] so the ankle-link+foot group CoM is 8.4 mm below the ankle [M]; S4 off-axis 3.1 mm (direction unknown) dropped; inertia about the CoM: uniform 95x62x40 box, the envelope of plate + roll bracket [E] -->
      <origin xyz="0 0 -0.0168" rpy="0 0 0"/>
      <mass value="0.161"/>
      <inertia ixx="7.304e-05" ixy="0" ixz="0" iyy="0.0001426" iyz="0" izz="0.0001727"/>
    </inertial>
    <!-- left_foot_box: sole 95x62 [H2] (HOAP-2 sole plate 94x62, box 95x65), centre 10 mm forward of the ankle [H2]; sole 40 mm below the ankle axis [M] (HOAP-3 40 [H3]); plate 20 mm thick [E] so its top is 20 mm below the ankle axis -->
    <collision name="left_foot_box">
      <origin xyz="0.01 0 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.095 0.062 0.02"/></geometry>
    </collision>
    <visual name="left_foot_box">
      <origin xyz="0.01 0 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.095 0.062 0.02"/></geometry>
      <material name="hoap_blue"/>
    </visual>
  </link>
  <!-- left_ankle_roll: coincident ankle axes [M]. -18..+18 deg [M] -->
  <joint name="left_ankle_roll" type="revolute">
    <parent link="left_ankle_link"/>
    <child link="left_foot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.314159" upper="0.314159" effort="3" velocity="5"/>
  </joint>

  <!-- ======== left_shoulder_link ======== -->
  <link name="left_shoulder_link">
    <inertial>
      <!-- mass: 0.140 kg [E]: taken out of the S4 upper arm (0.314 [M]); >= torso/20 (ratio 17.7); HOAP-2 arm j1 link 0.199 [H2] -->
      <!-- CoM at the box centre [E]; inertia about the CoM: uniform box of the collision box [E] -->
      <origin xyz="0 -0.015 0" rpy="0 0 0"/>
      <mass value="0.14"/>
      <inertia ixx="2.562e-05" ixy="0" ixz="0" iyy="3.024e-05" iyz="0" izz="2.562e-05"/>
    </inertial>
    <!-- left_shoulder_link_box: shoulder-pitch output bracket 36x30x36 [E], on the inboard side of the joint (may touch the torso: directly jointed) -->
    <collision name="left_shoulder_link_box">
      <origin xyz="0 -0.015 0" rpy="0 0 0"/>
      <geometry><box size="0.036 0.03 0.036"/></geometry>
    </collision>
    <visual name="left_shoulder_link_box">
      <origin xyz="0 -0.015 0" rpy="0 0 0"/>
      <geometry><box size="0.036 0.03 0.036"/></geometry>
      <material name="hoap_dark"/>
    </visual>
  </link>
  <!-- left_shoulder_pitch: shoulder 90 mm lateral, 150 above the hip line (120 above the chest origin, which is 30 above the hips) [M]. -90..+150 deg [M]; +90 = arm hanging down -->
  <joint name="left_shoulder_pitch" type="revolute">
    <parent link="torso"/>
    <child link="left_shoulder_link"/>
    <origin xyz="0 0.09 0.15" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.570796" upper="2.617994" effort="3" velocity="5"/>
  </joint>

  <!-- ======== left_shoulder_roll_link ======== -->
  <link name="left_shoulder_roll_link">
    <inertial>
      <!-- mass: 0.075 kg [E]: taken out of the S4 upper arm; HOAP-2 arm j2 link 0.201 [H2] -->
      <!-- CoM on the coincident shoulder axes [E]; inertia about the CoM: uniform box of the collision box [E] -->
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.075"/>
      <inertia ixx="1.28e-05" ixy="0" ixz="0" iyy="1.28e-05" iyz="0" izz="1.28e-05"/>
    </inertial>
    <!-- left_shoulder_roll_link_box: roll/yaw motor block 32 mm cube on the shoulder centre [E]; 12 mm outside the torso body box -->
    <collision name="left_shoulder_roll_link_box">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.032 0.032 0.032"/></geometry>
    </collision>
    <visual name="left_shoulder_roll_link_box">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.032 0.032 0.032"/></geometry>
      <material name="hoap_dark"/>
    </visual>
  </link>
  <!-- left_shoulder_roll: coincident shoulder axes [E]; axis z with the arm forward (x with it down). R -95..0 / L 0..+95 deg [M], abduction only -->
  <joint name="left_shoulder_roll" type="revolute">
    <parent link="left_shoulder_link"/>
    <child link="left_shoulder_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.000000" upper="1.658063" effort="3" velocity="5"/>
  </joint>

  <!-- ======== left_upper_arm ======== -->
  <link name="left_upper_arm">
    <inertial>
      <!-- mass: 0.099 kg = 0.314 [M] - 0.140 - 0.075 (shoulder links) -->
      <!-- CoM 86 mm out [E] so the shoulder-links+upper-arm group CoM is 27 mm from the shoulder [M]; S4 16/7 mm off-axis (frame unclear) dropped; inertia about the CoM: uniform box of the collision box [E] -->
      <origin xyz="0.086 0 0" rpy="0 0 0"/>
      <mass value="0.099"/>
      <inertia ixx="2.138e-05" ixy="0" ixz="0" iyy="8.672e-05" iyz="0" izz="8.672e-05"/>
    </inertial>
    <!-- left_upper_arm_box: 36x36 [E] (narrower than spec 3d's 40 so it clears the torso by 10 mm), x 24..120 from the shoulder; elbow at 115 [M] -->
    <collision name="left_upper_arm_box">
      <origin xyz="0.072 0 0" rpy="0 0 0"/>
      <geometry><box size="0.096 0.036 0.036"/></geometry>
    </collision>
    <visual name="left_upper_arm_box">
      <origin xyz="0.072 0 0" rpy="0 0 0"/>
      <geometry><box size="0.096 0.036 0.036"/></geometry>
      <material name="hoap_blue"/>
    </visual>
  </link>
  <!-- left_upper_arm_yaw: along the upper arm (x with the arm forward). -90..+90 deg [M] -->
  <joint name="left_upper_arm_yaw" type="revolute">
    <parent link="left_shoulder_roll_link"/>
    <child link="left_upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.570796" upper="1.570796" effort="3" velocity="5"/>
  </joint>

  <!-- ======== left_forearm ======== -->
  <link name="left_forearm">
    <inertial>
      <!-- mass: 0.121 kg [M] S4 (forearm + fixed hand) -->
      <!-- CoM 22.6 mm from the elbow along the forearm [M]; inertia about the CoM: uniform box of the collision box [E] -->
      <origin xyz="0.0226 0 0" rpy="0 0 0"/>
      <mass value="0.121"/>
      <inertia ixx="2.614e-05" ixy="0" ixz="0" iyy="0.0001351" iyz="0" izz="0.0001351"/>
    </inertial>
    <!-- left_forearm_box: 36x36x110 [E]: elbow to hand tip 110 mm (spec 3d [E]; S4 72 flagged doubtful; HOAP-2 100 to the wrist + gripper [H2]; HOAP-3 171 [H3]) -->
    <collision name="left_forearm_box">
      <origin xyz="0.055 0 0" rpy="0 0 0"/>
      <geometry><box size="0.11 0.036 0.036"/></geometry>
    </collision>
    <visual name="left_forearm_box">
      <origin xyz="0.055 0 0" rpy="0 0 0"/>
      <geometry><box size="0.11 0.036 0.036"/></geometry>
      <material name="hoap_blue"/>
    </visual>
  </link>
  <!-- left_elbow: upper arm 115 mm [M] (S4 notes a possible missing 10 mm). -90..+1 deg [M], -90 = fully bent -->
  <joint name="left_elbow" type="revolute">
    <parent link="left_upper_arm"/>
    <child link="left_forearm"/>
    <origin xyz="0.115 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.570796" upper="0.017453" effort="3" velocity="5"/>
  </joint>

</robot>
