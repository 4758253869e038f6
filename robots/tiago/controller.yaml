# whole_body_servo parameters for tiago, written by `whole_body_servo setup --urdf .cache/robot-data/share/example-robot-data/robots/tiago_description/robots/tiago.urdf --tip hand_grasping_frame --root base_footprint --base differential --name tiago --out robots/tiago`.
# Flat keys = the node's private ROS parameters (servo.launch loads this file);
# units SI: m, rad, s (a prismatic joint's values in m, m/s, m/s²). Only what
# differs from the built-in defaults is set: every other parameter and its
# default is in docs/parameters.md. `whole_body_servo check` validates the file.
# Lines marked REVIEW are values setup could not know: check each before
# running the robot.

# --- robot ---
base_frame: base_footprint              # chain root; goals are expressed in this frame
ee_frame: hand_grasping_frame           # chain tip (end effector)

# --- loop ---
mode: arm_base                          # arm and base together (arm: the base stays still)
base_kind: differential                 # as the robot config's base
# REVIEW: the base's limits, cautious values (the built-in defaults are MBot's
# base controller's, 1.1 m/s and 2 rad/s): x, y (m/s, m/s²), yaw (rad/s,
# rad/s²); y is unused on a differential base.
base_velocity_min: [-0.5, -0.5, -1.0]
base_velocity_max: [0.5, 0.5, 1.0]
base_acceleration_limits: [1.0, 1.0, 1.0]

# --- joints ---
# Velocity bounds come from the URDF's <limit velocity>; acceleration limits
# default to twice them per second (full speed in 0.5 s). REVIEW: set
# joint_limits_file to your MoveIt joint_limits.yaml, or give values by name
# (units by joint type), e.g. joint_acceleration_limits: {arm_7_joint: 3.52}

# --- commands ---
# REVIEW: how your arm is driven. per_joint: Float64 on <joint>_velocity_controller/command;
# group: Float64MultiArray velocities; trajectory: trajectory_msgs/JointTrajectory
# (a JointTrajectoryController); position_group: Float64MultiArray positions.
joint_command: trajectory
joint_trajectory_topic: arm_controller/command # REVIEW

# --- goal ---
goal_frame: ar_marker_0                 # REVIEW: the tf frame perception publishes the target as

# --- active gaze (off by default) ---
head_joints: [head_1_joint, head_2_joint]
gaze_camera_frame: xtion_rgb_optical_frame
