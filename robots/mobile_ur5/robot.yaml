# Robot config of mobile_ur5, written by `whole_body_servo setup --urdf robots/mobile_ur5/mobile_ur5.urdf --tip grasp_link --root base_footprint --base omnidirectional --name mobile_ur5 --out robots/mobile_ur5`.
# Read by the node (~robot_config), the simulator and `experiment --robot`;
# `whole_body_servo check` validates it. Lines marked REVIEW are guesses.
robot: mobile_ur5
urdf: mobile_ur5.urdf
base_link: base_footprint               # chain root: the frame goals are given in
tip_link: grasp_link                    # chain tip: the end effector
base: omnidirectional                   # none | omnidirectional | differential
configurations:
  # The start of the simulator and the experiments: every joint at 0 (clamped into its limits),
  # 2.4 cm from the robot's own body. REVIEW: add your own (a tucked arm, a
  # pregrasp) and name the one to start from in the launch file.
  home:
    ur5_shoulder_pan_joint: 0.0
    ur5_shoulder_lift_joint: 0.0
    ur5_elbow_joint: 0.0
    ur5_wrist_1_joint: 0.0
    ur5_wrist_2_joint: 0.0
    ur5_wrist_3_joint: 0.0
# The head camera (the simulator's detector, `experiment`'s real-like rows) and
# the joints that aim it. REVIEW: found by name (*optical_frame) and by the tree.
camera_frame: head_camera_optical_frame
head_joints: [head_pan_joint, head_tilt_joint]
# Self-collision pairs never checked, sampled as MoveIt Setup Assistant does
# (10000 random configurations of every movable joint, seed 1): adjacent (joined by
# one joint), always (closer than 0.02 m, the safety distance, in >= 95 % of the
# samples), default (in collision at home), never (never closer than 0.05 m).
# min_distance (m) and close_share are what the samples showed. 87 link pairs
# stay checked.
disabled_collision_pairs:
  - {links: [base_link, front_left_wheel_link], reason: adjacent}
  - {links: [base_link, front_right_wheel_link], reason: adjacent}
  - {links: [base_link, rear_left_wheel_link], reason: adjacent}
  - {links: [base_link, rear_right_wheel_link], reason: adjacent}
  - {links: [base_link, mast_link], reason: adjacent}
  - {links: [mast_link, head_pan_link], reason: adjacent}
  - {links: [head_pan_link, head_tilt_link], reason: adjacent}
  - {links: [base_link, ur5_base_link], reason: adjacent}
  - {links: [ur5_base_link, ur5_shoulder_link], reason: adjacent}
  - {links: [ur5_shoulder_link, ur5_upper_arm_link], reason: adjacent}
  - {links: [ur5_upper_arm_link, ur5_forearm_link], reason: adjacent}
  - {links: [ur5_forearm_link, ur5_wrist_1_link], reason: adjacent}
  - {links: [ur5_wrist_1_link, ur5_wrist_2_link], reason: adjacent}
  - {links: [ur5_wrist_2_link, ur5_wrist_3_link], reason: adjacent}
  - {links: [ur5_wrist_3_link, gripper_link], reason: adjacent}
  - {links: [gripper_link, gripper_left_finger_link], reason: adjacent}
  - {links: [gripper_link, gripper_right_finger_link], reason: adjacent}
  - {links: [front_left_wheel_link, ur5_shoulder_link], reason: never, min_distance: 0.306, close_share: 0}
  - {links: [front_right_wheel_link, ur5_shoulder_link], reason: never, min_distance: 0.306, close_share: 0}
  - {links: [rear_left_wheel_link, ur5_shoulder_link], reason: never, min_distance: 0.487, close_share: 0}
  - {links: [rear_left_wheel_link, ur5_upper_arm_link], reason: never, min_distance: 0.064, close_share: 0}
  - {links: [rear_right_wheel_link, ur5_shoulder_link], reason: never, min_distance: 0.487, close_share: 0}
  - {links: [rear_right_wheel_link, ur5_upper_arm_link], reason: never, min_distance: 0.064, close_share: 0}
  - {links: [mast_link, ur5_shoulder_link], reason: never, min_distance: 0.359, close_share: 0}
  - {links: [head_pan_link, ur5_shoulder_link], reason: never, min_distance: 0.754, close_share: 0}
  - {links: [head_pan_link, ur5_upper_arm_link], reason: never, min_distance: 0.327, close_share: 0}
  - {links: [head_tilt_link, ur5_shoulder_link], reason: never, min_distance: 0.726, close_share: 0}
  - {links: [head_tilt_link, ur5_upper_arm_link], reason: never, min_distance: 0.3, close_share: 0}
  - {links: [ur5_base_link, ur5_upper_arm_link], reason: always, min_distance: -0.039, close_share: 1}
  - {links: [ur5_forearm_link, ur5_wrist_2_link], reason: always, min_distance: -0.021, close_share: 1}
  - {links: [ur5_wrist_1_link, ur5_wrist_3_link], reason: always, min_distance: 0.013, close_share: 1}
  - {links: [ur5_wrist_1_link, gripper_left_finger_link], reason: never, min_distance: 0.098, close_share: 0}
  - {links: [ur5_wrist_1_link, gripper_right_finger_link], reason: never, min_distance: 0.099, close_share: 0}
  - {links: [ur5_wrist_2_link, gripper_left_finger_link], reason: never, min_distance: 0.105, close_share: 0}
  - {links: [ur5_wrist_2_link, gripper_right_finger_link], reason: never, min_distance: 0.105, close_share: 0}
