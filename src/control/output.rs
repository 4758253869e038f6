//! What one control tick returns: the command, its status and diagnostics.

use std::time::Duration;

use serde::Serialize;

use crate::kinematics::PairKind;

/// Which input of a tick was bad.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TickInput {
    /// The joint positions `q`.
    JointPositions,
    /// The goal pose.
    Goal,
    /// The externally measured end-effector pose.
    EndEffector,
    /// The commanded end-effector twist.
    Twist,
}

/// The outcome of a tick. Anything but [`TickStatus::Solved`],
/// [`TickStatus::AlmostSolved`] and [`TickStatus::SolvedWithoutBarriers`] comes with a
/// zero command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum TickStatus {
    /// No tick has run yet.
    #[default]
    NotRun,
    /// Clarabel solved the program to the set tolerances.
    Solved,
    /// Clarabel returned a solution of reduced accuracy; it is used (clamped to the bounds).
    AlmostSolved,
    /// The full program failed numerically (or hit the iteration limit); the command
    /// solves it without its barrier terms (joint-limit and heading barriers), the
    /// velocity bounds still keeping every joint inside its limits.
    SolvedWithoutBarriers,
    /// An input has the wrong length (the command is zero).
    WrongInputLength {
        /// Which input.
        input: TickInput,
        /// Its length.
        given: usize,
        /// The required length.
        required: usize,
    },
    /// An input holds NaN or infinity, or a pose has a non-unit quaternion (zero command).
    NonFiniteInput {
        /// Which input.
        input: TickInput,
    },
    /// Clarabel declared the program infeasible (should not happen: zero is always feasible).
    Infeasible,
    /// Clarabel hit `solver_max_iter`.
    IterationLimit,
    /// Clarabel hit `solver_time_limit`.
    TimeLimit,
    /// Clarabel stopped on a numerical error or lack of progress.
    NumericalError,
    /// The solution held non-finite numbers.
    NonFiniteSolution,
    /// Clarabel rejected a data update or could not be rebuilt.
    SolverSetupFailed,
}

impl TickStatus {
    /// Whether the command comes from a solution (Solved, AlmostSolved or
    /// SolvedWithoutBarriers).
    pub fn is_ok(self) -> bool {
        matches!(
            self,
            Self::Solved | Self::AlmostSolved | Self::SolvedWithoutBarriers
        )
    }

    /// A short snake_case name, as printed by the CLI and published in diagnostics.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::NotRun => "not_run",
            Self::Solved => "solved",
            Self::AlmostSolved => "almost_solved",
            Self::SolvedWithoutBarriers => "solved_without_barriers",
            Self::WrongInputLength { .. } => "wrong_input_length",
            Self::NonFiniteInput { .. } => "non_finite_input",
            Self::Infeasible => "infeasible",
            Self::IterationLimit => "iteration_limit",
            Self::TimeLimit => "time_limit",
            Self::NumericalError => "numerical_error",
            Self::NonFiniteSolution => "non_finite_solution",
            Self::SolverSetupFailed => "solver_setup_failed",
        }
    }
}

/// The value of each term of eq. (4) at the returned solution (cost units, unscaled).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct CostTerms {
    /// `Σₖ W_k (e_k − (J_ext v Δt)_k)²` with the clamped error actually tracked.
    pub tracking: f64,
    /// `ρ‖v Δt‖²`.
    pub damping: f64,
    /// `μ‖q + q̇Δt − q_posture‖²` (0 when `posture_weight` is 0).
    pub posture: f64,
    /// `W(v) = Σ wᵢ|vᵢ|`.
    pub velocity_weights: f64,
    /// `P = Σ` over joints in a repulsion zone of `−λ ln(s) + β`.
    pub joint_limits: f64,
    /// `B(γ(v)) = −λ_b ln(180 − |γ|) + β_b` with the linearised γ (0 in arm mode).
    pub heading: f64,
    /// The sum of the terms above (eq. 4 plus damping and posture).
    pub total: f64,
}

/// The result of [`super::Controller::tick`]: pre-allocated, overwritten each tick.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct TickOutput {
    /// Arm joint velocities in chain order (rad/s or m/s); zeros unless the status is ok.
    pub joint_velocities: Vec<f64>,
    /// Base velocity `[ẋ, ẏ (m/s), θ̇ (rad/s)]` in `base_link` (REP 103); zero in arm mode,
    /// `ẏ = 0` with a differential base.
    pub base_velocity: [f64; 3],
    /// How the tick went.
    pub status: TickStatus,
    /// The pose error `[p_g − p_c; ω]` before clamping (m; rad), base frame. On the
    /// components `goal_axes` constrains only (the free ones 0; with one or two
    /// rotation axes free, `ω` is about the goal frame's axes: see
    /// [`crate::kinematics::GoalAxes`]).
    pub pose_error: [f64; 6],
    /// `‖p_g − p_c‖` over the constrained position axes (m).
    pub position_error_norm: f64,
    /// The rotation angle between goal and current orientation (rad, in [0, π]), on the
    /// constrained rotation axes (e.g. the tilt of the tool's z axis from the goal's
    /// with `goal_axes: [x, y, z, rx, ry]`).
    pub orientation_error_norm: f64,
    /// Both errors within `position_tolerance` and `orientation_tolerance` (on the
    /// constrained axes: what `e_success` is judged on).
    pub within_tolerance: bool,
    /// Heading angle γ₀ (degrees) of the goal position seen from the base (arm_base mode).
    pub heading_deg: f64,
    /// Each cost term at the solution.
    pub cost_terms: CostTerms,
    /// Solver iterations (every solve of the tick, both solvers).
    pub iterations: u32,
    /// Wall time of the solver calls (data update / rebuild excluded).
    pub solve_time: Duration,
    /// Solves of this tick where the dense solver did not converge and Clarabel solved
    /// the program instead (`solver: dense`; 0 with Clarabel).
    pub solver_fallbacks: u32,
    /// The whole tick: kinematics, problem data, solve, extraction.
    pub tick_time: Duration,
    /// Smallest singular value of the arm's 6 × n Jacobian (base frame, mixed units:
    /// m/rad and 1), see [`super::ControlParams::singularity_threshold`].
    pub sigma_min: f64,
    /// Manipulability `√det(J Jᵀ)` of the arm Jacobian.
    pub manipulability: f64,
    /// The damping ρ used (raised near singularities).
    pub damping: f64,
    /// A safety row (position limit or collision damper) needed more than the
    /// acceleration limits allow: the command may differ from the previous one by more
    /// than `a·Δt` this tick.
    pub acceleration_conflict: bool,
    /// How far the acceleration rows were relaxed, in multiples of `a·Δt` (0 normally).
    pub acceleration_relaxation: f64,
    /// Collision damper rows in the program this tick.
    pub collision_rows: usize,
    /// Pairs within the detection distance beyond the row capacity (nearest kept).
    pub collision_rows_dropped: usize,
    /// Damper rows whose allowed approach rate yielded to the acceleration limits (the
    /// pair brakes as hard as they allow, see [`super::DamperRows`]).
    pub collision_rows_yielded: usize,
    /// Whether this tick's pushes apart (pairs inside `d_safe`) could not all be met
    /// within the hard bounds and were turned into holds (`ḋ ≥ 0`), so that the program
    /// stayed feasible.
    pub collision_pushes_dropped: bool,
    /// The smallest distance (m) of a pair within the detection distance (`+∞`: none).
    pub closest_distance: f64,
    /// That pair ([`super::Controller::pair_names`] names it).
    #[serde(skip)]
    pub closest_pair: Option<PairKind>,
    /// The pair whose damper row holds with equality at the command (it limits the
    /// motion), if any.
    #[serde(skip)]
    pub limiting_pair: Option<PairKind>,
    /// The command is exactly zero (after [`super::Controller::tick_stop`]: braking is over).
    pub at_rest: bool,
    /// Pose ticks within the tolerances: the end effector's position error (m) and
    /// rotation (rad) where it would come to rest if the robot braked now from the last
    /// command, within the acceleration limits and every variable together (as
    /// [`super::Controller::tick_stop`] does): FK at the joints' braking travel, the base
    /// moved as far. Equal to the errors now without acceleration limits or motion, and
    /// on pose ticks outside the tolerances (not computed there); 0 on twist and braking
    /// ticks.
    pub rest_position_error: f64,
    /// See [`Self::rest_position_error`].
    pub rest_orientation_error: f64,
    /// Both rest errors within the tolerances. A run ends with `e_success` only on a tick
    /// where this holds too: the robot stops where it was judged, not a braking distance
    /// beyond.
    pub rest_within_tolerance: bool,
    /// The IK posture planner is searching (`posture_mode: ik`; a bounded share of the
    /// search runs each tick).
    pub ik_searching: bool,
    /// The posture term pulls toward an IK plan (weight `ik_posture_weight`) this tick.
    pub ik_plan_held: bool,
}

impl TickOutput {
    pub(crate) fn new(n: usize) -> Self {
        Self {
            joint_velocities: vec![0.0; n],
            ..Self::default()
        }
    }

    /// Zero command with `status` (the diagnostics of the failed tick are kept).
    pub(crate) fn zero_command(&mut self, status: TickStatus) {
        self.joint_velocities.iter_mut().for_each(|v| *v = 0.0);
        self.base_velocity = [0.0; 3];
        self.status = status;
    }
}
