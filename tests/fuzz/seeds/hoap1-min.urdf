<?xml version="1.0"?>
<robot name="hoap1">
  <mujoco>
    <compiler discardvisual="true" fusestatic="false"/>
  </mujoco>
  <material name="hoap_white"><color rgba="0.85 0.85 0.88 1"/></material>
  <material name="hoap_blue"><color rgba="0.25 0.35 0.75 1"/></material>
  <material name="hoap_dark"><color rgba="0.25 0.25 0.28 1"/></material>
  <link name="torso">
    <inertial>
      <origin xyz="0 0 0.114" rpy="0 0 0"/>
      <mass value="2.4824"/>
      <inertia ixx="0.008823" ixy="0" ixz="0.0001369" iyy="0.01104" iyz="0" izz="0.007678"/>
    </inertial>
    <collision name="body">
      <origin xyz="0.01 0 0.108" rpy="0 0 0"/>
      <geometry><box size="0.1 0.124 0.136"/></geometry>
    </collision>
    <visual name="body">
      <origin xyz="0.01 0 0.108" rpy="0 0 0"/>
      <geometry><box size="0.1 0.124 0.136"/></geometry>
      <material name="hoap_white"/>
    </visual>
    <collision name="head">
      <origin xyz="0 0 0.211" rpy="0 0 0"/>
      <geometry><box size="0.07 0.07 0.07"/></geometry>
    </collision>
    <visual name="head">
      <origin xyz="0 0 0.211" rpy="0 0 0"/>
      <geometry><box size="0.07 0.07 0.07"/></geometry>
      <material name="hoap_white"/>
    </visual>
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
  <link name="right_hip_yaw_link">
    <inertial>
      <origin xyz="0 0 0.044" rpy="0 0 0"/>
      <mass value="0.14"/>
      <inertia ixx="2.539e-05" ixy="0" ixz="0" iyy="2.539e-05" iyz="0" izz="3.733e-05"/>
    </inertial>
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
  <joint name="right_hip_yaw" type="revolute">
    <parent link="torso"/>
    <child link="right_hip_yaw_link"/>
    <origin xyz="0 -0.039 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.570796" upper="0.523599" effort="3" velocity="5"/>
  </joint>
  <link name="right_hip_roll_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.19"/>
      <inertia ixx="5.067e-05" ixy="0" ixz="0" iyy="5.067e-05" iyz="0" izz="5.067e-05"/>
    </inertial>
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
  <joint name="right_hip_roll" type="revolute">
    <parent link="right_hip_yaw_link"/>
    <child link="right_hip_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.523599" upper="0.349066" effort="4.5" velocity="5"/>
  </joint>
  <link name="right_thigh">
    <inertial>
      <origin xyz="0 0 -0.09" rpy="0 0 0"/>
      <mass value="0.387"/>
      <inertia ixx="0.0003773" ixy="0" ixz="0" iyy="0.0003418" iyz="0" izz="0.0001967"/>
    </inertial>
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
  <joint name="right_hip_pitch" type="revolute">
    <parent link="right_hip_roll_link"/>
    <child link="right_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.007129" upper="1.221730" effort="3" velocity="5"/>
  </joint>
  <link name="right_shank">
    <inertial>
      <origin xyz="0.0106 0 -0.0426" rpy="0 0 0"/>
      <mass value="0.286"/>
      <inertia ixx="0.00053" ixy="0" ixz="0" iyy="0.00053" iyz="0" izz="0.00011"/>
    </inertial>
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
  <joint name="right_knee" type="revolute">
    <parent link="right_thigh"/>
    <child link="right_shank"/>
    <origin xyz="0 0 -0.097" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.000000" upper="2.094395" effort="4.5" velocity="5"/>
  </joint>
  <link name="right_ankle_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.16"/>
      <inertia ixx="4.715e-05" ixy="0" ixz="0" iyy="3.861e-05" iyz="0" izz="4.309e-05"/>
    </inertial>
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
  <joint name="right_ankle_pitch" type="revolute">
    <parent link="right_shank"/>
    <child link="right_ankle_link"/>
    <origin xyz="0 0 -0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.047198" upper="1.047198" effort="4.5" velocity="5"/>
  </joint>
  <link name="right_foot">
    <inertial>
      <origin xyz="0 0 -0.0168" rpy="0 0 0"/>
      <mass value="0.161"/>
      <inertia ixx="7.304e-05" ixy="0" ixz="0" iyy="0.0001426" iyz="0" izz="0.0001727"/>
    </inertial>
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
  <joint name="right_ankle_roll" type="revolute">
    <parent link="right_ankle_link"/>
    <child link="right_foot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.314159" upper="0.314159" effort="3" velocity="5"/>
  </joint>
  <link name="right_shoulder_link">
    <inertial>
      <origin xyz="0 0.015 0" rpy="0 0 0"/>
      <mass value="0.14"/>
      <inertia ixx="2.562e-05" ixy="0" ixz="0" iyy="3.024e-05" iyz="0" izz="2.562e-05"/>
    </inertial>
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
  <joint name="right_shoulder_pitch" type="revolute">
    <parent link="torso"/>
    <child link="right_shoulder_link"/>
    <origin xyz="0 -0.09 0.15" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.570796" upper="2.617994" effort="3" velocity="5"/>
  </joint>
  <link name="right_shoulder_roll_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.075"/>
      <inertia ixx="1.28e-05" ixy="0" ixz="0" iyy="1.28e-05" iyz="0" izz="1.28e-05"/>
    </inertial>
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
  <joint name="right_shoulder_roll" type="revolute">
    <parent link="right_shoulder_link"/>
    <child link="right_shoulder_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.658063" upper="0.000000" effort="3" velocity="5"/>
  </joint>
  <link name="right_upper_arm">
    <inertial>
      <origin xyz="0.086 0 0" rpy="0 0 0"/>
      <mass value="0.099"/>
      <inertia ixx="2.138e-05" ixy="0" ixz="0" iyy="8.672e-05" iyz="0" izz="8.672e-05"/>
    </inertial>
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
  <joint name="right_upper_arm_yaw" type="revolute">
    <parent link="right_shoulder_roll_link"/>
    <child link="right_upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.570796" upper="1.570796" effort="3" velocity="5"/>
  </joint>
  <link name="right_forearm">
    <inertial>
      <origin xyz="0.0226 0 0" rpy="0 0 0"/>
      <mass value="0.121"/>
      <inertia ixx="2.614e-05" ixy="0" ixz="0" iyy="0.0001351" iyz="0" izz="0.0001351"/>
    </inertial>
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
  <joint name="right_elbow" type="revolute">
    <parent link="right_upper_arm"/>
    <child link="right_forearm"/>
    <origin xyz="0.115 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.570796" upper="0.017453" effort="3" velocity="5"/>
  </joint>
  <link name="left_hip_yaw_link">
    <inertial>
      <origin xyz="0 0 0.044" rpy="0 0 0"/>
      <mass value="0.14"/>
      <inertia ixx="2.539e-05" ixy="0" ixz="0" iyy="2.539e-05" iyz="0" izz="3.733e-05"/>
    </inertial>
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
  <joint name="left_hip_yaw" type="revolute">
    <parent link="torso"/>
    <child link="left_hip_yaw_link"/>
    <origin xyz="0 0.039 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.523599" upper="1.570796" effort="3" velocity="5"/>
  </joint>
  <link name="left_hip_roll_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.19"/>
      <inertia ixx="5.067e-05" ixy="0" ixz="0" iyy="5.067e-05" iyz="0" izz="5.067e-05"/>
    </inertial>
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
  <joint name="left_hip_roll" type="revolute">
    <parent link="left_hip_yaw_link"/>
    <child link="left_hip_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.349066" upper="0.523599" effort="4.5" velocity="5"/>
  </joint>
  <link name="left_thigh">
    <inertial>
      <origin xyz="0 0 -0.09" rpy="0 0 0"/>
      <mass value="0.387"/>
      <inertia ixx="0.0003773" ixy="0" ixz="0" iyy="0.0003418" iyz="0" izz="0.0001967"/>
    </inertial>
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
  <joint name="left_hip_pitch" type="revolute">
    <parent link="left_hip_roll_link"/>
    <child link="left_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.007129" upper="1.221730" effort="3" velocity="5"/>
  </joint>
  <link name="left_shank">
    <inertial>
      <origin xyz="0.0106 0 -0.0426" rpy="0 0 0"/>
      <mass value="0.286"/>
      <inertia ixx="0.00053" ixy="0" ixz="0" iyy="0.00053" iyz="0" izz="0.00011"/>
    </inertial>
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
  <joint name="left_knee" type="revolute">
    <parent link="left_thigh"/>
    <child link="left_shank"/>
    <origin xyz="0 0 -0.097" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.000000" upper="2.094395" effort="4.5" velocity="5"/>
  </joint>
  <link name="left_ankle_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.16"/>
      <inertia ixx="4.715e-05" ixy="0" ixz="0" iyy="3.861e-05" iyz="0" izz="4.309e-05"/>
    </inertial>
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
  <joint name="left_ankle_pitch" type="revolute">
    <parent link="left_shank"/>
    <child link="left_ankle_link"/>
    <origin xyz="0 0 -0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.047198" upper="1.047198" effort="4.5" velocity="5"/>
  </joint>
  <link name="left_foot">
    <inertial>
      <origin xyz="0 0 -0.0168" rpy="0 0 0"/>
      <mass value="0.161"/>
      <inertia ixx="7.304e-05" ixy="0" ixz="0" iyy="0.0001426" iyz="0" izz="0.0001727"/>
    </inertial>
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
  <joint name="left_ankle_roll" type="revolute">
    <parent link="left_ankle_link"/>
    <child link="left_foot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.314159" upper="0.314159" effort="3" velocity="5"/>
  </joint>
  <link name="left_shoulder_link">
    <inertial>
      <origin xyz="0 -0.015 0" rpy="0 0 0"/>
      <mass value="0.14"/>
      <inertia ixx="2.562e-05" ixy="0" ixz="0" iyy="3.024e-05" iyz="0" izz="2.562e-05"/>
    </inertial>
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
  <joint name="left_shoulder_pitch" type="revolute">
    <parent link="torso"/>
    <child link="left_shoulder_link"/>
    <origin xyz="0 0.09 0.15" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.570796" upper="2.617994" effort="3" velocity="5"/>
  </joint>
  <link name="left_shoulder_roll_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.075"/>
      <inertia ixx="1.28e-05" ixy="0" ixz="0" iyy="1.28e-05" iyz="0" izz="1.28e-05"/>
    </inertial>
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
  <joint name="left_shoulder_roll" type="revolute">
    <parent link="left_shoulder_link"/>
    <child link="left_shoulder_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.000000" upper="1.658063" effort="3" velocity="5"/>
  </joint>
  <link name="left_upper_arm">
    <inertial>
      <origin xyz="0.086 0 0" rpy="0 0 0"/>
      <mass value="0.099"/>
      <inertia ixx="2.138e-05" ixy="0" ixz="0" iyy="8.672e-05" iyz="0" izz="8.672e-05"/>
    </inertial>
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
  <joint name="left_upper_arm_yaw" type="revolute">
    <parent link="left_shoulder_roll_link"/>
    <child link="left_upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.570796" upper="1.570796" effort="3" velocity="5"/>
  </joint>
  <link name="left_forearm">
    <inertial>
      <origin xyz="0.0226 0 0" rpy="0 0 0"/>
      <mass value="0.121"/>
      <inertia ixx="2.614e-05" ixy="0" ixz="0" iyy="0.0001351" iyz="0" izz="0.0001351"/>
    </inertial>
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
  <joint name="left_elbow" type="revolute">
    <parent link="left_upper_arm"/>
    <child link="left_forearm"/>
    <origin xyz="0.115 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.570796" upper="0.017453" effort="3" velocity="5"/>
  </joint>
</robot>
