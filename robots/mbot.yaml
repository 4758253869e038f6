# MBot robot config: which URDF, which chain the controller drives, which base,
# and the named start configurations of the paper's experiments (radians).
robot: mbot
urdf: mbot.urdf
base_link: base_link
tip_link: left_arm_virtual_endeffector
base: omnidirectional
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
