<?xml version="1.0"?>
<!-- Humanoid upper body on a walking base, one 7-DOF arm (right), parallel-jaw gripper and a
     wrist RGB-D camera. Loaded by the simulator (Bullet multibody), motion planning, grasp
     reachability and calibration; acceleration/jerk limits, groups and named poses are in
     limits.yaml beside this file.

     Frames: base_link on the floor, x forward, y left, z up. At q = 0 every arm link frame is
     parallel to base_link and the arm hangs straight down; positive arm_joint_1 raises the arm
     forward, positive arm_joint_2 lifts it sideways (abduction), positive arm_joint_4 flexes the
     elbow. Shoulder centre 1.45 m above the floor (arm_joint_1..3 intersect there), upper arm
     0.30 m, forearm 0.28 m (elbow to wrist centre; arm_joint_6 and arm_joint_7 intersect there),
     wrist centre to tcp 0.18 m. finger_left opens 0 .. 0.045 m (jaw gap 2 q, stroke 90 mm);
     finger_right mimics it.

     Collision and visual geometry are the same primitives. Inertias are those of the link's
     primitives filled uniformly to the link's mass (services/common/model/test checks it).
     Masses: legs 30 kg, pelvis 8, torso with head 18, arm 11.2, hand 0.96 (palm, camera, jaws).
     Limits: shoulder 150 N·m, elbow 80 N·m, wrist 25-30 N·m, 2-3 rad/s; enough for a 2.3 kg
     part at full reach (~0.76 m: 17 N·m from the part + ~35 N·m from the arm at the shoulder). -->
<robot name="humanoid">
  <material name="light_grey"><color rgba="0.75 0.76 0.78 1"/></material>
  <material name="dark_grey"><color rgba="0.22 0.23 0.25 1"/></material>
  <material name="black"><color rgba="0.05 0.05 0.06 1"/></material>
  <material name="finger_pad"><color rgba="0.12 0.12 0.13 1"/></material>
  <!-- walking base: feet and legs (kinematic; walking is not simulated with legs); frame on the floor, x forward -->
  <link name="base_link">
    <inertial>
      <origin xyz="0.00354702 0 0.448839" rpy="0 0 0"/>
      <mass value="30"/>
      <inertia ixx="2.84737" ixy="0" ixz="0.0445689" iyy="2.50064" iyz="0" izz="0.442299"/>
    </inertial>
    <visual>
      <origin xyz="0.03 0.11 0.03" rpy="0 0 0"/>
      <geometry><box size="0.24 0.11 0.06"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <visual>
      <origin xyz="0.03 -0.11 0.03" rpy="0 0 0"/>
      <geometry><box size="0.24 0.11 0.06"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <visual>
      <origin xyz="0 0.11 0.505" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.89"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <visual>
      <origin xyz="0 -0.11 0.505" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.89"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <collision>
      <origin xyz="0.03 0.11 0.03" rpy="0 0 0"/>
      <geometry><box size="0.24 0.11 0.06"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.03 -0.11 0.03" rpy="0 0 0"/>
      <geometry><box size="0.24 0.11 0.06"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0.11 0.505" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.89"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.11 0.505" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.89"/></geometry>
    </collision>
  </link>
  <!-- pelvis, fixed on the walking base; top carries the waist actuator -->
  <link name="torso_mount">
    <inertial>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <mass value="8"/>
      <inertia ixx="0.0837333" ixy="0" ixz="0" iyy="0.0333333" iyz="0" izz="0.103733"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><box size="0.2 0.34 0.1"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><box size="0.2 0.34 0.1"/></geometry>
    </collision>
  </link>
  <joint name="torso_mount_joint" type="fixed">
    <parent link="base_link"/>
    <child link="torso_mount"/>
    <origin xyz="0 0 0.95" rpy="0 0 0"/>
  </joint>
  <!-- abdomen, chest, neck and head; frame on the waist axis -->
  <link name="torso">
    <inertial>
      <origin xyz="0.00162131 0 0.323536" rpy="0 0 0"/>
      <mass value="18"/>
      <inertia ixx="0.729441" ixy="0" ixz="-0.00923556" iyy="0.663426" iyz="0" izz="0.196665"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <geometry><cylinder radius="0.11" length="0.14"/></geometry>
      <material name="light_grey"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.3" rpy="0 0 0"/>
      <geometry><box size="0.22 0.34 0.32"/></geometry>
      <material name="light_grey"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.08"/></geometry>
      <material name="light_grey"/>
    </visual>
    <visual>
      <origin xyz="0.01 0 0.64" rpy="0 0 0"/>
      <geometry><box size="0.18 0.16 0.2"/></geometry>
      <material name="light_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <geometry><cylinder radius="0.11" length="0.14"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.3" rpy="0 0 0"/>
      <geometry><box size="0.22 0.34 0.32"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.08"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.01 0 0.64" rpy="0 0 0"/>
      <geometry><box size="0.18 0.16 0.2"/></geometry>
    </collision>
  </link>
  <joint name="waist_yaw" type="revolute">
    <parent link="torso_mount"/>
    <child link="torso"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="150" velocity="1.5"/>
    <dynamics damping="20" friction="1.5"/>
  </joint>
  <!-- right shoulder mount on the chest side; frame at the shoulder centre (j1-j3 intersect) -->
  <link name="shoulder">
    <inertial>
      <origin xyz="0 0.0725 0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.000561667" ixy="0" ixz="0" iyy="0.000853333" iyz="0" izz="0.000561667"/>
    </inertial>
    <visual>
      <origin xyz="0 0.0725 0" rpy="0 0 0"/>
      <geometry><box size="0.08 0.045 0.08"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0.0725 0" rpy="0 0 0"/>
      <geometry><box size="0.08 0.045 0.08"/></geometry>
    </collision>
  </link>
  <joint name="shoulder_joint" type="fixed">
    <parent link="torso"/>
    <child link="shoulder"/>
    <origin xyz="0.03 -0.22 0.4" rpy="0 0 0"/>
  </joint>
  <!-- shoulder pitch actuator -->
  <link name="arm_link_1">
    <inertial>
      <origin xyz="0 -0.005 0" rpy="0 0 0"/>
      <mass value="3"/>
      <inertia ixx="0.0049" ixy="0" ixz="0" iyy="0.00375" iyz="7.04172e-20" izz="0.0049"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.005 0" rpy="1.5708 0 0"/>
      <geometry><cylinder radius="0.05" length="0.11"/></geometry>
      <material name="light_grey"/>
    </visual>
    <collision>
      <origin xyz="0 -0.005 0" rpy="1.5708 0 0"/>
      <geometry><cylinder radius="0.05" length="0.11"/></geometry>
    </collision>
  </link>
  <joint name="arm_joint_1" type="revolute">
    <parent link="shoulder"/>
    <child link="arm_link_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.2" upper="3" effort="150" velocity="2"/>
    <dynamics damping="20" friction="1"/>
  </joint>
  <!-- shoulder roll actuator -->
  <link name="arm_link_2">
    <inertial>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.00253125" ixy="0" ixz="-5.00702e-20" iyy="0.00334896" iyz="0" izz="0.00334896"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.01" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.045" length="0.1"/></geometry>
      <material name="light_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.01" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.045" length="0.1"/></geometry>
    </collision>
  </link>
  <joint name="arm_joint_2" type="revolute">
    <parent link="arm_link_1"/>
    <child link="arm_link_2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-0.6" upper="2.8" effort="150" velocity="2"/>
    <dynamics damping="20" friction="1"/>
  </joint>
  <!-- upper arm (shoulder yaw output) with the elbow actuator -->
  <link name="arm_link_3">
    <inertial>
      <origin xyz="0 0 -0.204" rpy="0 0 0"/>
      <mass value="2.2"/>
      <inertia ixx="0.0160569" ixy="0" ixz="0" iyy="0.0159232" iyz="8.1837e-21" izz="0.00236115"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.16"/></geometry>
      <material name="light_grey"/>
    </visual>
    <visual>
      <origin xyz="0 0 -0.3" rpy="1.5708 0 0"/>
      <geometry><cylinder radius="0.045" length="0.09"/></geometry>
      <material name="light_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.16"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.3" rpy="1.5708 0 0"/>
      <geometry><cylinder radius="0.045" length="0.09"/></geometry>
    </collision>
  </link>
  <joint name="arm_joint_3" type="revolute">
    <parent link="arm_link_2"/>
    <child link="arm_link_3"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="80" velocity="2.5"/>
    <dynamics damping="12" friction="0.6"/>
  </joint>
  <!-- elbow output, start of the forearm -->
  <link name="arm_link_4">
    <inertial>
      <origin xyz="0 0 -0.0625" rpy="0 0 0"/>
      <mass value="1.4"/>
      <inertia ixx="0.000702917" ixy="0" ixz="0" iyy="0.000702917" iyz="0" izz="0.00112"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0625" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.035"/></geometry>
      <material name="light_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.0625" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.035"/></geometry>
    </collision>
  </link>
  <joint name="arm_joint_4" type="revolute">
    <parent link="arm_link_3"/>
    <child link="arm_link_4"/>
    <origin xyz="0 0 -0.3" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="2.4" effort="80" velocity="2.5"/>
    <dynamics damping="12" friction="0.6"/>
  </joint>
  <!-- forearm (wrist yaw output) with the wrist pitch actuator -->
  <link name="arm_link_5">
    <inertial>
      <origin xyz="0 0 -0.14" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.0043675" ixy="0" ixz="0" iyy="0.0042585" iyz="6.67433e-21" izz="0.000844"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.12"/></geometry>
      <material name="light_grey"/>
    </visual>
    <visual>
      <origin xyz="0 0 -0.2" rpy="1.5708 0 0"/>
      <geometry><cylinder radius="0.035" length="0.08"/></geometry>
      <material name="light_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.12"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.2" rpy="1.5708 0 0"/>
      <geometry><cylinder radius="0.035" length="0.08"/></geometry>
    </collision>
  </link>
  <joint name="arm_joint_5" type="revolute">
    <parent link="arm_link_4"/>
    <child link="arm_link_5"/>
    <origin xyz="0 0 -0.08" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="30" velocity="3"/>
    <dynamics damping="3" friction="0.25"/>
  </joint>
  <!-- wrist pitch output -->
  <link name="arm_link_6">
    <inertial>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.000145" ixy="0" ixz="0" iyy="0.000145" iyz="0" izz="0.00025"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.02"/></geometry>
      <material name="light_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.02"/></geometry>
    </collision>
  </link>
  <joint name="arm_joint_6" type="revolute">
    <parent link="arm_link_5"/>
    <child link="arm_link_6"/>
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2" upper="2" effort="25" velocity="3"/>
    <dynamics damping="3" friction="0.2"/>
  </joint>
  <!-- wrist roll flange -->
  <link name="arm_link_7">
    <inertial>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.000101875" ixy="0" ixz="0" iyy="0.000101875" iyz="0" izz="0.00018375"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.02"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.02"/></geometry>
    </collision>
  </link>
  <joint name="arm_joint_7" type="revolute">
    <parent link="arm_link_6"/>
    <child link="arm_link_7"/>
    <origin xyz="0 0 -0.04" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="25" velocity="3"/>
    <dynamics damping="2" friction="0.15"/>
  </joint>
  <!-- gripper body; z out of the palm (approach), y the closing direction -->
  <link name="palm">
    <inertial>
      <origin xyz="0 0 0.035" rpy="0 0 0"/>
      <mass value="0.7"/>
      <inertia ixx="0.00127167" ixy="0" ixz="0" iyy="0.000571667" iyz="0" izz="0.00127167"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.035" rpy="0 0 0"/>
      <geometry><box size="0.07 0.13 0.07"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.035" rpy="0 0 0"/>
      <geometry><box size="0.07 0.13 0.07"/></geometry>
    </collision>
  </link>
  <joint name="palm_joint" type="fixed">
    <parent link="arm_link_7"/>
    <child link="palm"/>
    <origin xyz="0 0 -0.02" rpy="3.14159265 0 0"/>
  </joint>
  <!-- left jaw; frame on its contact face -->
  <link name="finger_left_link">
    <inertial>
      <origin xyz="0 0.006 0.035" rpy="0 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="3.36267e-05" ixy="0" ixz="0" iyy="3.53333e-05" iyz="0" izz="3.62667e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0.006 0.035" rpy="0 0 0"/>
      <geometry><box size="0.02 0.012 0.07"/></geometry>
      <material name="finger_pad"/>
    </visual>
    <collision>
      <origin xyz="0 0.006 0.035" rpy="0 0 0"/>
      <geometry><box size="0.02 0.012 0.07"/></geometry>
    </collision>
  </link>
  <joint name="finger_left" type="prismatic">
    <parent link="palm"/>
    <child link="finger_left_link"/>
    <origin xyz="0 0 0.07" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.045" effort="120" velocity="0.15"/>
    <dynamics damping="8" friction="2"/>
  </joint>
  <!-- right jaw; frame on its contact face -->
  <link name="finger_right_link">
    <inertial>
      <origin xyz="0 -0.006 0.035" rpy="0 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="3.36267e-05" ixy="0" ixz="0" iyy="3.53333e-05" iyz="0" izz="3.62667e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.006 0.035" rpy="0 0 0"/>
      <geometry><box size="0.02 0.012 0.07"/></geometry>
      <material name="finger_pad"/>
    </visual>
    <collision>
      <origin xyz="0 -0.006 0.035" rpy="0 0 0"/>
      <geometry><box size="0.02 0.012 0.07"/></geometry>
    </collision>
  </link>
  <joint name="finger_right" type="prismatic">
    <parent link="palm"/>
    <child link="finger_right_link"/>
    <origin xyz="0 0 0.07" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.045" effort="120" velocity="0.15"/>
    <dynamics damping="8" friction="2"/>
    <mimic joint="finger_left" multiplier="1" offset="0"/>
  </joint>
  <!-- tool centre point between the fingertips: z approach, y closing direction -->
  <link name="tcp"/>
  <joint name="tcp_joint" type="fixed">
    <parent link="palm"/>
    <child link="tcp"/>
    <origin xyz="0 0 0.12" rpy="0 0 0"/>
  </joint>
  <!-- wrist RGB-D camera body (x forward along the approach); frame on its front face -->
  <link name="camera_link">
    <inertial>
      <origin xyz="-0.0125 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="7.27083e-05" ixy="0" ixz="0" iyy="1.04167e-05" iyz="0" izz="7.27083e-05"/>
    </inertial>
    <visual>
      <origin xyz="-0.0125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.025 0.09 0.025"/></geometry>
      <material name="black"/>
    </visual>
    <collision>
      <origin xyz="-0.0125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.025 0.09 0.025"/></geometry>
    </collision>
  </link>
  <joint name="camera_joint" type="fixed">
    <parent link="palm"/>
    <child link="camera_link"/>
    <origin xyz="0.06 0 0.045" rpy="3.14159265 -1.57079633 0"/>
  </joint>
  <!-- optical frame: z forward, x right, y down -->
  <link name="camera_optical"/>
  <joint name="camera_optical_joint" type="fixed">
    <parent link="camera_link"/>
    <child link="camera_optical"/>
    <origin xyz="0 0 0" rpy="-1.57079633 0 -1.57079633"/>
  </joint>
</robot>
