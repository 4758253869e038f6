# whole_body_servo controller parameters for MBot (flat keys = ROS private parameter
# names of the node, ~rate etc.). Units SI: m, rad, s; heading angles in degrees.
# Per-joint values default from the URDF (limits) or a MoveIt-style joint_limits.yaml
# (joint_limits_file) and may be given as a list in chain order or as a map by joint name,
# e.g. joint_velocity_max: {left_arm_joint3: 0.8}; units by joint type (rad, rad/s, rad/s²;
# prismatic m, m/s, m/s²). Only MBot-specific values are listed here: this file copied to
# another robot (with its urdf_file, frames and base_kind) loads as it is.

# --- robot ---
urdf_file: ../robots/mbot.urdf        # relative to this file; the ROS node may use /robot_description
base_frame: base_link                 # chain root; goals are expressed in this frame
ee_frame: left_arm_virtual_endeffector  # chain tip (end effector)

# --- loop ---
rate: 20.0                            # control rate (Hz); Δt = 1/rate
mode: arm_base                        # arm (eq. 1, base still) | arm_base (eq. 4)
base_kind: omnidirectional            # omnidirectional (mecanum) | differential (ḃy ≡ 0)

# --- cost, eq. (4) ---
position_error_weights: [1.0, 1.0, 1.0]     # weights of the squared x, y, z position errors
orientation_error_weights: [1.0, 1.0, 1.0]  # weights of the squared orientation errors (about x, y, z)
orientation_error: log                # log (SO(3) log, θ·axis) | quaternion (2·vec(q_g ⊗ q_c⁻¹))
max_linear_speed: 0.3                 # tracked position error clamped to this × Δt (m/s)
max_angular_speed: 0.8                # tracked orientation error clamped to this × Δt (rad/s)
damping: 1.0e-3                       # ρ of ρ‖vΔt‖² (regularisation, damps singularities and chattering)
posture_weight: 1.0e-4                # μ of the posture term μ‖q + q̇Δt − posture‖² (0 = off; not in the paper)
posture_mode: ik                      # fixed (posture above) | ik: on a stall, pull toward the nearest IK solution
twist_tracking_weight: 100.0         # tracking weight of a jogging (twist) tick relative to a pose tick
ik_posture_weight: 1.0                # μ while an IK target is followed (base held still for an arm-only plan)
ik_stall_time: 1.0                    # s without progress before an IK target is planned
ik_replan_distance: 0.05              # m the goal may move before the IK target is dropped
ik_replan_angle: 0.1                  # rad the goal may turn before the IK target is dropped
ik_limit_margin: 0.01                 # IK targets stay this far inside the joint limits (rad)
ik_move_base: true                    # arm_base: if the arm alone cannot reach from here, plan arm + base (base pulled to its planned pose)
ik_look_ahead: true                   # arm: plan each new goal at once; where tracking would end in a collision, go by a clear IK solution from the start
ik_partial_gain: 0.5                  # arm: no IK solution clear of collisions → plan for a start that ended short if its error ≤ this × the error now (0: never)
# posture: {...}                      # posture configuration (rad or m by joint name), default mid-range of each joint
# goal_axes: [x, y, z, rx, ry]        # a 5-DoF arm: the rotation about the tool's z is free (default all six)
# W(v) = Σ wᵢ|vᵢ| (eq. 8): base x, y (per m/s), yaw (per rad/s); the joints' velocity_weights default 0
base_velocity_weights: [3.0e-4, 3.0e-4, 1.0e-3]

# --- joint-limit barrier P, eq. (2) ---
joint_limit_lambda: 1.0e-4            # λ: slope of −λ ln(distance to the limit after the step)
joint_limit_beta: 0.0                 # β: constant shift (does not change the solution)
joint_limit_margin: 0.2               # repulsion zones start this far inside each revolute joint's limits (rad; or a map by joint name)
# prismatic_joint_limit_margin: 0.02  # the same for prismatic joints (m)
# joint_repulsion_low: {...}          # optional explicit q_L by joint name (rad or m), overrides the margin
# joint_repulsion_high: {...}         # optional explicit q_H by joint name
barrier_inactive_lambda: 1.0e-9       # slope of barrier cones outside the zones (≈ 0; solver_fixed_structure)

# --- heading barrier B(γ), eq. (6–7), arm_base only ---
heading_lambda: 1.0e-3                # λ_b of −λ_b ln(180 − |γ|)
heading_beta: 0.0                     # β_b (constant)
heading_min_distance: 0.1             # goal distance (m) below which γ's linearisation is capped

# --- bounds ---
# joint_velocity_min/max: {...}       # default ∓ the URDF velocity limits (Cyton: 1.0 rad/s), tightened by joint_limits_file
# joint_limits_file: joint_limits.yaml  # MoveIt-style limits (relative to this file): velocity bounds the URDF's, acceleration
base_velocity_min: [-1.1, -1.1, -2.0]  # ḃx, ḃy (m/s), ḃθ (rad/s): MBot base controller limits
base_velocity_max: [1.1, 1.1, 2.0]

# --- safety: acceleration limits (|v − v_prev| ≤ a·Δt each tick; .inf switches one off) ---
# joint_acceleration_limits: {...}    # default joint_limits_file's, else twice the velocity bound per second:
# Cyton Gamma 1500 joints 2.0 rad/s² each — the URDF's 1.0 rad/s velocity limit reached in
# 0.5 s (10 ticks at 20 Hz). The Dynamixel MX servos can accelerate much harder unloaded;
# this is the value for a smooth arm carrying a gripper and object, chosen with the
# closed-loop experiments (success and time to goal unchanged against unlimited).
base_acceleration_limits: [2.5, 2.5, 1.0]  # ax, ay (m/s²), aθ (rad/s²): MBot base controller limits
max_linear_acceleration: 1.0          # end effector: tracked speed ramps up by a·Δt per tick and brakes as √(2·a·‖e_p‖) (m/s²)
max_angular_acceleration: 1.5         # the same for the orientation (rad/s²)

# --- safety: singularities ---
singularity_threshold: 0.04           # ε: below this σ_min of the arm Jacobian the damping grows
singularity_damping: 0.05             # ρ₁: extra damping at σ_min = 0 (ρ = damping + ρ₁(1 − (σ/ε)²))
joint_braking_margin: 0.008           # rad (or a map by joint name): a joint braking toward a limit stops this far inside it (encoder noise + backlash peak: ~2σ of 3 mrad + half of 5.8 mrad, Dynamixel MX)

# --- safety: collision avoidance (velocity dampers) ---
self_collision: true                  # keep the arm out of the robot's own body (URDF <collision>)
collision_safety_distance: 0.02       # d_safe (m): no pair of bodies gets closer
collision_detection_distance: 0.2     # d_detect (m): pairs nearer than this get a damper row
collision_damper_gain: 0.4            # ξ (m/s): approach speed allowed at d_detect, 0 at d_safe
collision_max_pairs: 16               # damper rows per tick (the nearest pairs)

# --- success / servo layer ---
position_tolerance: 0.01              # goal reached below this position error (m)
orientation_tolerance: 0.05           # and below this rotation angle (rad)
timeout: 120.0                        # seconds before a goal counts as failed

# --- solver ---
solver: dense                         # dense (src/control/dense_solver/: the same program, ~10x faster;
                                      # falls back to Clarabel, see README) | clarabel (the reference)
solver_max_iter: 50                   # interior-point iterations per tick
solver_time_limit: 0.02               # seconds per tick
solver_tolerance: 1.0e-7              # tol_gap_abs = tol_gap_rel = tol_feas
solver_equilibrate: true              # equilibration at set-up, reused by data updates
solver_reuse: true                    # update one solver's data each tick (false: rebuild each tick)
solver_fixed_structure: false         # true: all joint-barrier cones always present; false: only
                                      # those of joints in a repulsion zone (rebuilt when that set changes)

# --- active gaze (node layer; off: the head is left to the operator, as on the paper's robot) ---
gaze_enabled: false                   # point the head camera at the goal (and the gripper with ee_source: marker)
head_joints: [head_pan_joint]         # MBot's head: one pan joint (URDF: ±π/2, 1 rad/s)
head_command_topics: []               # empty: <joint>_position_controller/command (std_msgs/Float64)
gaze_camera_frame: head_camera_optical_frame
