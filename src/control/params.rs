//! The controller's parameters: one struct, documented defaults and units, validation.
//!
//! Field names are the flat ROS parameter / YAML keys (see [`super::param_file`]).

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use super::joint_limits_file::JointLimitsFile;
use super::{ControlError, ParamWarning};
use crate::kinematics::GoalAxes;
use crate::model::{BaseKind, Chain, JointKind, PositionLimits};

/// Which velocities the controller decides.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Arm joints only (paper eq. 1): the base variables are absent, the base command is zero.
    Arm,
    /// Arm joints and the mobile base together (paper eq. 4).
    #[default]
    ArmBase,
}

impl Mode {
    /// The spelling used in parameter files and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Arm => "arm",
            Self::ArmBase => "arm_base",
        }
    }
}

impl std::str::FromStr for Mode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "arm" => Ok(Self::Arm),
            "arm_base" => Ok(Self::ArmBase),
            other => Err(format!("unknown mode '{other}' (expected arm or arm_base)")),
        }
    }
}

/// Where the target of the posture term `μ‖q + q̇Δt − q_posture‖²` comes from.
///
/// Not in the paper: the tick's tracking term is greedy, and a 7-DoF arm pinned at a
/// joint limit can stall away from a goal it could reach by another path (the paper's
/// "local minima"). With [`PostureMode::Ik`], when the error stops improving the
/// controller plans a joint configuration that reaches the goal (multi-start damped
/// least squares within the limits, the solution nearest to the arm) and pulls the arm
/// toward it with `ik_posture_weight` until it is there; otherwise it uses `posture`
/// with `posture_weight`, as [`PostureMode::Fixed`] always does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum PostureMode {
    /// The fixed `posture` configuration, weighted by `posture_weight` (0 switches it off).
    Fixed,
    /// An IK configuration for the current goal, falling back to `posture`.
    #[default]
    Ik,
}

/// Which solver solves the tick program (`solver` parameter).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SolverKind {
    /// The dense interior-point method written for the tick program
    /// (`src/control/dense_solver/`), falling back to Clarabel on a failure.
    #[default]
    Dense,
    /// Clarabel, the general conic solver (the reference).
    Clarabel,
}

/// How the 3-D orientation part of the pose error is formed from the goal and
/// current orientations `R_g`, `R_c` (both in the base frame), with
/// `q_err = q_goal ⊗ q_cur⁻¹` taken with `w ≥ 0`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum OrientationErrorKind {
    /// SO(3) logarithm `θ·axis` of `R_g R_cᵀ` (rad): the rotation vector an angular
    /// velocity must integrate to, exact for large errors (the default).
    #[default]
    Log,
    /// `2·vec(q_err)` = `2 sin(θ/2)·axis` (paper footnote 9, the original node):
    /// the same direction, but it under-estimates large errors (2 instead of π at θ = π),
    /// so large rotations converge more slowly.
    Quaternion,
}

/// Default joint velocity bound when the URDF gives none (rad/s or m/s).
pub const DEFAULT_JOINT_VELOCITY_LIMIT: f64 = 1.0;

/// All parameters of the whole-body controller.
///
/// Units: SI (m, rad, s); angles of the heading barrier in degrees as in the paper.
/// Per-joint values (`Vec<f64>`, one per chain joint in chain order) are in the joint's
/// own units: rad, rad/s, rad/s² for revolute and continuous joints, m, m/s, m/s² for
/// prismatic ones. Base values are `[ḃx, ḃy, ḃθ]` (m/s, m/s, rad/s); they are ignored
/// in [`Mode::Arm`], and `ḃy`'s with a differential base.
///
/// Every per-joint value defaults from the robot: the URDF's limits, tightened by a
/// MoveIt-style `joint_limits.yaml` when `joint_limits_file` names one (see
/// [`super::param_file`] for the precedence: explicit parameter > joint_limits.yaml >
/// URDF > default).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ControlParams {
    /// Control rate (Hz); the tick period is `Δt = 1/rate`. Default 20; allowed
    /// [`MIN_RATE`, `MAX_RATE`] = [0.1, 10 000] Hz (a tick period from 0.1 ms to 10 s).
    pub rate: f64,
    /// Arm only or arm + base. Default [`Mode::ArmBase`].
    pub mode: Mode,
    /// The mobile base's kinematics (used in [`Mode::ArmBase`]). Default omnidirectional.
    pub base_kind: BaseKind,
    /// L1 weights `wᵢ` of `W(v) = Σ wᵢ|vᵢ|` (eq. 8) of the arm joints (per rad/s or m/s,
    /// chain order). Default 0.
    pub velocity_weights: Vec<f64>,
    /// L1 weights of the base velocities `[ḃx, ḃy (per m/s), ḃθ (per rad/s)]`. Default
    /// [`ControlParams::DEFAULT_BASE_WEIGHTS`] (omnidirectional) or
    /// [`ControlParams::DIFFERENTIAL_BASE_WEIGHTS`]: the base moves only when the residual
    /// the arm leaves is larger than about `w/(2Δt)` (see the module docs).
    pub base_velocity_weights: [f64; 3],
    /// The components of the goal pose tracked: default all six, `[x, y, z, rx, ry,
    /// rz]`; position axes along the base frame's axes, rotation axes about the goal
    /// frame's (`[x, y, z, rx, ry]` leaves the rotation about the tool's own z free: a
    /// 5-DoF arm). The free components get weight 0, and the error clamps, ramps,
    /// braking, the tolerances (`within_tolerance`, hence `e_success`), the IK posture
    /// planner and the reported pose error use the constrained ones only (see
    /// [`crate::kinematics::GoalAxes`]).
    pub goal_axes: GoalAxes,
    /// Weights of the squared position error components x, y, z (base frame). Default 1.
    pub position_error_weights: [f64; 3],
    /// Weights of the squared orientation error components about x, y, z (base frame;
    /// the goal frame's when `goal_axes` frees one or two rotation axes). Default 1.
    pub orientation_error_weights: [f64; 3],
    /// How the orientation error is computed. Default [`OrientationErrorKind::Log`].
    pub orientation_error: OrientationErrorKind,
    /// The position error tracked in one tick is clamped to `max_linear_speed·Δt` (m/s):
    /// the end effector's commanded Cartesian speed. Default 0.3 m/s.
    pub max_linear_speed: f64,
    /// The orientation error tracked in one tick is clamped to `max_angular_speed·Δt` (rad/s). Default 0.8.
    pub max_angular_speed: f64,
    /// Damping `ρ` of the term `ρ‖v Δt‖²` (unitless, velocities in rad or m per tick):
    /// regularisation that makes the solution unique, damps motion near singularities and
    /// stops the period-2 chattering a deadbeat step can fall into (seen at 1e-4). Default 1e-3.
    pub damping: f64,
    /// Weight `μ` of the optional posture term `μ‖q + vΔt − q_posture‖²` (per rad²; not in
    /// the paper): pulls the arm, in the null space of the task mostly, towards
    /// `posture` and away from the joint limits, against local minima. 0 switches it off.
    /// Default 1e-4 (closed-loop success on random goals rose from ~75 % to ~80-85 %).
    pub posture_weight: f64,
    /// The posture configuration (rad or m per joint). Default: the middle of each joint's
    /// range (0 for a continuous joint, which the posture term pulls the short way round).
    pub posture: Vec<f64>,
    /// Where the posture term's target comes from. Default [`PostureMode::Ik`].
    pub posture_mode: PostureMode,
    /// Posture weight `μ` while an IK target is held ([`PostureMode::Ik`]): much larger
    /// than `posture_weight`, it walks the arm in joint space toward a configuration
    /// known to reach the goal, out of the tracking term's local minima. Default 1.
    pub ik_posture_weight: f64,
    /// The tracking term's weight on a velocity-target tick
    /// ([`super::Controller::tick_twist`], jogging) relative to a pose tick. A jog twist
    /// of a few cm/s makes a tracking error of a few mm per tick, against which the
    /// joint-limit barrier's push, the damping and the posture term would bend the
    /// motion by 20–40 % near a limit; weighting tracking up keeps the end effector on
    /// the commanded twist while the hard bounds, braking curves, acceleration limits
    /// and collision rows still hold. Default 100.
    pub twist_tracking_weight: f64,
    /// The IK target is dropped when the goal (base frame) moved more than this (m). Default 0.05.
    pub ik_replan_distance: f64,
    /// ... or turned more than this (rad). Default 0.1.
    pub ik_replan_angle: f64,
    /// How long (s) the pose error may fail to improve before an IK target is planned. Default 1.
    pub ik_stall_time: f64,
    /// IK targets stay this far inside each joint limit (rad or m). Default 0.01.
    pub ik_limit_margin: f64,
    /// In `arm_base` mode, when no arm-only IK solution reaches the goal from where the
    /// base stands, plan a whole-body one (arm + base displacement) and pull the base
    /// toward it too ([`PostureMode::Ik`] only). Default true.
    pub ik_move_base: bool,
    /// In `arm` mode, search the IK of each new goal at once (over ticks, as a stall's
    /// search): when the configuration Cartesian tracking would lead to — the goal, or
    /// pinned short of it at joint limits — collides and another arm configuration
    /// reaches the goal, pull toward that one from the start instead of after tracking
    /// has crept along the collision dampers into a stall ([`PostureMode::Ik`] only).
    /// Default true.
    pub ik_look_ahead: bool,
    /// In `arm` mode, a stall search that finds no IK solution of the goal (none reaches
    /// it clear of collisions: beyond reach, or at its edge as perceived) may plan for an
    /// IK start that ended short of it, clear of collisions, when that start's error
    /// (m + 0.2 × rad) is at most this share of the arm's error now; tracking finishes
    /// from there ([`PostureMode::Ik`] only). In `[0, 1)`; 0: never. Default 0.5.
    pub ik_partial_gain: f64,
    /// Slope `λ` of the joint-limit barrier (eq. 2). Default 1e-4.
    pub joint_limit_lambda: f64,
    /// Shift `β` of the joint-limit barrier (eq. 2); a constant, it does not change the
    /// solution. Default 0.
    pub joint_limit_beta: f64,
    /// Make the joint-limit barrier C¹ at its zone edge (true, default): inside a zone it is
    /// `−λ ln(s) + λ s/s_L + β` (`s` the distance to the limit after the step, `s_L` the
    /// zone's width), whose slope is 0 where the zone starts, so a joint resting at the
    /// edge (a goal beyond reach) does not chatter in and out of the zone. false: the
    /// paper's eq. (2) as written, whose slope jumps from 0 to `λ/s_L` at the edge.
    pub joint_limit_barrier_smooth: bool,
    /// Distance (rad) of the repulsion start points from the limits of the revolute
    /// joints: `q_L = q_min + margin`, `q_H = q_max − margin` unless given per joint
    /// (`joint_limit_margin` as a map) or explicitly (`joint_repulsion_low/high`).
    /// Default 0.2. A margin of half a joint's range or more puts both start points at
    /// its middle (the loader warns, naming the joint).
    pub joint_limit_margin: f64,
    /// The same for the prismatic joints (m). Default
    /// [`ControlParams::DEFAULT_PRISMATIC_LIMIT_MARGIN`] (0.02 m: a tenth of the
    /// revolute default over the ranges of prismatic torsos and lifts, 0.3–0.4 m).
    pub prismatic_joint_limit_margin: f64,
    /// Low repulsion start points `q_L` per joint (rad or m), strictly inside the limits.
    pub joint_repulsion_low: Vec<f64>,
    /// High repulsion start points `q_H` per joint (rad or m), strictly inside the limits.
    pub joint_repulsion_high: Vec<f64>,
    /// Slope of the joint barrier outside the repulsion zones. The barrier cones are always
    /// present (so the problem structure never changes and the next position always stays
    /// strictly inside the limits); outside the zones their slope is this negligible value
    /// instead of 0, which keeps the epigraph variables bounded. Default 1e-9.
    pub barrier_inactive_lambda: f64,
    /// Slope `λ_b` of the heading barrier `B(γ) = −λ_b ln(180 − |γ|) + β_b` (eq. 6, γ in degrees). Default 1e-3.
    pub heading_lambda: f64,
    /// Shift `β_b` of the heading barrier (a constant). Default 0.
    pub heading_beta: f64,
    /// Below this goal distance from the base origin (m) the heading linearisation uses
    /// this distance instead (γ is ill-defined at 0). Default 0.1.
    pub heading_min_distance: f64,
    /// Lower joint velocity bounds (rad/s or m/s), ≤ 0. Default −URDF velocity limit.
    pub joint_velocity_min: Vec<f64>,
    /// Upper joint velocity bounds (rad/s or m/s), ≥ 0. Default +URDF velocity limit.
    pub joint_velocity_max: Vec<f64>,
    /// Lower base velocity bounds `[ḃx, ḃy (m/s), ḃθ (rad/s)]`. Default MBot `[−1.1, −1.1, −2.0]`.
    pub base_velocity_min: [f64; 3],
    /// Upper base velocity bounds. Default MBot `[1.1, 1.1, 2.0]`.
    pub base_velocity_max: [f64; 3],
    /// Acceleration limit of each arm joint (rad/s² or m/s², chain order): each tick adds
    /// `|q̇ − q̇_prev| ≤ a·Δt` (q̇_prev = the last command). `.inf` switches a joint's limit
    /// off. Default twice the joint's velocity bound per second (full speed in 0.5 s).
    pub joint_acceleration_limits: Vec<f64>,
    /// Acceleration limits of the base `[ax, ay (m/s²), aθ (rad/s²)]`, as for the joints.
    /// Default MBot's base controller `[2.5, 2.5, 1.0]`.
    pub base_acceleration_limits: [f64; 3],
    /// The end effector's Cartesian acceleration (m/s²) along the tracked motion: the
    /// position error tracked in one tick is also clamped to `(v_prev + a·Δt)·Δt`
    /// (`v_prev` the end-effector speed of the previous command: a ramp up) and to
    /// `√(2·a·‖e_p‖)·Δt` (braking into the goal), so the commanded Cartesian speed
    /// follows a trapezoid the joints' acceleration limits can follow, instead of a
    /// deadbeat step that jumps at the start and stops dead at the goal. `.inf` switches
    /// it off. Default 1.0: slower ramps keep the residual below the base's L1 threshold
    /// so long that a moving goal is followed late (the base joins in only at a large
    /// error); faster ones leave residuals the base takes up for reachable goals.
    pub max_linear_acceleration: f64,
    /// As `max_linear_acceleration`, for the orientation error (rad/s²). Default 1.5.
    pub max_angular_acceleration: f64,
    /// Singularity threshold `ε` on the smallest singular value `σ_min` of the arm's
    /// 6 × n geometric Jacobian (base frame, `[linear (m/rad); angular (1)]`): below it the
    /// damping grows smoothly, `ρ = damping + singularity_damping·(1 − (σ_min/ε)²)`.
    /// Default 0.04.
    pub singularity_threshold: f64,
    /// Extra damping `ρ₁` reached at `σ_min = 0` (unitless, as `damping`). Default 0.05.
    pub singularity_damping: f64,
    /// Room (rad for a revolute joint, m for a prismatic one) the joint-limit braking
    /// curve leaves before each position limit: a joint braking toward a limit comes to
    /// rest this far inside it, so that encoder noise and backlash, which can put the
    /// measured position that much nearer the limit from one tick to the next, do not
    /// make the hard position bound ask for more than the acceleration limit. Take the
    /// encoder's noise plus backlash (peak); the hard bound itself stays at the limit.
    /// Default 0.008 for every joint: MBot's Dynamixel MX joints, about 2σ of their
    /// 3 mrad encoder noise plus half their 5.8 mrad backlash — the smallest value with
    /// which no real-robot-like trial broke the acceleration limits over six seeds (0.005
    /// did on some); more takes reach from the joint limits' edges (0.012: arm-realistic
    /// 100 → 96 %). Per joint (chain order), at most 0.1.
    pub joint_braking_margin: Vec<f64>,
    /// Self-collision avoidance between the robot's own links (needs collision geometry
    /// in the URDF). Default true.
    pub self_collision: bool,
    /// `d_safe` (m): pairs of bodies may not get closer than this. Default 0.02.
    pub collision_safety_distance: f64,
    /// `d_detect` (m): pairs nearer than this get a damper row. Default 0.2.
    pub collision_detection_distance: f64,
    /// `ξ` (m/s): the approach speed allowed at `d_detect`, falling linearly to 0 at
    /// `d_safe`. `ξ·Δt ≤ d_detect − d_safe` (no overshoot in one tick). Default 0.4.
    pub collision_damper_gain: f64,
    /// Capacity of the damper rows per tick (the nearest pairs are kept). Default 16.
    pub collision_max_pairs: usize,
    /// Position error (m) below which the goal counts as reached. Default 0.01.
    pub position_tolerance: f64,
    /// Orientation error (rotation angle, rad) below which the goal counts as reached. Default 0.05.
    pub orientation_tolerance: f64,
    /// Time (s) a goal may take before the servo layer reports failure. Default 120.
    pub timeout: f64,
    /// The solver of the tick program. Default [`SolverKind::Dense`].
    pub solver: SolverKind,
    /// Iteration limit per solve (either solver). Default 50.
    pub solver_max_iter: u32,
    /// Clarabel time limit per tick (s). Default 0.02.
    pub solver_time_limit: f64,
    /// Clarabel gap and feasibility tolerances (`tol_gap_abs`, `tol_gap_rel`, `tol_feas`). Default 1e-7.
    pub solver_tolerance: f64,
    /// Clarabel data equilibration at set-up (its scaling is then reused by every
    /// data update). Default true.
    pub solver_equilibrate: bool,
    /// Reuse one Clarabel solver, updating its data each tick (true, default), or build a
    /// fresh solver every tick (false; for checks).
    pub solver_reuse: bool,
    /// Keep every joint-limit barrier cone in the program at all times (true: the
    /// structure never changes, inactive cones get `barrier_inactive_lambda`), or only the
    /// cones of joints inside a repulsion zone (false, default: a smaller program; the solver
    /// is rebuilt on the ticks where the set of joints in their zones changes; `solver: dense`
    /// always keeps every cone). Either way
    /// the velocity bounds keep the next position inside the limits.
    pub solver_fixed_structure: bool,
    /// URDF file (relative paths are resolved against the parameter file's folder).
    /// `None`: the caller provides the chain (ROS: `/robot_description`).
    pub urdf_file: Option<PathBuf>,
    /// The MoveIt-style `joint_limits.yaml` the joint velocity and acceleration defaults
    /// were read from (resolved like `urdf_file`), if any.
    pub joint_limits_file: Option<PathBuf>,
    /// Chain root link; goals are given in this frame. Default `base_link`.
    pub base_frame: String,
    /// Chain tip link (the end effector). Default `left_arm_virtual_endeffector`.
    pub ee_frame: String,
}

impl ControlParams {
    /// Default L1 weights of the base velocities `[ḃx, ḃy, ḃθ]`.
    pub const DEFAULT_BASE_WEIGHTS: [f64; 3] = [3e-4, 3e-4, 1e-3];
    /// Default L1 weights for a differential base (`ḃy` unused): turning is as cheap as
    /// driving, since a differential base must turn to correct sideways errors.
    pub const DIFFERENTIAL_BASE_WEIGHTS: [f64; 3] = [3e-4, 0.0, 3e-4];
    /// MBot's base velocity limits `[ḃx, ḃy (m/s), ḃθ (rad/s)]`.
    pub const MBOT_BASE_VELOCITY_LIMITS: [f64; 3] = [1.1, 1.1, 2.0];
    /// MBot's base acceleration limits `[ax, ay (m/s²), aθ (rad/s²)]` (its base controller's).
    pub const MBOT_BASE_ACCELERATION_LIMITS: [f64; 3] = [2.5, 2.5, 1.0];
    /// Default joint acceleration limit per unit of velocity bound (1/s): full speed in 0.5 s.
    pub const DEFAULT_ACCELERATION_PER_VELOCITY: f64 = 2.0;

    /// Default distance (m) of the repulsion start points from a prismatic joint's
    /// limits (see [`Self::prismatic_joint_limit_margin`]).
    pub const DEFAULT_PRISMATIC_LIMIT_MARGIN: f64 = 0.02;
    /// Default distance (rad) of the repulsion start points from a revolute joint's limits.
    pub const DEFAULT_LIMIT_MARGIN: f64 = 0.2;
    /// Default room (rad or m) the joint-limit braking curve leaves before each limit.
    pub const DEFAULT_BRAKING_MARGIN: f64 = 0.008;

    /// The defaults for `chain` (velocity bounds from the URDF, repulsion points a
    /// margin inside each limit) in `mode` with a `base` of that kind.
    pub fn default_for(chain: &Chain, mode: Mode, base: BaseKind) -> Self {
        Self::default_with_joint_limits(chain, mode, base, None)
    }

    /// [`Self::default_for`], with the joint velocity bounds and acceleration limits of a
    /// MoveIt-style `joint_limits.yaml`: a velocity limit there bounds the URDF's (the
    /// tighter wins), an acceleration limit there replaces the default of twice the
    /// velocity bound per second.
    pub fn default_with_joint_limits(
        chain: &Chain,
        mode: Mode,
        base: BaseKind,
        joint_limits: Option<&JointLimitsFile>,
    ) -> Self {
        let n = chain.dof();
        let limits = chain.position_limits();
        let file = |name: &str| joint_limits.map(|f| f.limits(name)).unwrap_or_default();
        let vel: Vec<f64> = chain
            .joints()
            .iter()
            .map(|j| {
                let urdf = j.velocity_limit().unwrap_or(DEFAULT_JOINT_VELOCITY_LIMIT);
                file(j.name()).velocity.map_or(urdf, |v| v.min(urdf))
            })
            .collect();
        let acceleration = chain
            .joints()
            .iter()
            .zip(&vel)
            .map(|(j, v)| {
                file(j.name())
                    .acceleration
                    .unwrap_or(Self::DEFAULT_ACCELERATION_PER_VELOCITY * v)
            })
            .collect();
        let l = Self::MBOT_BASE_VELOCITY_LIMITS;
        let mut p = Self {
            rate: 20.0,
            mode,
            base_kind: if base == BaseKind::None && mode == Mode::ArmBase {
                BaseKind::Omnidirectional
            } else {
                base
            },
            velocity_weights: vec![0.0; n],
            base_velocity_weights: if base == BaseKind::Differential {
                Self::DIFFERENTIAL_BASE_WEIGHTS
            } else {
                Self::DEFAULT_BASE_WEIGHTS
            },
            goal_axes: GoalAxes::ALL,
            position_error_weights: [1.0; 3],
            orientation_error_weights: [1.0; 3],
            orientation_error: OrientationErrorKind::Log,
            max_linear_speed: 0.3,
            max_angular_speed: 0.8,
            damping: 1e-3,
            posture_weight: 1e-4,
            posture_mode: PostureMode::Ik,
            ik_posture_weight: 1.0,
            twist_tracking_weight: 100.0,
            ik_replan_distance: 0.05,
            ik_replan_angle: 0.1,
            ik_stall_time: 1.0,
            ik_limit_margin: 0.01,
            ik_move_base: true,
            ik_look_ahead: true,
            ik_partial_gain: 0.5,
            posture: limits.iter().map(PositionLimits::middle_or_zero).collect(),
            joint_limit_lambda: 1e-4,
            joint_limit_beta: 0.0,
            joint_limit_barrier_smooth: true,
            joint_limit_margin: Self::DEFAULT_LIMIT_MARGIN,
            prismatic_joint_limit_margin: Self::DEFAULT_PRISMATIC_LIMIT_MARGIN,
            joint_repulsion_low: Vec::new(),
            joint_repulsion_high: Vec::new(),
            barrier_inactive_lambda: 1e-9,
            heading_lambda: 1e-3,
            heading_beta: 0.0,
            heading_min_distance: 0.1,
            joint_velocity_min: vel.iter().map(|v| -v).collect(),
            joint_velocity_max: vel.clone(),
            base_velocity_min: [-l[0], -l[1], -l[2]],
            base_velocity_max: l,
            joint_acceleration_limits: acceleration,
            base_acceleration_limits: Self::MBOT_BASE_ACCELERATION_LIMITS,
            max_linear_acceleration: 1.0,
            max_angular_acceleration: 1.5,
            singularity_threshold: 0.04,
            singularity_damping: 0.05,
            joint_braking_margin: vec![Self::DEFAULT_BRAKING_MARGIN; n],
            self_collision: true,
            collision_safety_distance: 0.02,
            collision_detection_distance: 0.2,
            collision_damper_gain: 0.4,
            collision_max_pairs: 16,
            position_tolerance: 0.01,
            orientation_tolerance: 0.05,
            timeout: 120.0,
            solver: SolverKind::default(),
            solver_max_iter: 50,
            solver_time_limit: 0.02,
            solver_tolerance: 1e-7,
            solver_equilibrate: true,
            solver_reuse: true,
            solver_fixed_structure: false,
            urdf_file: None,
            joint_limits_file: joint_limits.map(|f| f.path().to_path_buf()),
            base_frame: chain.root().to_owned(),
            ee_frame: chain.tip().to_owned(),
        };
        let margins = p.joint_limit_margins(chain);
        p.set_joint_limit_margins(chain, &margins);
        p
    }

    /// The tick period `Δt = 1/rate` (s).
    pub fn dt(&self) -> f64 {
        1.0 / self.rate
    }

    /// The weights of the six pose-error components `[x, y, z, rx, ry, rz]`
    /// (`position_error_weights` then `orientation_error_weights`).
    pub fn pose_error_weights(&self) -> [f64; 6] {
        let [px, py, pz] = self.position_error_weights;
        let [ox, oy, oz] = self.orientation_error_weights;
        [px, py, pz, ox, oy, oz]
    }

    /// The number of base velocity variables the optimisation has (0 in arm mode).
    pub fn base_dof(&self) -> usize {
        match self.mode {
            Mode::Arm => 0,
            Mode::ArmBase => self.base_kind.dof(),
        }
    }

    /// The repulsion margin of each joint by its type: `joint_limit_margin` (rad) for
    /// revolute and continuous joints, `prismatic_joint_limit_margin` (m) for prismatic
    /// ones.
    pub fn joint_limit_margins(&self, chain: &Chain) -> Vec<f64> {
        chain
            .joints()
            .iter()
            .map(|j| {
                if j.kind().is_rotational() {
                    self.joint_limit_margin
                } else {
                    self.prismatic_joint_limit_margin
                }
            })
            .collect()
    }

    /// Sets the revolute joints' `joint_limit_margin` (rad) and recomputes
    /// `joint_repulsion_low/high` from the margins by joint type and the chain's limits.
    pub fn set_joint_limit_margin(&mut self, chain: &Chain, margin: f64) {
        self.joint_limit_margin = margin;
        let margins = self.joint_limit_margins(chain);
        self.set_joint_limit_margins(chain, &margins);
    }

    /// Recomputes `joint_repulsion_low/high` from one margin per joint (rad or m, chain
    /// order): `q_min + margin` and `q_max − margin`, both at the middle of the range
    /// when the margin is half of it or more ([`margin_warnings`] says so).
    pub fn set_joint_limit_margins(&mut self, chain: &Chain, margins: &[f64]) {
        let limits = chain.position_limits();
        self.joint_repulsion_low = limits
            .iter()
            .zip(margins)
            .map(|(l, m)| repulsion_low(l.lower, l.upper, *m))
            .collect();
        self.joint_repulsion_high = limits
            .iter()
            .zip(margins)
            .map(|(l, m)| repulsion_high(l.lower, l.upper, *m))
            .collect();
    }

    /// Whether the program moves the base along base axis `k` (0 = x, 1 = y, 2 = θ).
    pub fn moves_base_axis(&self, k: usize) -> bool {
        match (self.mode, self.base_kind) {
            (Mode::Arm, _) | (_, BaseKind::None) => false,
            (Mode::ArmBase, BaseKind::Omnidirectional) => k < 3,
            (Mode::ArmBase, BaseKind::Differential) => k == 0 || k == 2,
        }
    }

    /// Checks the base these parameters drive against the robot config's `base`
    /// (`robot_config` names its file): in `arm_base` mode `base_kind` must be the
    /// robot's (a differential base commanded as an omnidirectional one is asked to
    /// strafe and does not move), and the robot must have a mobile base.
    ///
    /// # Errors
    /// [`ControlError::RobotConfigConflict`] naming `base_kind` or `mode`.
    pub fn check_robot_base(
        &self,
        robot_base: BaseKind,
        robot_config: &std::path::Path,
    ) -> Result<(), ControlError> {
        if self.mode != Mode::ArmBase || self.base_kind == robot_base {
            return Ok(());
        }
        let conflict = |name: &str, reason: String| ControlError::RobotConfigConflict {
            name: name.to_owned(),
            robot_config: robot_config.to_path_buf(),
            reason,
        };
        if robot_base == BaseKind::None {
            return Err(conflict(
                "mode",
                "mode arm_base drives a mobile base, but the robot config says base: none \
                 (use mode: arm)"
                    .to_owned(),
            ));
        }
        Err(conflict(
            "base_kind",
            format!(
                "base_kind is {}, but the robot config says base: {} (set base_kind: {})",
                self.base_kind.as_str(),
                robot_base.as_str(),
                robot_base.as_str()
            ),
        ))
    }

    /// Checks every parameter against its rule and the chain's size and limits; the
    /// first problem [`Self::problems`] finds.
    pub fn validate(&self, chain: &Chain) -> Result<(), ControlError> {
        match self.problems(chain).into_iter().next() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    /// Every parameter that breaks its rule (or does not fit the chain's size and
    /// limits), in the order of the fields: all of them, not only the first.
    pub fn problems(&self, chain: &Chain) -> Vec<ControlError> {
        let mut c = Checks::default();
        let n = chain.dof();
        c.add(positive("rate", self.rate));
        if self.rate.is_finite() && !(MIN_RATE..=MAX_RATE).contains(&self.rate) {
            c.push(ControlError::invalid(
                "rate",
                format!("{} Hz is outside [{MIN_RATE}, {MAX_RATE}] Hz", self.rate),
            ));
        }
        if self.mode == Mode::ArmBase && self.base_kind == BaseKind::None {
            c.push(ControlError::invalid(
                "base_kind",
                "mode arm_base needs a mobile base (omnidirectional or differential)",
            ));
        }
        if c.add(length(
            "velocity_weights",
            self.velocity_weights.len(),
            n,
            "one per arm joint",
        )) {
            for (joint, &w) in chain.joints().iter().zip(&self.velocity_weights) {
                c.add(non_negative(
                    &format!("velocity_weights ({})", joint.name()),
                    w,
                ));
            }
        }
        for (k, &w) in self.base_velocity_weights.iter().enumerate() {
            c.add(non_negative(
                &format!("base_velocity_weights[{k}] ({})", BASE_AXES[k]),
                w,
            ));
        }
        for (i, &w) in self.position_error_weights.iter().enumerate() {
            c.add(non_negative(&format!("position_error_weights[{i}]"), w));
        }
        for (i, &w) in self.orientation_error_weights.iter().enumerate() {
            c.add(non_negative(&format!("orientation_error_weights[{i}]"), w));
        }
        c.add(positive("max_linear_speed", self.max_linear_speed));
        c.add(positive("max_angular_speed", self.max_angular_speed));
        c.add(non_negative("damping", self.damping));
        c.add(non_negative("posture_weight", self.posture_weight));
        c.add(non_negative("ik_posture_weight", self.ik_posture_weight));
        if !(self.twist_tracking_weight.is_finite() && self.twist_tracking_weight > 0.0) {
            c.push(ControlError::invalid(
                "twist_tracking_weight",
                format!("{} must be a finite number > 0", self.twist_tracking_weight),
            ));
        }
        c.add(positive("ik_replan_distance", self.ik_replan_distance));
        c.add(positive("ik_replan_angle", self.ik_replan_angle));
        c.add(positive("ik_stall_time", self.ik_stall_time));
        c.add(non_negative("ik_limit_margin", self.ik_limit_margin));
        if !(0.0..1.0).contains(&self.ik_partial_gain) {
            c.push(ControlError::invalid(
                "ik_partial_gain",
                format!("{} must be in [0, 1)", self.ik_partial_gain),
            ));
        }
        if c.add(length(
            "posture",
            self.posture.len(),
            n,
            "one per arm joint",
        )) {
            for (joint, &q) in chain.joints().iter().zip(&self.posture) {
                c.add(finite(&format!("posture ({})", joint.name()), q));
            }
        }
        c.add(non_negative("joint_limit_lambda", self.joint_limit_lambda));
        c.add(finite("joint_limit_beta", self.joint_limit_beta));
        c.add(non_negative("joint_limit_margin", self.joint_limit_margin));
        c.add(non_negative(
            "prismatic_joint_limit_margin",
            self.prismatic_joint_limit_margin,
        ));
        c.add(positive(
            "barrier_inactive_lambda",
            self.barrier_inactive_lambda,
        ));
        c.add(non_negative("heading_lambda", self.heading_lambda));
        c.add(finite("heading_beta", self.heading_beta));
        c.add(positive("heading_min_distance", self.heading_min_distance));
        let per_joint = [
            ("joint_repulsion_low", self.joint_repulsion_low.len()),
            ("joint_repulsion_high", self.joint_repulsion_high.len()),
            ("joint_velocity_min", self.joint_velocity_min.len()),
            ("joint_velocity_max", self.joint_velocity_max.len()),
            (
                "joint_acceleration_limits",
                self.joint_acceleration_limits.len(),
            ),
            ("joint_braking_margin", self.joint_braking_margin.len()),
        ];
        let mut sizes_ok = true;
        for (name, len) in per_joint {
            sizes_ok &= c.add(length(name, len, n, "one per arm joint"));
        }
        if sizes_ok {
            self.check_joints(chain, &mut c);
        }
        for (k, axis) in BASE_AXES.iter().enumerate() {
            let (lo, hi) = (self.base_velocity_min[k], self.base_velocity_max[k]);
            let name = format!("base_velocity_min/max[{k}] ({axis})");
            if !self.moves_base_axis(k) {
                // Unused (arm mode, a differential base's y): any finite pair.
                c.add(finite(&name, lo));
                c.add(finite(&name, hi));
            } else if lo == 0.0 && hi == 0.0 {
                c.push(ControlError::invalid(
                    &name,
                    format!(
                        "mode arm_base moves the base along {axis}, but the bounds [0, 0] leave it \
                         no velocity (mode: arm keeps the base still)"
                    ),
                ));
            } else {
                c.add(bounds(&name, lo, hi));
            }
        }
        for (k, axis) in BASE_AXES.iter().enumerate() {
            c.add(positive_or_inf(
                &format!("base_acceleration_limits[{k}] ({axis})"),
                self.base_acceleration_limits[k],
            ));
        }
        c.add(positive_or_inf(
            "max_linear_acceleration",
            self.max_linear_acceleration,
        ));
        c.add(positive_or_inf(
            "max_angular_acceleration",
            self.max_angular_acceleration,
        ));
        c.add(non_negative(
            "singularity_threshold",
            self.singularity_threshold,
        ));
        c.add(non_negative(
            "singularity_damping",
            self.singularity_damping,
        ));
        c.add(non_negative(
            "collision_safety_distance",
            self.collision_safety_distance,
        ));
        c.add(positive(
            "collision_detection_distance",
            self.collision_detection_distance,
        ));
        c.add(positive(
            "collision_damper_gain",
            self.collision_damper_gain,
        ));
        let span = self.collision_detection_distance - self.collision_safety_distance;
        if span <= 0.0 {
            c.push(ControlError::invalid(
                "collision_detection_distance",
                format!(
                    "{} must be larger than collision_safety_distance {}",
                    self.collision_detection_distance, self.collision_safety_distance
                ),
            ));
        } else if self.collision_damper_gain * self.dt() > span {
            c.push(ControlError::invalid(
                "collision_damper_gain",
                format!(
                    "{} m/s × Δt = {} m exceeds collision_detection_distance − collision_safety_distance = {span} m (a pair could pass d_safe in one tick)",
                    self.collision_damper_gain,
                    self.collision_damper_gain * self.dt()
                ),
            ));
        }
        if self.collision_max_pairs > 256 {
            c.push(ControlError::invalid(
                "collision_max_pairs",
                format!(
                    "{} is more than 256 rows per tick",
                    self.collision_max_pairs
                ),
            ));
        }
        c.add(positive("position_tolerance", self.position_tolerance));
        c.add(positive(
            "orientation_tolerance",
            self.orientation_tolerance,
        ));
        c.add(positive("timeout", self.timeout));
        if self.solver_max_iter == 0 {
            c.push(ControlError::invalid(
                "solver_max_iter",
                "must be at least 1",
            ));
        }
        c.add(positive("solver_time_limit", self.solver_time_limit));
        if c.add(positive("solver_tolerance", self.solver_tolerance))
            && self.solver_tolerance >= 1e-2
        {
            c.push(ControlError::invalid(
                "solver_tolerance",
                format!("{} is too loose (< 1e-2)", self.solver_tolerance),
            ));
        }
        c.0
    }

    /// The per-joint checks (every per-joint list has one entry per joint).
    fn check_joints(&self, chain: &Chain, c: &mut Checks) {
        for (i, (joint, lim)) in chain
            .joints()
            .iter()
            .zip(chain.position_limits())
            .enumerate()
        {
            let (lo, hi) = (self.joint_repulsion_low[i], self.joint_repulsion_high[i]);
            let name = joint.name();
            let unit = joint.kind().position_unit();
            c.add(finite_or_inf(
                &format!("joint_repulsion_low[{i}] ({name})"),
                lo,
            ));
            c.add(finite_or_inf(
                &format!("joint_repulsion_high[{i}] ({name})"),
                hi,
            ));
            if lim.lower.is_finite() && lim.upper.is_finite() {
                if lim.upper - lim.lower <= 2.0 * super::problem::LIMIT_CLEARANCE {
                    c.push(ControlError::invalid(
                        &format!("joint '{name}'"),
                        format!(
                            "position limits [{}, {}] {unit} leave no room to move",
                            lim.lower, lim.upper
                        ),
                    ));
                } else {
                    for (key, v) in [("joint_repulsion_low", lo), ("joint_repulsion_high", hi)] {
                        if !(v > lim.lower && v < lim.upper) {
                            c.push(ControlError::invalid(
                                &format!("{key}[{i}] ({name})"),
                                format!(
                                    "{v} {unit} is not strictly inside the limits [{}, {}]",
                                    lim.lower, lim.upper
                                ),
                            ));
                        }
                    }
                    if lo > hi {
                        c.push(ControlError::invalid(
                            &format!("joint_repulsion_low[{i}] ({name})"),
                            format!("low repulsion point {lo} is above the high one {hi}"),
                        ));
                    }
                }
            }
            c.add(bounds(
                &format!("joint_velocity_min/max[{i}] ({name})"),
                self.joint_velocity_min[i],
                self.joint_velocity_max[i],
            ));
            c.add(positive_or_inf(
                &format!("joint_acceleration_limits[{i}] ({name})"),
                self.joint_acceleration_limits[i],
            ));
            let m = self.joint_braking_margin[i];
            let key = format!("joint_braking_margin[{i}] ({name})");
            if c.add(non_negative(&key, m)) && m > 0.1 {
                c.push(ControlError::invalid(
                    &key,
                    format!(
                        "{m} {unit} is more than 0.1: it is room for the encoder noise and backlash, not a limit of its own"
                    ),
                ));
            }
        }
    }
}

/// The base axes' names, `[ḃx, ḃy, ḃθ]` order.
const BASE_AXES: [&str; 3] = ["x", "y", "theta"];

/// Collects the problems of [`ControlParams::problems`].
#[derive(Default)]
struct Checks(Vec<ControlError>);

impl Checks {
    /// Keeps `r`'s error; whether it was `Ok`.
    fn add(&mut self, r: Result<(), ControlError>) -> bool {
        match r {
            Ok(()) => true,
            Err(e) => {
                self.0.push(e);
                false
            }
        }
    }

    fn push(&mut self, e: ControlError) {
        self.0.push(e);
    }
}

/// Warnings about margins that leave a joint little room (`keys[i]`: the parameter
/// each joint's margin came from): a margin of half the joint's range or more puts both
/// repulsion points at the middle (the barrier acts over the whole range), one of a
/// quarter or more leaves less than half the range free of it.
/// Each warning comes with its joint's chain index.
pub(crate) fn margin_warnings(
    chain: &Chain,
    margins: &[f64],
    keys: &[&str],
) -> Vec<(usize, ParamWarning)> {
    let mut out = Vec::new();
    for (i, ((joint, m), key)) in chain.joints().iter().zip(margins).zip(keys).enumerate() {
        let Some(l) = joint.position_limits() else {
            continue;
        };
        let range = l.upper - l.lower;
        if !(range > 0.0 && range.is_finite() && m.is_finite()) {
            continue;
        }
        let unit = joint.kind().position_unit();
        let what = if joint.kind() == JointKind::Prismatic {
            "prismatic"
        } else {
            "revolute"
        };
        let message = if 2.0 * m >= range {
            format!(
                "{m} {unit} is half or more of {what} joint '{}''s range [{}, {}] ({range:.4} {unit}): \
                 both repulsion zones start at its middle, the barrier pushes it toward the \
                 middle everywhere (give this joint a smaller margin, by name)",
                joint.name(),
                l.lower,
                l.upper
            )
        } else if 4.0 * m > range {
            format!(
                "{m} {unit} leaves only {:.4} {unit} of {what} joint '{}''s range [{}, {}] \
                 ({range:.4} {unit}) outside the repulsion zones (give this joint a smaller \
                 margin, by name)",
                range - 2.0 * m,
                joint.name(),
                l.lower,
                l.upper
            )
        } else {
            continue;
        };
        out.push((
            i,
            ParamWarning {
                parameter: (*key).to_owned(),
                message,
            },
        ));
    }
    out
}

fn repulsion_low(lower: f64, upper: f64, margin: f64) -> f64 {
    if lower.is_finite() && upper.is_finite() {
        (lower + margin).min(0.5 * (lower + upper))
    } else {
        f64::NEG_INFINITY
    }
}

fn repulsion_high(lower: f64, upper: f64, margin: f64) -> f64 {
    if lower.is_finite() && upper.is_finite() {
        (upper - margin).max(0.5 * (lower + upper))
    } else {
        f64::INFINITY
    }
}

fn finite(name: &str, v: f64) -> Result<(), ControlError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(ControlError::invalid(
            name,
            format!("{v} is not a finite number"),
        ))
    }
}

fn finite_or_inf(name: &str, v: f64) -> Result<(), ControlError> {
    if v.is_nan() {
        Err(ControlError::invalid(name, "NaN"))
    } else {
        Ok(())
    }
}

/// `> 0`, `+∞` allowed (a limit switched off).
fn positive_or_inf(name: &str, v: f64) -> Result<(), ControlError> {
    if v == f64::INFINITY {
        return Ok(());
    }
    positive(name, v)
}

/// Lowest control `rate` (Hz) accepted: a tick period of 10 s.
pub const MIN_RATE: f64 = 0.1;
/// Highest control `rate` (Hz) accepted: a tick period of 0.1 ms.
pub const MAX_RATE: f64 = 10_000.0;

fn positive(name: &str, v: f64) -> Result<(), ControlError> {
    finite(name, v)?;
    if v > 0.0 {
        Ok(())
    } else {
        Err(ControlError::invalid(name, format!("{v} must be > 0")))
    }
}

fn non_negative(name: &str, v: f64) -> Result<(), ControlError> {
    finite(name, v)?;
    if v >= 0.0 {
        Ok(())
    } else {
        Err(ControlError::invalid(name, format!("{v} must be ≥ 0")))
    }
}

fn length(name: &str, given: usize, required: usize, what: &str) -> Result<(), ControlError> {
    if given == required {
        Ok(())
    } else {
        Err(ControlError::WrongLength {
            name: name.to_owned(),
            given,
            required,
            what: what.to_owned(),
        })
    }
}

fn bounds(name: &str, lo: f64, hi: f64) -> Result<(), ControlError> {
    finite(name, lo)?;
    finite(name, hi)?;
    if lo > hi {
        return Err(ControlError::invalid(
            name,
            format!("lower bound {lo} > upper bound {hi}"),
        ));
    }
    if !(lo < 0.0 && hi > 0.0) {
        return Err(ControlError::invalid(
            name,
            format!(
                "bounds [{lo}, {hi}] must contain 0 strictly inside (zero velocity is the safe command)"
            ),
        ));
    }
    Ok(())
}
