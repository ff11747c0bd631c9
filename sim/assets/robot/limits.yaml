# Companion limits of humanoid.urdf: acceleration and jerk per actuated joint (position,
# velocity and effort limits are in the URDF), planning groups and named poses. Read by
# services/common/model/robot_model.h (RobotModel::Load) for the simulator, motion planning
# (time parameterization), grasp reachability and calibration.
#
# Units: rad/s² and rad/s³ for revolute joints, m/s² and m/s³ for the prismatic finger.
# armature (optional): reflected rotor inertia of the joint's drive, kg·m² (motor inertia ×
# gear ratio²; harmonic drives make it dominate the wrist). The simulator adds it to the joint's
# inertia; the robot's controller knows it as part of its own mass matrix.
# finger_right mimics finger_left and takes its limits; it is not listed.
# Named poses give every actuated joint (order: waist_yaw, arm_joint_1..7, finger_left). The
# finger value of a pose is nominal: moving to a named pose with a part in the hand (safe,
# the watchdog retreat) moves the arm group only and keeps the gripper as it is.

joints:
  waist_yaw:    {acceleration: 6.0,  jerk: 40.0,  armature: 0.6}
  arm_joint_1:  {acceleration: 8.0,  jerk: 60.0,  armature: 0.5}
  arm_joint_2:  {acceleration: 8.0,  jerk: 60.0,  armature: 0.5}
  arm_joint_3:  {acceleration: 10.0, jerk: 80.0,  armature: 0.25}
  arm_joint_4:  {acceleration: 10.0, jerk: 80.0,  armature: 0.25}
  arm_joint_5:  {acceleration: 15.0, jerk: 150.0, armature: 0.05}
  arm_joint_6:  {acceleration: 15.0, jerk: 150.0, armature: 0.05}
  arm_joint_7:  {acceleration: 15.0, jerk: 150.0, armature: 0.03}
  finger_left:  {acceleration: 1.0,  jerk: 10.0}

groups:
  arm: [waist_yaw, arm_joint_1, arm_joint_2, arm_joint_3, arm_joint_4, arm_joint_5, arm_joint_6,
        arm_joint_7]
  gripper: [finger_left]

named_poses:
  # Arm hanging relaxed beside the body, elbow slightly bent, gripper open.
  home:
    {waist_yaw: 0.0, arm_joint_1: 0.0, arm_joint_2: 0.12, arm_joint_3: 0.0, arm_joint_4: 0.25,
     arm_joint_5: 0.0, arm_joint_6: 0.0, arm_joint_7: 0.0, finger_left: 0.045}
  # Tucked: upper arm back, elbow folded, hand pointing down beside the hip with the jaws closing
  # along x, so a held part hangs along y inside the robot's footprint (tcp at about
  # (0.12, -0.28, 1.06) in base_link, behind the table edge at 0.20). Walking and the watchdog
  # retreat use it.
  safe:
    {waist_yaw: 0.0, arm_joint_1: -0.7, arm_joint_2: 0.3, arm_joint_3: 0.0, arm_joint_4: 2.3,
     arm_joint_5: 0.0, arm_joint_6: -1.6, arm_joint_7: 1.57, finger_left: 0.02}
  # From the bin station: camera_optical 0.50 m straight above the bin's inner floor centre,
  # looking down, image x along -y of the cell (the bin's 0.60 m side across the image).
  bin_view:
    {waist_yaw: -0.002, arm_joint_1: 2.620, arm_joint_2: 0.267, arm_joint_3: 2.215,
     arm_joint_4: 1.397, arm_joint_5: 0.566, arm_joint_6: 1.600, arm_joint_7: 2.348,
     finger_left: 0.045}
