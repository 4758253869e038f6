# MBot robot config: which URDF, which chain the controller drives, which base,
# and the named start configurations of the paper's experiments (radians).
robot: mbot
urdf: mbot.urdf
base_link: base_link
tip_link: left_arm_virtual_endeffector
base: omnidirectional
# The simulator's head camera and the joint that aims it (the pan joint turns toward
# the goal; `head_pan_joint` is not in the arm chain: a passive joint of the collision
# model, its head body placed where the camera turned it).
camera_frame: head_camera_optical_frame
head_joints: [head_pan_joint]
configurations:
  # Arm straight up: joint0 turns the tilted shoulder so that joint1 is horizontal,
  # joint1 raises the arm vertically (end effector at about (0.06, 0.30, 1.28) m).
  candle:
    left_arm_joint0: 1.0472
    left_arm_joint1: -1.5708
    left_arm_joint2: 0.0
    left_arm_joint3: 0.0
    left_arm_joint4: 0.0
    left_arm_joint5: 0.0
    left_arm_joint6: 0.0
  # Arm folded in front of the robot, gripper pointing forward (+x): end effector at
  # about (0.373, 0.192, 0.753) m with its approach axis (-z of the end-effector
  # frame) along base +x. Its orientation is the nominal grasp orientation.
  pregrasp:
    left_arm_joint0: 0.3843
    left_arm_joint1: -1.5306
    left_arm_joint2: 1.5536
    left_arm_joint3: -1.359
    left_arm_joint4: 1.2844
    left_arm_joint5: 0.8519
    left_arm_joint6: -1.2076
  # The arm folded low at the robot's left, gripper forward in the nominal grasp
  # orientation: end effector at about (0.42, 0.35, 0.45) m, every self-collision
  # pair ≥ 2.5 cm apart. Out of the head camera's view of the front workspace: from
  # `pregrasp` the hand sits 27 cm in front of the camera, in the middle of its image,
  # on the line of sight to every front goal, and hides the marker within the first
  # second of every real-like trial; from here it comes up to the goal from below and
  # covers the marker only on the final approach, as the paper describes (§VIII-C).
  # The start of the real-robot-like front rows (src/sim/scenario.rs); an IK solution
  # of that pose within 0.1 rad of every joint limit.
  pregrasp_low:
    left_arm_joint0: -2.0066
    left_arm_joint1: -0.6252
    left_arm_joint2: -1.0431
    left_arm_joint3: -1.5072
    left_arm_joint4: -1.5536
    left_arm_joint5: 0.9528
    left_arm_joint6: 0.5586
  # Gripper low in front of the robot, below a 0.40 m table top: end effector at about
  # (0.40, 0.23, 0.35) m, every self-collision pair ≥ 5 cm apart (the start of the
  # table-base-on experiment, where the arm must lift over the table edge).
  low:
    left_arm_joint0: 1.481
    left_arm_joint1: -1.3807
    left_arm_joint2: 1.63
    left_arm_joint3: -0.2215
    left_arm_joint4: 0.6907
    left_arm_joint5: 0.1606
    left_arm_joint6: -1.6144
# Self-collision pairs that are never checked (besides links joined directly by a
# URDF joint, which never are). Each one either can never collide within the joint
# limits or always touches by construction; the test
# `mbot_disabled_pairs_never_collide_or_always_touch` checks that by sampling.
disabled_collision_pairs:
  # Only joint0 moves the shoulder roll link, about the axis it sits on: its
  # distance to the body it is mounted on stays at 2.4 cm (torso), 6 cm (base),
  # 8.5 cm (head).
  - [left_arm_shoulder_roll, torso_link]
  - [left_arm_shoulder_roll, base_link]
  - [left_arm_shoulder_roll, head_link]
  # Links two joints apart along the arm, whose public collision boxes never come
  # within 5 mm of each other inside the joint limits (the joint ranges keep them
  # apart).
  - [left_arm_base_link, left_arm_shoulder_pitch]
  - [left_arm_shoulder_roll, left_arm_shoulder_yaw]
  - [left_arm_shoulder_pitch, left_arm_elbow_pitch]
  - [left_arm_shoulder_yaw, left_arm_elbow_yaw]
  - [left_arm_elbow_pitch, left_arm_wrist_pitch]
  # The elbow yaw box and the wrist box of the public model overlap across the
  # short wrist pitch link between them in almost every configuration (and the
  # gripper box never comes near the elbow yaw link).
  - [left_arm_elbow_yaw, left_arm_wrist_roll]
