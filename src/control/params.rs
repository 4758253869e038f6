//! The controller's parameters: one struct, documented defaults and units, validation.
//!
//! Field names are the flat ROS parameter / YAML keys (see [`super::param_file`]).

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use super::ControlError;
use crate::model::{BaseKind, Chain, PositionLimits};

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
/// Per-variable lists are in the order `v = [q̇₁..q̇ₙ (chain order), ḃx, ḃy, ḃθ]`;
/// the base entries are ignored in [`Mode::Arm`], and `ḃy`'s with a differential base.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ControlParams {
    /// Control rate (Hz); the tick period is `Δt = 1/rate`. Default 20; allowed
    /// [`MIN_RATE`, `MAX_RATE`] = [0.1, 10 000] Hz (a tick period from 0.1 ms to 10 s).
    pub rate: f64,
    /// Arm only or arm + base. Default [`Mode::ArmBase`].
    pub mode: Mode,
    /// The mobile base's kinematics (used in [`Mode::ArmBase`]). Default omnidirectional.
    pub base_kind: BaseKind,
    /// L1 weights `wᵢ` of `W(v) = Σ wᵢ|vᵢ|` (eq. 8), n + 3 entries (arm joints per rad/s,
    /// base ḃx, ḃy per m/s, ḃθ per rad/s). Default 0 for the arm joints and
    /// [`ControlParams::DEFAULT_BASE_WEIGHTS`] (omnidirectional) or
    /// [`ControlParams::DIFFERENTIAL_BASE_WEIGHTS`] for the base: the base moves only when
    /// the residual the arm leaves is larger than about `w/(2Δt)` (see the module docs).
    pub velocity_weights: Vec<f64>,
    /// Weights of the squared position error components x, y, z (base frame). Default 1.
    pub position_error_weights: [f64; 3],
    /// Weights of the squared orientation error components about x, y, z (base frame). Default 1.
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
    /// The posture configuration (rad or m per joint). Default: the middle of each joint's range.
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
    /// Distance of the repulsion start points from the limits (rad or m):
    /// `q_L = q_min + margin`, `q_H = q_max − margin` unless given explicitly. Default 0.2.
    pub joint_limit_margin: f64,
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
    /// Default 0.008: MBot's Dynamixel MX joints, about 2σ of their 3 mrad encoder noise
    /// plus half their 5.8 mrad backlash — the smallest value with which no
    /// real-robot-like trial broke the acceleration limits over six seeds (0.005 did on
    /// some); more takes reach from the joint limits' edges (0.012: arm-realistic 100 →
    /// 96 %).
    pub joint_braking_margin: f64,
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

    /// The defaults for `chain` (velocity bounds from the URDF, repulsion points a
    /// margin inside each limit) in `mode` with a `base` of that kind.
    pub fn default_for(chain: &Chain, mode: Mode, base: BaseKind) -> Self {
        let n = chain.dof();
        let margin = 0.2;
        let limits = chain.position_limits();
        let vel: Vec<f64> = chain
            .joints()
            .iter()
            .map(|j| j.velocity_limit().unwrap_or(DEFAULT_JOINT_VELOCITY_LIMIT))
            .collect();
        let mut velocity_weights = vec![0.0; n];
        velocity_weights.extend(if base == BaseKind::Differential {
            Self::DIFFERENTIAL_BASE_WEIGHTS
        } else {
            Self::DEFAULT_BASE_WEIGHTS
        });
        let l = Self::MBOT_BASE_VELOCITY_LIMITS;
        Self {
            rate: 20.0,
            mode,
            base_kind: if base == BaseKind::None && mode == Mode::ArmBase {
                BaseKind::Omnidirectional
            } else {
                base
            },
            velocity_weights,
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
            joint_limit_margin: margin,
            joint_repulsion_low: limits
                .iter()
                .map(|l| repulsion_low(l.lower, l.upper, margin))
                .collect(),
            joint_repulsion_high: limits
                .iter()
                .map(|l| repulsion_high(l.lower, l.upper, margin))
                .collect(),
            barrier_inactive_lambda: 1e-9,
            heading_lambda: 1e-3,
            heading_beta: 0.0,
            heading_min_distance: 0.1,
            joint_velocity_min: vel.iter().map(|v| -v).collect(),
            joint_velocity_max: vel.clone(),
            base_velocity_min: [-l[0], -l[1], -l[2]],
            base_velocity_max: l,
            joint_acceleration_limits: vel
                .iter()
                .map(|v| Self::DEFAULT_ACCELERATION_PER_VELOCITY * v)
                .collect(),
            base_acceleration_limits: Self::MBOT_BASE_ACCELERATION_LIMITS,
            max_linear_acceleration: 1.0,
            max_angular_acceleration: 1.5,
            singularity_threshold: 0.04,
            singularity_damping: 0.05,
            joint_braking_margin: 0.008,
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
            base_frame: chain.root().to_owned(),
            ee_frame: chain.tip().to_owned(),
        }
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

    /// Recomputes `joint_repulsion_low/high` from `joint_limit_margin` and the chain's limits.
    pub fn set_joint_limit_margin(&mut self, chain: &Chain, margin: f64) {
        self.joint_limit_margin = margin;
        let limits = chain.position_limits();
        self.joint_repulsion_low = limits
            .iter()
            .map(|l| repulsion_low(l.lower, l.upper, margin))
            .collect();
        self.joint_repulsion_high = limits
            .iter()
            .map(|l| repulsion_high(l.lower, l.upper, margin))
            .collect();
    }

    /// Checks every parameter against its rule and the chain's size and limits.
    pub fn validate(&self, chain: &Chain) -> Result<(), ControlError> {
        let n = chain.dof();
        positive("rate", self.rate)?;
        if !(MIN_RATE..=MAX_RATE).contains(&self.rate) {
            return Err(ControlError::invalid(
                "rate",
                format!("{} Hz is outside [{MIN_RATE}, {MAX_RATE}] Hz", self.rate),
            ));
        }
        if self.mode == Mode::ArmBase && self.base_kind == BaseKind::None {
            return Err(ControlError::invalid(
                "base_kind",
                "mode arm_base needs a mobile base (omnidirectional or differential)",
            ));
        }
        length(
            "velocity_weights",
            self.velocity_weights.len(),
            n + 3,
            "one per arm joint, then ḃx, ḃy, ḃθ",
        )?;
        for (i, &w) in self.velocity_weights.iter().enumerate() {
            non_negative(&format!("velocity_weights[{i}]"), w)?;
        }
        for (i, &w) in self.position_error_weights.iter().enumerate() {
            non_negative(&format!("position_error_weights[{i}]"), w)?;
        }
        for (i, &w) in self.orientation_error_weights.iter().enumerate() {
            non_negative(&format!("orientation_error_weights[{i}]"), w)?;
        }
        positive("max_linear_speed", self.max_linear_speed)?;
        positive("max_angular_speed", self.max_angular_speed)?;
        non_negative("damping", self.damping)?;
        non_negative("posture_weight", self.posture_weight)?;
        non_negative("ik_posture_weight", self.ik_posture_weight)?;
        if !(self.twist_tracking_weight.is_finite() && self.twist_tracking_weight > 0.0) {
            return Err(ControlError::invalid(
                "twist_tracking_weight",
                format!("{} must be a finite number > 0", self.twist_tracking_weight),
            ));
        }
        positive("ik_replan_distance", self.ik_replan_distance)?;
        positive("ik_replan_angle", self.ik_replan_angle)?;
        positive("ik_stall_time", self.ik_stall_time)?;
        non_negative("ik_limit_margin", self.ik_limit_margin)?;
        if !(0.0..1.0).contains(&self.ik_partial_gain) {
            return Err(ControlError::invalid(
                "ik_partial_gain",
                format!("{} must be in [0, 1)", self.ik_partial_gain),
            ));
        }
        length("posture", self.posture.len(), n, "one per arm joint")?;
        for (i, &q) in self.posture.iter().enumerate() {
            finite(&format!("posture[{i}]"), q)?;
        }
        non_negative("joint_limit_lambda", self.joint_limit_lambda)?;
        finite("joint_limit_beta", self.joint_limit_beta)?;
        non_negative("joint_limit_margin", self.joint_limit_margin)?;
        positive("barrier_inactive_lambda", self.barrier_inactive_lambda)?;
        non_negative("heading_lambda", self.heading_lambda)?;
        finite("heading_beta", self.heading_beta)?;
        positive("heading_min_distance", self.heading_min_distance)?;
        length(
            "joint_repulsion_low",
            self.joint_repulsion_low.len(),
            n,
            "one per arm joint",
        )?;
        length(
            "joint_repulsion_high",
            self.joint_repulsion_high.len(),
            n,
            "one per arm joint",
        )?;
        length(
            "joint_velocity_min",
            self.joint_velocity_min.len(),
            n,
            "one per arm joint",
        )?;
        length(
            "joint_velocity_max",
            self.joint_velocity_max.len(),
            n,
            "one per arm joint",
        )?;
        for (i, (joint, lim)) in chain
            .joints()
            .iter()
            .zip(chain.position_limits())
            .enumerate()
        {
            let (lo, hi) = (self.joint_repulsion_low[i], self.joint_repulsion_high[i]);
            let name = joint.name();
            finite_or_inf(&format!("joint_repulsion_low[{i}] ({name})"), lo)?;
            finite_or_inf(&format!("joint_repulsion_high[{i}] ({name})"), hi)?;
            if lim.lower.is_finite() && lim.upper.is_finite() {
                if lim.upper - lim.lower <= 2.0 * super::problem::LIMIT_CLEARANCE {
                    return Err(ControlError::invalid(
                        &format!("joint '{name}'"),
                        format!(
                            "position limits [{}, {}] leave no room to move",
                            lim.lower, lim.upper
                        ),
                    ));
                }
                if !(lo > lim.lower && lo < lim.upper) {
                    return Err(ControlError::invalid(
                        &format!("joint_repulsion_low[{i}] ({name})"),
                        format!(
                            "{lo} is not strictly inside the limits [{}, {}]",
                            lim.lower, lim.upper
                        ),
                    ));
                }
                if !(hi > lim.lower && hi < lim.upper) {
                    return Err(ControlError::invalid(
                        &format!("joint_repulsion_high[{i}] ({name})"),
                        format!(
                            "{hi} is not strictly inside the limits [{}, {}]",
                            lim.lower, lim.upper
                        ),
                    ));
                }
                if lo > hi {
                    return Err(ControlError::invalid(
                        &format!("joint_repulsion_low[{i}] ({name})"),
                        format!("low repulsion point {lo} is above the high one {hi}"),
                    ));
                }
            }
            bounds(
                &format!("joint_velocity_min/max[{i}] ({name})"),
                self.joint_velocity_min[i],
                self.joint_velocity_max[i],
            )?;
        }
        for (k, axis) in ["x", "y", "theta"].iter().enumerate() {
            bounds(
                &format!("base_velocity_min/max[{k}] ({axis})"),
                self.base_velocity_min[k],
                self.base_velocity_max[k],
            )?;
        }
        length(
            "joint_acceleration_limits",
            self.joint_acceleration_limits.len(),
            n,
            "one per arm joint (rad/s²)",
        )?;
        for (i, (joint, &a)) in chain
            .joints()
            .iter()
            .zip(&self.joint_acceleration_limits)
            .enumerate()
        {
            positive_or_inf(
                &format!("joint_acceleration_limits[{i}] ({})", joint.name()),
                a,
            )?;
        }
        for (k, axis) in ["x", "y", "theta"].iter().enumerate() {
            positive_or_inf(
                &format!("base_acceleration_limits[{k}] ({axis})"),
                self.base_acceleration_limits[k],
            )?;
        }
        positive_or_inf("max_linear_acceleration", self.max_linear_acceleration)?;
        positive_or_inf("max_angular_acceleration", self.max_angular_acceleration)?;
        non_negative("singularity_threshold", self.singularity_threshold)?;
        non_negative("singularity_damping", self.singularity_damping)?;
        non_negative("joint_braking_margin", self.joint_braking_margin)?;
        if self.joint_braking_margin > 0.1 {
            return Err(ControlError::invalid(
                "joint_braking_margin",
                format!(
                    "{} is more than 0.1 (rad or m): it is room for the encoder noise and backlash, not a limit of its own",
                    self.joint_braking_margin
                ),
            ));
        }
        non_negative("collision_safety_distance", self.collision_safety_distance)?;
        positive(
            "collision_detection_distance",
            self.collision_detection_distance,
        )?;
        positive("collision_damper_gain", self.collision_damper_gain)?;
        let span = self.collision_detection_distance - self.collision_safety_distance;
        if span <= 0.0 {
            return Err(ControlError::invalid(
                "collision_detection_distance",
                format!(
                    "{} must be larger than collision_safety_distance {}",
                    self.collision_detection_distance, self.collision_safety_distance
                ),
            ));
        }
        if self.collision_damper_gain * self.dt() > span {
            return Err(ControlError::invalid(
                "collision_damper_gain",
                format!(
                    "{} m/s × Δt = {} m exceeds collision_detection_distance − collision_safety_distance = {span} m (a pair could pass d_safe in one tick)",
                    self.collision_damper_gain,
                    self.collision_damper_gain * self.dt()
                ),
            ));
        }
        if self.collision_max_pairs > 256 {
            return Err(ControlError::invalid(
                "collision_max_pairs",
                format!(
                    "{} is more than 256 rows per tick",
                    self.collision_max_pairs
                ),
            ));
        }
        positive("position_tolerance", self.position_tolerance)?;
        positive("orientation_tolerance", self.orientation_tolerance)?;
        positive("timeout", self.timeout)?;
        if self.solver_max_iter == 0 {
            return Err(ControlError::invalid(
                "solver_max_iter",
                "must be at least 1",
            ));
        }
        positive("solver_time_limit", self.solver_time_limit)?;
        positive("solver_tolerance", self.solver_tolerance)?;
        if self.solver_tolerance >= 1e-2 {
            return Err(ControlError::invalid(
                "solver_tolerance",
                format!("{} is too loose (< 1e-2)", self.solver_tolerance),
            ));
        }
        Ok(())
    }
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
