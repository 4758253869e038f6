//! [`Controller`]: the chain, its workspace and the cached conic program; one `tick` per period.

use std::time::Instant;

use nalgebra::{Isometry3, Matrix6xX};

use super::bounds::{VariableBounds, acceleration_limit, compute_bounds};
use super::collision_rows::{ConflictYield, DamperRows, LOOKAHEAD_RANGE, LOOKAHEAD_TIME};
use super::pose_error::{is_valid_pose, pose_error};
use super::posture::PosturePlanner;
use super::problem::{
    ConicProblem, LIMIT_CLEARANCE, Layout, SolverComparison, TickData, heading_domain,
    heading_linearisation, velocity_weight, zone,
};
use super::singularity::{damping_at, singular_measures};
use super::{
    ControlError, ControlParams, CostTerms, Mode, SolverKind, TickInput, TickOutput, TickStatus,
};
use crate::kinematics::{
    ChainWorkspace, CollisionWorkspace, ExtendedJacobian, KinematicsError, PairKind,
    compute_forward_kinematics, compute_jacobian, planar_pose, to_isometry,
};
use crate::model::{BaseKind, Chain, CollisionModel, Obstacle, PassiveJoint, PositionLimits};

/// Obstacles the collision workspace is sized for at set-up (more are accepted; the
/// first pass with more allocates once).
const OBSTACLE_CAPACITY: usize = 32;

/// The robot's collision geometry, its distance workspace and the scene.
#[derive(Debug)]
struct Collision {
    model: CollisionModel,
    ws: CollisionWorkspace,
    /// Scene obstacles, posed in the base frame (refreshed by the caller each tick).
    obstacles: Vec<Obstacle>,
    /// The distance workspace of the configuration the last command leads to
    /// ([`DamperRows::push_lookahead`]), and that configuration (rad or m).
    ahead_ws: CollisionWorkspace,
    q_ahead: Vec<f64>,
}

/// The whole-body velocity controller of one chain (root = the mobile base frame).
///
/// Built once from a [`Chain`] and [`ControlParams`]; [`Controller::tick`] then turns
/// joint positions and a goal pose (base frame) into joint and base velocities,
/// solving the conic program of the module docs with Clarabel. The program's data are
/// updated in place each tick; its structure changes (and the solver is rebuilt) only on
/// ticks where the set of joints inside their repulsion zones changes (never with
/// `solver_fixed_structure` or `solver: dense`).
#[derive(Debug)]
pub struct Controller {
    chain: Chain,
    params: ControlParams,
    limits: Vec<PositionLimits>,
    ws: ChainWorkspace,
    /// Scratch for the pose where braking would end (see [`TickOutput::rest_position_error`]).
    rest_ws: ChainWorkspace,
    q_rest: Vec<f64>,
    ext: ExtendedJacobian,
    problem: ConicProblem,
    /// The same program with the other damper-row capacity (full or
    /// [`SMALL_PROGRAM_ROWS`]), swapped with `problem` as the rows that can bind this tick
    /// need ([`DamperRows::park_redundant`]).
    problem_alt: ConicProblem,
    /// The program without barrier cones, solved when `problem` fails numerically.
    fallback: ConicProblem,
    /// Whether the last tick's command came from `fallback`.
    used_fallback: bool,
    out: TickOutput,
    tracked_error: [f64; 6],
    q_last: Vec<f64>,
    goal_xy: [f64; 2],
    /// Joints with finite limits.
    limited: Vec<usize>,
    /// Scratch: the barrier cones this tick needs.
    barriers: Vec<(usize, bool)>,
    /// Plans the posture target ([`super::PostureMode`]).
    planner: PosturePlanner,
    /// The posture target and weight of the last tick.
    posture_target: Vec<f64>,
    posture_weight: f64,
    /// The previous command in decision order (what the acceleration rows are relative to).
    v_prev: Vec<f64>,
    /// Scratch: this tick's bounds per decision variable.
    bounds: Vec<VariableBounds>,
    /// This tick's collision damper rows.
    dampers: DamperRows,
    /// The damping ρ of the last tick.
    damping: f64,
    /// Whether the last tick was a braking tick ([`Self::tick_stop`]).
    braking: bool,
    /// The command braking started from (decision order) and the share `s ∈ [0, 1]` of it
    /// the last braking tick aimed at (see [`Self::aim_braking`]); `None` between stops.
    brake_from: Vec<f64>,
    brake_share: Option<f64>,
    /// The base displacement `[x, y, θ]` the posture term pulled toward this tick, if any.
    base_target: Option<[f64; 3]>,
    /// The last tick's tracking weight relative to a pose tick (see
    /// [`super::ControlParams::twist_tracking_weight`]).
    tracking_scale: f64,
    /// Collision geometry and scene, when the controller avoids collisions.
    collision: Option<Collision>,
    /// Linear (m/s) and angular (rad/s) speed of the error tracked in the last tick: the
    /// Cartesian ramp's state (the tracked speed grows by at most `a·Δt` per tick).
    tracked_speed: [f64; 2],
    /// The weights of the six tracked components this tick (`position_error_weights`,
    /// `orientation_error_weights`; 0 for the components `goal_axes` leaves free).
    tracking_weights: [f64; 6],
    /// `J_ext` with its angular rows about the goal frame's axes, on pose ticks whose
    /// `goal_axes` constrain one or two rotation axes (`goal_frame_rows`): the rows the
    /// tracked error's components are in.
    goal_frame_jacobian: Matrix6xX<f64>,
    goal_frame_rows: bool,
    /// Scratch: a decision vector (one entry per decision variable), sized at set-up so
    /// that no tick allocates whatever the robot's size.
    v_scratch: Vec<f64>,
}

/// How much of the command `v` (decision order) a braking tick takes off
/// ([`Controller::aim_braking`]): `minᵢ aᵢΔt/|vᵢ|` over the moving variables (`+∞` when
/// nothing moves or nothing has an acceleration limit).
fn braking_share_step(layout: &Layout, params: &ControlParams, v: &[f64]) -> f64 {
    let dt = params.dt();
    v.iter()
        .enumerate()
        .filter(|(_, x)| x.abs() > 0.0)
        .map(|(i, x)| acceleration_limit(layout, params, i) * dt / x.abs())
        .fold(f64::INFINITY, f64::min)
}

/// `Σₖ sₖ` over the braking ticks from command `v` (`sₖ = max(0, 1 − k·Δs)`, `k ≥ 1`):
/// braking from `v` moves each variable by `vᵢ·Δt·Σₖ sₖ` before it rests.
fn braking_share_sum(layout: &Layout, params: &ControlParams, v: &[f64]) -> f64 {
    let step = braking_share_step(layout, params, v);
    if !step.is_finite() || step <= 0.0 {
        return 0.0;
    }
    // K = ⌈1/Δs⌉ − 1 ticks with s > 0: Σ (1 − kΔs) for k = 1..K.
    let k = ((1.0 / step).ceil() - 1.0).max(0.0);
    k - step * k * (k + 1.0) / 2.0
}

/// The weight of a braking tick's pull toward its aim `s·v₀` ([`Controller::aim_braking`]),
/// `μ‖(v − s·v₀)Δt‖²`, the posture term's (its only term besides the damping and the L1
/// weights): unit size keeps the program well scaled and the aim far above the damping's
/// and the L1 weights' pull toward 0.
const BRAKING_WEIGHT: f64 = 100.0;
/// A joint's barrier cone leaves the program only once the joint is this fraction of its
/// repulsion zone's width outside the zone (see `zone_with_hysteresis`).
const ZONE_HYSTERESIS: f64 = 0.1;

/// A braking command within this (rad/s or m/s) of the slowest speed its acceleration
/// box allows is set to it: the solver's tolerance, not motion.
const BRAKING_SNAP: f64 = 1e-3;

/// The arm joints' speed bound (rad/s or m/s) while an IK plan is followed.
const PLAN_JOINT_SPEED: f64 = 0.75;

/// Below this the acceleration rows' relaxation (in multiples of `a·Δt`) is the solver's
/// tolerance, not a conflict.
const RELAXATION_TOLERANCE: f64 = 1e-6;

/// Solves per step of [`ConflictYield`] at an acceleration conflict (each one lets the
/// rows that the conflicting solution, clamped into the acceleration box, breaks yield
/// as far as that step allows — [`DamperRows::yield_at_conflict`] — then solves again).
const CONFLICT_YIELD_ROUNDS: usize = 3;

/// Damper rows of the small program, used on ticks where at most this many rows can bind
/// inside the acceleration box (most ticks: the rest are parked, see
/// [`DamperRows::park_redundant`]); every unused row costs the solver's factorisation as
/// much as a used one.
const SMALL_PROGRAM_ROWS: usize = 8;

/// What a tick tracks.
#[derive(Debug, Clone, Copy)]
enum Target<'a> {
    /// A goal pose (base frame), the end effector optionally measured from outside.
    Pose {
        goal: &'a Isometry3<f64>,
        ee_override: Option<&'a Isometry3<f64>>,
    },
    /// An end-effector twist `[v (m/s); ω (rad/s)]` in the base frame.
    Twist([f64; 6]),
    /// Come to rest as fast as the acceleration limits allow (every safety row active).
    Stop,
}

/// The conic program of the last tick and its solution, for checks outside Clarabel
/// (`min ½xᵀPx + qᵀx, Ax + s = b, s ∈ K`; K = nonnegative cone of `n_nonneg` rows, then
/// `n_exp` exponential cones `{(x, y, z): y e^{x/y} ≤ z}`). Data are κ-scaled (see module docs).
#[derive(Debug, Clone)]
pub struct ConicSnapshot {
    /// Number of variables.
    pub nx: usize,
    /// Number of constraint rows.
    pub m: usize,
    /// Upper triangle of P as (row, col, value).
    pub p: Vec<(usize, usize, f64)>,
    /// Linear cost.
    pub q: Vec<f64>,
    /// A as (row, col, value).
    pub a: Vec<(usize, usize, f64)>,
    /// Right-hand side.
    pub b: Vec<f64>,
    /// Rows in the nonnegative cone (first).
    pub n_nonneg: usize,
    /// Exponential cones after it.
    pub n_exp: usize,
    /// Primal solution.
    pub x: Vec<f64>,
    /// Dual solution.
    pub z: Vec<f64>,
    /// Slacks.
    pub s: Vec<f64>,
    /// The scale κ = 1/Δt² the objective of eq. (4) was multiplied by.
    pub kappa: f64,
}

impl Controller {
    /// Validates `params` against `chain` and sets up the program (and a Clarabel
    /// solver with data of a nominal state: mid-range joints, goal at the end effector).
    pub fn new(chain: Chain, params: ControlParams) -> Result<Self, ControlError> {
        Self::build(chain, params, None)
    }

    /// As [`Self::new`], avoiding collisions between the robot's bodies (when
    /// `self_collision`) and between its bodies and the scene obstacles
    /// ([`Self::obstacles_mut`]) with velocity-damper rows (see the module docs).
    /// `model` must be built on `chain` (the same joints in the same order).
    pub fn with_collision_model(
        chain: Chain,
        params: ControlParams,
        model: CollisionModel,
    ) -> Result<Self, ControlError> {
        let same = model.chain().dof() == chain.dof()
            && model
                .chain()
                .joint_names()
                .zip(chain.joint_names())
                .all(|(a, b)| a == b);
        if !same {
            return Err(ControlError::invalid(
                "collision model",
                "built on another chain than the controller's",
            ));
        }
        Self::build(chain, params, Some(model))
    }

    fn build(
        chain: Chain,
        params: ControlParams,
        model: Option<CollisionModel>,
    ) -> Result<Self, ControlError> {
        params.validate(&chain)?;
        let n = chain.dof();
        let base = match params.mode {
            Mode::Arm => BaseKind::None,
            Mode::ArmBase => params.base_kind,
        };
        let limits = chain.position_limits();
        let q0: Vec<f64> = limits.iter().map(PositionLimits::middle_or_zero).collect();
        let ws = ChainWorkspace::new(&chain);
        let ext = ExtendedJacobian::new(n, base);
        let all = Layout::all_barriers(&chain);
        let limited: Vec<usize> = all.iter().filter(|b| !b.1).map(|b| b.0).collect();
        let barriers = if fixed_structure(&params) {
            all.clone()
        } else {
            active_barriers(&params, &limited, &q0)
        };
        let n_dampers = if model.is_some() {
            params.collision_max_pairs
        } else {
            0
        };
        let collision = model.map(|model| Collision {
            ws: CollisionWorkspace::new(&model, base, OBSTACLE_CAPACITY),
            ahead_ws: CollisionWorkspace::new(&model, base, OBSTACLE_CAPACITY),
            q_ahead: vec![0.0; n],
            model,
            obstacles: Vec::with_capacity(OBSTACLE_CAPACITY),
        });
        let problem = ConicProblem::new(&chain, &params, &barriers, n_dampers);
        let problem_alt = ConicProblem::new(
            &chain,
            &params,
            &barriers,
            n_dampers.min(SMALL_PROGRAM_ROWS),
        );
        let planner = PosturePlanner::new(&chain, &params);
        let fallback = ConicProblem::without_barriers(&chain, &params, n_dampers);
        let nv = problem.layout.nv;
        let mut c = Self {
            v_prev: vec![0.0; nv],
            bounds: vec![VariableBounds::default(); nv],
            dampers: DamperRows::with_acceleration_limits(
                n_dampers,
                &(0..nv)
                    .map(|i| acceleration_limit(&problem.layout, &params, i))
                    .collect::<Vec<_>>(),
            ),
            damping: params.damping,
            braking: false,
            brake_from: vec![0.0; nv],
            brake_share: None,
            base_target: None,
            tracking_scale: 1.0,
            collision,
            tracked_speed: [0.0; 2],
            tracking_weights: params.pose_error_weights(),
            goal_frame_jacobian: Matrix6xX::zeros(nv),
            goal_frame_rows: false,
            v_scratch: vec![0.0; nv],
            fallback,
            used_fallback: false,
            planner,
            posture_target: params.posture.clone(),
            posture_weight: params.posture_weight,
            out: TickOutput::new(n),
            q_last: q0.clone(),
            rest_ws: ws.clone(),
            q_rest: q0.clone(),
            chain,
            params,
            limits,
            ws,
            ext,
            problem,
            problem_alt,
            tracked_error: [0.0; 6],
            goal_xy: [1.0, 0.0],
            limited,
            barriers: Vec::with_capacity(all.len()),
        };
        let (pose, jac) = compute_jacobian(&c.chain, &mut c.ws, &q0)?;
        let p = pose.translation.vector;
        c.ext.update(jac, &p)?;
        let err = [0.0; 6];
        compute_bounds(
            &c.problem.layout,
            &c.params,
            &c.limits,
            &q0,
            &c.v_prev,
            false,
            None,
            &mut c.bounds,
        );
        let data = TickData {
            jacobian: c.ext.matrix(),
            weights: c.tracking_weights,
            error: &err,
            q: &q0,
            goal_xy: [p.x, p.y],
            posture: &c.posture_target,
            posture_weight: c.posture_weight,
            base_target: None,
            bounds: &c.bounds,
            damping: c.params.damping,
            braking: false,
            tracking_scale: 1.0,
            dampers: &c.dampers,
        };
        c.problem.fill(&c.limits, &c.params, &data);
        c.problem.build_solver().map_err(ControlError::Solver)?;
        Ok(c)
    }

    /// One control tick toward a goal pose.
    ///
    /// * `q`: joint positions in chain order (rad or m);
    /// * `goal`: the goal pose of the end effector in the base (chain root) frame;
    /// * `ee_override`: the current end-effector pose in the base frame when measured
    ///   from outside (e.g. an end-effector marker); `None` uses FK at `q`. The Jacobian
    ///   always comes from `q`.
    ///
    /// The command differs from the previous one ([`Self::previous_command`]) by at most
    /// `a·Δt` per variable unless a safety row needed more (reported in
    /// [`TickOutput::acceleration_conflict`]).
    ///
    /// Never panics: bad inputs and solver failures give a zero command and an error
    /// [`TickStatus`] (and the next tick accelerates from rest). Allocates nothing in
    /// kinematics or in the problem data; a rebuild (see [`Controller`]) allocates, and
    /// Clarabel's solve may allocate a little internally.
    pub fn tick(
        &mut self,
        q: &[f64],
        goal: &Isometry3<f64>,
        ee_override: Option<&Isometry3<f64>>,
    ) -> &TickOutput {
        self.run(q, Target::Pose { goal, ee_override })
    }

    /// One control tick toward an end-effector velocity: `twist = [v (m/s); ω (rad/s)]`
    /// of the end effector in the base frame (clamped to `max_linear_speed` and
    /// `max_angular_speed`). The tracking term becomes `‖twist·Δt − J_ext v Δt‖²`; every
    /// barrier, bound, acceleration and collision row applies as in [`Self::tick`].
    pub fn tick_twist(&mut self, q: &[f64], twist: &[f64; 6]) -> &TickOutput {
        self.run(q, Target::Twist(*twist))
    }

    /// One tick of braking: every variable slows down together, to a falling share of the
    /// command braking started from, as fast as the tightest acceleration limit allows
    /// (see `aim_braking`), with the joint-limit and collision rows still active (a
    /// ramp-down at `e_success` or `e_stop`). [`TickOutput::at_rest`] says when it has
    /// reached zero.
    pub fn tick_stop(&mut self, q: &[f64]) -> &TickOutput {
        self.run(q, Target::Stop)
    }

    /// The previous command in decision order (`[q̇…, base…]`, see [`Self::decision_dof`]):
    /// the acceleration rows of the next tick are relative to it.
    pub fn previous_command(&self) -> &[f64] {
        &self.v_prev
    }

    /// Sets the previous command (decision order) — e.g. to what was actually published
    /// when a layer above the controller replaced its command. Entries that are not
    /// finite are taken as 0; a wrong length leaves it unchanged and returns false.
    pub fn set_previous_command(&mut self, v: &[f64]) -> bool {
        if v.len() != self.v_prev.len() {
            return false;
        }
        for (p, x) in self.v_prev.iter_mut().zip(v) {
            *p = if x.is_finite() { *x } else { 0.0 };
        }
        true
    }

    /// The robot was stopped outside the controller (a zero command was published):
    /// the next tick accelerates from rest.
    pub fn reset_motion(&mut self) {
        self.v_prev.iter_mut().for_each(|v| *v = 0.0);
        self.tracked_speed = [0.0; 2];
        self.brake_share = None;
    }

    /// The position (m) and rotation (rad) errors where braking from the last command
    /// now would bring the end effector to rest: braking moves every variable together
    /// along its command (see [`Self::aim_braking`]), the joints by `v_prev·Δt·Σₖsₖ` to
    /// `q_rest`, the base by as much in its own frame; the end effector is FK there (with
    /// an external measurement `current`, the measured pose moved by as much as FK moves).
    fn rest_errors(
        &mut self,
        q: &[f64],
        goal: &Isometry3<f64>,
        current: &Isometry3<f64>,
        fk: &Isometry3<f64>,
    ) -> (f64, f64) {
        let layout = &self.problem.layout;
        let travel = self.params.dt() * braking_share_sum(layout, &self.params, &self.v_prev);
        for (r, (qi, v)) in self.q_rest.iter_mut().zip(q.iter().zip(&self.v_prev)) {
            *r = qi + v * travel;
        }
        let Ok(tip) = compute_forward_kinematics(&self.chain, &mut self.rest_ws, &self.q_rest)
        else {
            return (f64::INFINITY, f64::INFINITY);
        };
        let fk_rest = to_isometry(tip);
        let d = layout.base_part(&self.v_prev).unwrap_or_default();
        // The base's displacement (its frame now → at rest), then the arm's.
        let base_move = planar_pose(d.map(|v| v * travel));
        let rest = base_move * current * fk.inverse() * fk_rest;
        let (_, position, _, angle) = goal_error(&self.params, goal, &rest);
        (position, angle)
    }

    /// A braking tick's aim: the command braking started from, `v₀`, scaled by a share
    /// `s` that falls each tick by as much as the tightest acceleration limit allows
    /// (`Δs = minᵢ aᵢΔt/|v₀ᵢ|`), so every joint and the base slow down together and reach
    /// rest on the same tick. The robot then stops along the path it was on — a redundant
    /// arm whose joints move in the null space keeps its end effector still — where joints
    /// braking each at its own limit would leave the others' motion uncompensated and swing
    /// the end effector (1–2 cm, 0.05 rad from a null-space motion at 0.4 rad/s). Writes
    /// `s·v₀` into the posture target as `q + s·v₀Δt` and returns the base part.
    fn aim_braking(&mut self, q: &[f64]) -> Option<[f64; 3]> {
        let dt = self.params.dt();
        let layout = &self.problem.layout;
        let share = match self.brake_share {
            Some(s) => s,
            None => {
                self.brake_from.copy_from_slice(&self.v_prev);
                1.0
            }
        };
        let share = (share - braking_share_step(layout, &self.params, &self.brake_from)).max(0.0);
        self.brake_share = Some(share);
        let n = layout.n;
        for (t, (qi, v)) in self.posture_target[..n]
            .iter_mut()
            .zip(q.iter().zip(&self.brake_from))
        {
            *t = qi + share * v * dt;
        }
        layout
            .base_part(&self.brake_from)
            .map(|b| b.map(|v| share * v * dt))
    }

    fn run(&mut self, q: &[f64], target: Target<'_>) -> &TickOutput {
        let start = Instant::now();
        let status = self.tick_inner(q, target);
        if status.is_ok() {
            self.out.status = status;
        } else {
            self.out.zero_command(status);
            self.tracked_speed = [0.0; 2];
        }
        // The next tick's acceleration rows start from what was commanded.
        let n = self.chain.dof();
        self.v_prev[..n].copy_from_slice(&self.out.joint_velocities);
        for (k, var) in self.problem.layout.base_vars.iter().enumerate() {
            if let Some(var) = var {
                self.v_prev[*var] = self.out.base_velocity[k];
            }
        }
        self.out.at_rest = self.v_prev.iter().all(|v| *v == 0.0);
        self.out.tick_time = start.elapsed();
        &self.out
    }

    fn tick_inner(&mut self, q: &[f64], target: Target<'_>) -> TickStatus {
        let n = self.chain.dof();
        self.out.cost_terms = CostTerms::default();
        self.out.iterations = 0;
        self.out.solver_fallbacks = 0;
        self.out.solve_time = Default::default();
        self.out.acceleration_conflict = false;
        self.out.acceleration_relaxation = 0.0;
        self.out.collision_rows = 0;
        self.out.collision_rows_dropped = 0;
        self.out.collision_rows_yielded = 0;
        self.out.limiting_pair = None;
        if q.len() != n {
            return TickStatus::WrongInputLength {
                input: TickInput::JointPositions,
                given: q.len(),
                required: n,
            };
        }
        if q.iter().any(|v| !v.is_finite()) {
            return TickStatus::NonFiniteInput {
                input: TickInput::JointPositions,
            };
        }
        match target {
            Target::Pose { goal, ee_override } => {
                if !is_valid_pose(goal) {
                    return TickStatus::NonFiniteInput {
                        input: TickInput::Goal,
                    };
                }
                if ee_override.is_some_and(|ee| !is_valid_pose(ee)) {
                    return TickStatus::NonFiniteInput {
                        input: TickInput::EndEffector,
                    };
                }
            }
            Target::Twist(t) => {
                if t.iter().any(|v| !v.is_finite()) {
                    return TickStatus::NonFiniteInput {
                        input: TickInput::Twist,
                    };
                }
            }
            Target::Stop => {}
        }
        let Ok((pose, jac)) = compute_jacobian(&self.chain, &mut self.ws, q) else {
            return TickStatus::NonFiniteInput {
                input: TickInput::JointPositions,
            };
        };
        let p = pose.translation.vector;
        let fk = to_isometry(pose);
        let (sigma_min, manipulability) = singular_measures(jac, n);
        self.out.sigma_min = sigma_min;
        self.out.manipulability = manipulability;
        self.damping = damping_at(&self.params, sigma_min);
        self.out.damping = self.damping;
        if self.ext.update(jac, &p).is_err() {
            return TickStatus::SolverSetupFailed;
        }
        let dt = self.params.dt();
        self.q_last.copy_from_slice(q);
        match target {
            Target::Pose { goal, ee_override } => {
                let current = ee_override.unwrap_or(&fk);
                let (e, pos_norm, rot_norm, angle) = goal_error(&self.params, goal, current);
                self.out.pose_error = e;
                let axes = self.params.goal_axes;
                self.tracking_weights = if axes.is_all() {
                    self.params.pose_error_weights()
                } else {
                    let mask = axes.mask();
                    let w = self.params.pose_error_weights();
                    std::array::from_fn(|k| w[k] * mask[k])
                };
                self.goal_frame_rows = axes.angular_in_goal_frame();
                if self.goal_frame_rows {
                    self.goal_frame_jacobian.copy_from(self.ext.matrix());
                    axes.express_jacobian(goal, &mut self.goal_frame_jacobian, false);
                }
                self.out.position_error_norm = pos_norm;
                self.out.orientation_error_norm = angle;
                self.out.within_tolerance = pos_norm <= self.params.position_tolerance
                    && angle <= self.params.orientation_tolerance;
                (
                    self.out.rest_position_error,
                    self.out.rest_orientation_error,
                ) = if self.out.within_tolerance {
                    self.rest_errors(q, goal, current, &fk)
                } else {
                    (pos_norm, angle)
                };
                self.out.rest_within_tolerance = self.out.within_tolerance
                    && self.out.rest_position_error <= self.params.position_tolerance
                    && self.out.rest_orientation_error <= self.params.orientation_tolerance;
                // The error tracked this tick, clamped to what the end effector may do in
                // Δt: a trapezoid of speed — ramping up from the previous command's
                // end-effector speed, braking as √(2·a·‖e‖) into the goal.
                let [lin_prev, ang_prev] = self.tracked_speed;
                let (a_lin, a_ang) = (
                    self.params.max_linear_acceleration,
                    self.params.max_angular_acceleration,
                );
                let lin = self
                    .params
                    .max_linear_speed
                    .min((2.0 * a_lin * pos_norm).sqrt())
                    .min(lin_prev + a_lin * dt);
                let ang = self
                    .params
                    .max_angular_speed
                    .min((2.0 * a_ang * rot_norm).sqrt())
                    .min(ang_prev + a_ang * dt);
                let sp = (lin * dt / pos_norm.max(1e-300)).min(1.0);
                let sr = (ang * dt / rot_norm.max(1e-300)).min(1.0);
                self.tracked_speed = [pos_norm * sp / dt, rot_norm * sr / dt];
                for k in 0..3 {
                    self.tracked_error[k] = e[k] * sp;
                    self.tracked_error[k + 3] = e[k + 3] * sr;
                }
                let gt = goal.translation.vector;
                self.goal_xy = [gt.x, gt.y];
                let collision = &mut self.collision;
                let d_safe = self.params.collision_safety_distance;
                let self_collision = self.params.self_collision;
                let mut accept = |arm: &[f64], base: Option<[f64; 3]>| {
                    collision
                        .as_mut()
                        .is_none_or(|c| c.clears(arm, base, d_safe, self_collision))
                };
                // The last command moved the base (the goal is seen from there now).
                let base_step = self.out.base_velocity.map(|v| v * dt);
                let (target, weight) = self.planner.update(
                    &self.params,
                    q,
                    goal,
                    base_step,
                    (pos_norm, angle),
                    &mut accept,
                );
                self.posture_target.copy_from_slice(target);
                // A continuous joint is pulled the short way round toward its target.
                self.chain.unwrap_toward(&mut self.posture_target, q);
                self.posture_weight = weight;
            }
            Target::Twist(_) | Target::Stop => {
                let twist = match target {
                    Target::Twist(t) => t,
                    _ => [0.0; 6],
                };
                let lin = (twist[0].powi(2) + twist[1].powi(2) + twist[2].powi(2)).sqrt();
                let ang = (twist[3].powi(2) + twist[4].powi(2) + twist[5].powi(2)).sqrt();
                let sp = (self.params.max_linear_speed / lin.max(1e-300)).min(1.0);
                let sr = (self.params.max_angular_speed / ang.max(1e-300)).min(1.0);
                self.tracked_speed = [lin * sp, ang * sr];
                for k in 0..3 {
                    self.tracked_error[k] = twist[k] * sp * dt;
                    self.tracked_error[k + 3] = twist[k + 3] * sr * dt;
                }
                // A twist is all six components, in the base frame.
                self.tracking_weights = self.params.pose_error_weights();
                self.goal_frame_rows = false;
                self.out.pose_error = [0.0; 6];
                self.out.position_error_norm = 0.0;
                self.out.orientation_error_norm = 0.0;
                self.out.within_tolerance = false;
                self.out.rest_within_tolerance = false;
                self.out.rest_position_error = 0.0;
                self.out.rest_orientation_error = 0.0;
                // The heading barrier keeps the end effector (not a goal) in front.
                self.goal_xy = [p.x, p.y];
                // No posture pull while jogging or braking: only the commanded motion.
                self.posture_weight = 0.0;
            }
        }
        self.out.ik_searching = self.planner.searching();
        self.out.ik_plan_held = self.planner.holds_plan();
        self.out.heading_deg = if self.params.mode == Mode::ArmBase {
            heading_linearisation(&self.params, self.goal_xy).0
        } else {
            0.0
        };
        if !fixed_structure(&self.params) {
            self.barriers.clear();
            let present = &self.problem.layout.barriers;
            for &j in &self.limited {
                let (lo, hi) = zone_with_hysteresis(&self.params, &self.limits, present, j, q[j]);
                if lo {
                    self.barriers.push((j, false));
                }
                if hi {
                    self.barriers.push((j, true));
                }
            }
            if self.barriers != self.problem.layout.barriers {
                // The set of joints in their repulsion zones changed: new structure.
                self.problem = ConicProblem::new(
                    &self.chain,
                    &self.params,
                    &self.barriers,
                    self.problem.layout.dampers,
                );
            }
        }

        let posing = matches!(target, Target::Pose { .. });
        self.braking = matches!(target, Target::Stop);
        self.tracking_scale = match target {
            Target::Twist(_) => self.params.twist_tracking_weight,
            _ => 1.0,
        };
        if self.braking {
            self.posture_weight = BRAKING_WEIGHT;
        } else {
            self.brake_share = None;
        }
        self.out.damping = self.damping;
        // An arm-only plan reaches the goal with the arm alone: the base comes to rest
        // meanwhile; a whole-body plan pulls the base toward its planned pose.
        let base_locked = posing && self.planner.locks_base();
        // An IK plan's pull (weight ik_posture_weight) would drive every joint at its
        // velocity bound, bringing links at the body or the scene faster than the
        // dampers brake within the acceleration limits.
        let base_target = if posing {
            self.planner.base_target()
        } else if self.braking {
            self.aim_braking(q)
        } else {
            None
        };
        self.base_target = base_target;
        let plan_speed = self
            .planner
            .plan_target()
            .filter(|_| posing)
            .map(|t| (PLAN_JOINT_SPEED, t));
        self.dampers.clear_at(&self.v_prev);
        self.out.closest_distance = f64::INFINITY;
        self.out.closest_pair = None;
        if let Some(c) = self.collision.as_mut() {
            let detect = self.params.collision_detection_distance;
            if c.ws
                .compute_proximities(&c.model, q, &c.obstacles, detect)
                .is_err()
            {
                return TickStatus::NonFiniteInput {
                    input: TickInput::JointPositions,
                };
            }
            for (k, (p, row)) in c.ws.damper_rows().enumerate() {
                let self_pair = matches!(p.pair, PairKind::SelfCollision { .. });
                if self_pair && !self.params.self_collision {
                    continue;
                }
                if p.distance < self.out.closest_distance {
                    self.out.closest_distance = p.distance;
                    self.out.closest_pair = Some(p.pair);
                }
                self.dampers.push(&self.params, row, p.distance, k);
            }
            let near = self.params.collision_safety_distance + LOOKAHEAD_RANGE;
            if self.out.closest_distance < near && self.v_prev.len() >= q.len() {
                // Where the last command leads (the arm's joints; the scene is taken as
                // it is, the base moving little over the lookahead near a contact).
                for (qa, (qi, vi)) in c.q_ahead.iter_mut().zip(q.iter().zip(&self.v_prev)) {
                    *qa = qi + LOOKAHEAD_TIME * vi;
                }
                // Only pairs within `near` there are used: measuring no farther lets
                // the bounding-sphere test and GJK's early exit skip the rest.
                if c.ahead_ws
                    .compute_proximities(&c.model, &c.q_ahead, &c.obstacles, near)
                    .is_ok()
                {
                    for (p, row) in c.ahead_ws.damper_rows() {
                        let self_pair = matches!(p.pair, PairKind::SelfCollision { .. });
                        if (self_pair && !self.params.self_collision) || p.distance >= near {
                            continue;
                        }
                        let now = c.ws.damper_rows().find(|(n, _)| n.pair == p.pair);
                        self.dampers.push_lookahead(
                            &self.params,
                            &self.v_prev,
                            row,
                            p.distance,
                            now.map(|(_, r)| r),
                        );
                    }
                }
            }
            self.dampers.carry_over(&self.params, &self.v_prev);
        }
        compute_bounds(
            &self.problem.layout,
            &self.params,
            &self.limits,
            q,
            &self.v_prev,
            base_locked,
            plan_speed,
            &mut self.bounds,
        );
        self.out.acceleration_conflict = self.bounds.iter().any(|b| b.conflict);
        self.out.collision_rows_yielded = self.dampers.yield_to(&self.params, &self.bounds);
        self.out.collision_rows = self.dampers.len();
        self.out.collision_rows_dropped = self.dampers.dropped();
        let parked = self.dampers.park_redundant(&self.bounds);
        self.select_program(self.dampers.program_len());
        // Near-degenerate barrier cones (a joint a hair from its limit) can defeat the
        // interior-point method; the program without them (`resolve`'s fallback) still
        // keeps the joints inside by its bounds.
        self.used_fallback = false;
        let (mut status, mut iterations, mut solve_time) = self.resolve(q, base_target);
        self.out.collision_pushes_dropped = false;
        if status == TickStatus::Infeasible && self.dampers.pushes_apart() {
            // Pairs inside d_safe pushed apart in directions the hard bounds cannot all
            // give at once (e.g. a start in self-contact, a joint at its limit): hold
            // every pair instead (approach ≤ 0, which rest always satisfies) rather
            // than fail the tick and zero the command.
            self.dampers.hold_instead_of_push();
            self.out.collision_pushes_dropped = true;
            let (s, i, t) = self.fill_and_solve(q, base_target, false);
            status = s;
            iterations += i;
            solve_time += t;
        }
        if status.is_ok() && !self.dampers.is_empty() {
            // An acceleration conflict among the damper rows: let the rows that bind
            // yield as far as their pairs can still stop (`yield_at_conflict`, each step
            // of `ConflictYield` in turn), and keep that solution if it stays within the
            // acceleration limits.
            let nv = self.problem.layout.nv;
            let mut v = std::mem::take(&mut self.v_scratch);
            let relaxed = |p: &ConicProblem| {
                p.solution()
                    .is_some_and(|(x, _, _)| p.relaxation(x) >= RELAXATION_TOLERANCE)
            };
            if parked > 0 && relaxed(self.solved_program()) {
                // The rows parked for not binding inside the acceleration box may bind
                // once it is relaxed: every row again.
                self.dampers.restore_parked();
                self.select_program(self.dampers.program_len());
                let (s, i, t) = self.resolve(q, base_target);
                status = s;
                iterations += i;
                solve_time += t;
            }
            let conflicting = status.is_ok() && {
                let p = self.solved_program();
                match p.solution() {
                    Some((x, _, _)) => {
                        v[..nv].copy_from_slice(&x[..nv]);
                        p.relaxation(x) >= RELAXATION_TOLERANCE
                    }
                    _ => false,
                }
            };
            if conflicting {
                self.dampers.save_allowed();
                let mut yielded = 0;
                let mut kept = false;
                // Each step of `ConflictYield` in turn, up to CONFLICT_YIELD_ROUNDS solves
                // with each: a step whose caps keep the conflict gives way to the next.
                let (mut step, mut step_rounds) = (0, 0);
                while let Some(&kind) = ConflictYield::STEPS.get(step) {
                    if step_rounds == CONFLICT_YIELD_ROUNDS {
                        step += 1;
                        step_rounds = 0;
                        continue;
                    }
                    let more =
                        self.dampers
                            .yield_at_conflict(&self.params, &v[..nv], &self.bounds, kind);
                    if more == 0 {
                        step += 1;
                        step_rounds = 0;
                        continue;
                    }
                    step_rounds += 1;
                    yielded += more;
                    let (s, i, t) = self.resolve(q, base_target);
                    iterations += i;
                    solve_time += t;
                    let p = self.solved_program();
                    let relax = match p.solution() {
                        Some((x, _, _)) if s.is_ok() => {
                            v[..nv].copy_from_slice(&x[..nv]);
                            p.relaxation(x)
                        }
                        _ => f64::INFINITY,
                    };
                    if relax < RELAXATION_TOLERANCE {
                        status = s;
                        kept = true;
                        break;
                    }
                    if !relax.is_finite() {
                        break;
                    }
                }
                if kept {
                    self.out.collision_rows_yielded += yielded;
                } else if yielded > 0 {
                    // The safety rows win after all: the first solution again.
                    self.dampers.undo_conflict_yield();
                    let (s, i, t) = self.resolve(q, base_target);
                    status = s;
                    iterations += i;
                    solve_time += t;
                }
            }
            self.v_scratch = v;
        }
        self.out.iterations = iterations;
        self.out.solve_time = solve_time;
        if !status.is_ok() {
            return status;
        }
        let problem = if self.used_fallback {
            &self.fallback
        } else {
            &self.problem
        };
        let Some((x, _, _)) = problem.solution() else {
            return TickStatus::SolverSetupFailed;
        };
        let layout = &problem.layout;
        let nv = layout.nv;
        if x[..nv].iter().any(|v| !v.is_finite()) {
            return TickStatus::NonFiniteSolution;
        }
        // The acceleration rows' relaxation (0 unless a safety row needed more).
        let relax = problem.relaxation(x);
        // Below this the relaxation is the solver's tolerance, not a conflict.
        let relax = if relax < RELAXATION_TOLERANCE {
            0.0
        } else {
            relax
        };
        self.out.acceleration_relaxation = relax;
        self.out.acceleration_conflict |= relax > 0.0;
        // Copy out, clamped to the bounds (they hold at the solution up to the tolerance).
        // The relaxation is one variable for every acceleration row; only variables a
        // damper row involves may use it (the others keep their acceleration limits:
        // e.g. the base while the arm brakes against its own body).
        let relax_of = |i: usize| if self.dampers.involves(i) { relax } else { 0.0 };
        for (i, (out, xi)) in self
            .out
            .joint_velocities
            .iter_mut()
            .zip(&x[..n])
            .enumerate()
        {
            *out = self.bounds[i].clamp(*xi, relax_of(i));
        }
        self.out.base_velocity = [0.0; 3];
        for (k, var) in layout.base_vars.iter().enumerate() {
            if let Some(var) = var {
                self.out.base_velocity[k] = self.bounds[*var].clamp(x[*var], relax_of(*var));
            }
        }
        if self.braking {
            // A braking command within BRAKING_SNAP of the slowest speed its box allows
            // (0 once in reach, where the aim `s·v₀` ends) is the solver's tolerance
            // (~1e-4 of velocity left on the objective), not motion: snap to it, so that
            // braking ends on exact zeros.
            for (i, x) in self.out.joint_velocities.iter_mut().enumerate() {
                let rest = self.bounds[i].clamp(0.0, relax);
                if (*x - rest).abs() < BRAKING_SNAP {
                    *x = rest;
                }
            }
            for (k, var) in layout.base_vars.iter().enumerate() {
                if let Some(var) = var {
                    let rest = self.bounds[*var].clamp(0.0, relax);
                    let x = &mut self.out.base_velocity[k];
                    if (*x - rest).abs() < BRAKING_SNAP {
                        *x = rest;
                    }
                }
            }
        }
        let mut v = std::mem::take(&mut self.v_scratch);
        self.fill_v(&mut v[..nv]);
        self.out.limiting_pair = self
            .dampers
            .active_at(&v[..nv], 1e-6)
            .and_then(|k| self.dampers.pair(k))
            .and_then(|(tag, _)| {
                let c = self.collision.as_ref()?;
                c.ws.proximities().get(tag).map(|p| p.pair)
            });
        self.out.cost_terms = self.cost_at(&v[..nv]);
        self.v_scratch = v;
        status
    }

    /// The program whose solution the tick uses: `fallback` after a numerical failure.
    fn solved_program(&self) -> &ConicProblem {
        if self.used_fallback {
            &self.fallback
        } else {
            &self.problem
        }
    }

    /// [`Self::solved_program`], mutable.
    fn solved_program_mut(&mut self) -> &mut ConicProblem {
        if self.used_fallback {
            &mut self.fallback
        } else {
            &mut self.problem
        }
    }

    /// Solves the tick's program again after its data changed (the damper rows): the one
    /// solved last, falling back to the program without barriers on a numerical failure
    /// as the first solve does.
    fn resolve(
        &mut self,
        q: &[f64],
        base_target: Option<[f64; 3]>,
    ) -> (TickStatus, u32, std::time::Duration) {
        let fallback = self.used_fallback;
        let (mut status, mut iterations, mut time) = self.fill_and_solve(q, base_target, fallback);
        if fallback {
            if status.is_ok() {
                status = TickStatus::SolvedWithoutBarriers;
            }
        } else if matches!(
            status,
            TickStatus::NumericalError | TickStatus::IterationLimit
        ) {
            let (s, i, t) = self.fill_and_solve(q, base_target, true);
            iterations += i;
            time += t;
            if s.is_ok() {
                status = TickStatus::SolvedWithoutBarriers;
                self.used_fallback = true;
            }
        }
        (status, iterations, time)
    }

    /// Makes `problem` the program with room for `rows` damper rows: the small one when
    /// they fit it, else the full one (rebuilt first if its barriers are not the current
    /// ones).
    fn select_program(&mut self, rows: usize) {
        let small = rows <= SMALL_PROGRAM_ROWS;
        let is_small = self.problem.layout.dampers <= SMALL_PROGRAM_ROWS;
        if small == is_small && rows <= self.problem.layout.dampers {
            return;
        }
        std::mem::swap(&mut self.problem, &mut self.problem_alt);
        if self.problem.layout.barriers != self.problem_alt.layout.barriers {
            self.problem = ConicProblem::new(
                &self.chain,
                &self.params,
                &self.problem_alt.layout.barriers,
                self.problem.layout.dampers,
            );
        }
    }

    /// Fills the program (`fallback`: the one without barriers) with this tick's data and
    /// solves it.
    fn fill_and_solve(
        &mut self,
        q: &[f64],
        base_target: Option<[f64; 3]>,
        fallback: bool,
    ) -> (TickStatus, u32, std::time::Duration) {
        let data = TickData {
            jacobian: if self.goal_frame_rows {
                &self.goal_frame_jacobian
            } else {
                self.ext.matrix()
            },
            weights: self.tracking_weights,
            error: &self.tracked_error,
            q,
            goal_xy: self.goal_xy,
            posture: &self.posture_target,
            posture_weight: self.posture_weight,
            base_target,
            bounds: &self.bounds,
            damping: self.damping,
            braking: self.braking,
            tracking_scale: self.tracking_scale,
            dampers: &self.dampers,
        };
        let problem = if fallback {
            &mut self.fallback
        } else {
            &mut self.problem
        };
        problem.fill(&self.limits, &self.params, &data);
        let solved = problem.solve();
        self.out.solver_fallbacks += u32::from(problem.fell_back());
        solved
    }

    fn fill_v(&self, v: &mut [f64]) {
        let n = self.chain.dof();
        v[..n].copy_from_slice(&self.out.joint_velocities);
        for (k, var) in self.problem.layout.base_vars.iter().enumerate() {
            if let Some(var) = var {
                v[*var] = self.out.base_velocity[k];
            }
        }
    }

    /// The terms of eq. (4) at the last tick's data for the decision vector `v`
    /// (`[q̇ (chain order), base velocities as laid out]`, see
    /// [`Self::decision_dof`]); `+∞` terms when `v` leaves a barrier's domain.
    pub fn cost_at(&self, v: &[f64]) -> CostTerms {
        let p = &self.params;
        let layout = &self.problem.layout;
        let dt = p.dt();
        let j = self.tracking_jacobian();
        let tracking = if self.braking {
            0.0
        } else {
            self.tracking_scale
        };
        let w6 = self.tracking_weights.map(|w| w * tracking);
        let mut t = CostTerms::default();
        for k in 0..6 {
            let mut jv = 0.0;
            for (c, vc) in v.iter().enumerate().take(layout.nv) {
                jv += j[(k, c)] * vc;
            }
            let r = self.tracked_error[k] - jv * dt;
            t.tracking += w6[k] * r * r;
        }
        let base_damping = p.damping.min(self.damping);
        t.damping = dt
            * dt
            * v.iter()
                .enumerate()
                .map(|(i, x)| if i < layout.n { self.damping } else { base_damping } * x * x)
                .sum::<f64>();
        if self.posture_weight > 0.0 {
            t.posture = self.posture_weight
                * (0..layout.n)
                    .map(|i| (self.q_last[i] + v[i] * dt - self.posture_target[i]).powi(2))
                    .sum::<f64>();
            if let Some(target) = self.base_target {
                for (var, goal) in layout.base_vars.iter().zip(target) {
                    if let Some(var) = var {
                        t.posture += self.posture_weight * (v[*var] * dt - goal).powi(2);
                    }
                }
            }
        }
        t.velocity_weights = v
            .iter()
            .enumerate()
            .map(|(i, x)| velocity_weight(layout, p, i) * x.abs())
            .sum();
        for &jj in &self.limited {
            let lim = self.limits[jj];
            let qe =
                self.q_last[jj].clamp(lim.lower + LIMIT_CLEARANCE, lim.upper - LIMIT_CLEARANCE);
            let (lo, hi) = zone(p, jj, self.q_last[jj]);
            if self.braking {
                continue;
            }
            let barrier = |s: f64, width: f64| {
                if s <= 0.0 {
                    return f64::INFINITY;
                }
                let smooth = if p.joint_limit_barrier_smooth {
                    p.joint_limit_lambda * s / width.max(LIMIT_CLEARANCE)
                } else {
                    0.0
                };
                -p.joint_limit_lambda * s.ln() + smooth + p.joint_limit_beta
            };
            if lo {
                t.joint_limits += barrier(
                    qe - lim.lower + dt * v[jj],
                    p.joint_repulsion_low[jj] - lim.lower,
                );
            }
            if hi {
                t.joint_limits += barrier(
                    lim.upper - qe - dt * v[jj],
                    lim.upper - p.joint_repulsion_high[jj],
                );
            }
        }
        if layout.heading && !self.braking {
            let (g0, g) = heading_linearisation(p, self.goal_xy);
            let mut gamma = g0;
            for (k, var) in layout.base_vars.iter().enumerate() {
                if let Some(var) = var {
                    gamma += g[k] * v[*var];
                }
            }
            let domain = heading_domain(layout, g0, &g, &self.bounds);
            t.heading = if gamma.abs() < domain {
                -p.heading_lambda * (domain - gamma.abs()).ln() + p.heading_beta
            } else {
                f64::INFINITY
            };
        }
        t.total =
            t.tracking + t.damping + t.posture + t.velocity_weights + t.joint_limits + t.heading;
        t
    }

    /// The scene obstacles (base frame), to be refreshed before each tick: an obstacle
    /// fixed in the world moves in the base frame as the base drives. Empty without a
    /// collision model ([`Self::with_collision_model`]): nothing is checked then.
    pub fn obstacles_mut(&mut self) -> Option<&mut Vec<Obstacle>> {
        self.collision.as_mut().map(|c| &mut c.obstacles)
    }

    /// The scene obstacles of the last tick.
    pub fn obstacles(&self) -> &[Obstacle] {
        self.collision.as_ref().map_or(&[], |c| &c.obstacles)
    }

    /// The collision model, when the controller avoids collisions.
    pub fn collision_model(&self) -> Option<&CollisionModel> {
        self.collision.as_ref().map(|c| &c.model)
    }

    /// The passive joints the collision model places bodies by (a head, fingers past
    /// the tip, a second arm: [`CollisionModel::passive_joints`]); empty without one.
    pub fn passive_joints(&self) -> &[PassiveJoint] {
        self.collision
            .as_ref()
            .map_or(&[], |c| c.model.passive_joints())
    }

    /// The passive joints' positions the collision bodies are placed at (rad or m,
    /// [`Self::passive_joints`] order, clamped; mimic joints as of the last tick); empty
    /// without a collision model.
    pub fn passive_positions(&self) -> &[f64] {
        self.collision
            .as_ref()
            .map_or(&[], |c| c.ws.passive_positions())
    }

    /// The passive joints' positions (rad or m, [`Self::passive_joints`] order) for the
    /// ticks from now on, e.g. as measured on `joint_states` before each tick: their
    /// bodies are placed there (clamped into the limits), and move with the robot, not
    /// by the command. Call it before [`Self::tick`]; until then each joint is at its
    /// default (0 clamped into its limits). Allocates nothing. Errors, keeping the
    /// positions, for a wrong length or a non-finite value; without a collision model
    /// only an empty slice is accepted.
    pub fn set_passive_positions(&mut self, positions: &[f64]) -> Result<(), KinematicsError> {
        let Some(c) = self.collision.as_mut() else {
            return if positions.is_empty() {
                Ok(())
            } else {
                Err(KinematicsError::SizeMismatch {
                    what: "passive joint positions",
                    given: positions.len(),
                    required: 0,
                })
            };
        };
        c.ws.set_passive_positions(&c.model, positions)?;
        c.ahead_ws.set_passive_positions(&c.model, positions)
    }

    /// The names of a pair reported in [`TickOutput::closest_pair`] or
    /// [`TickOutput::limiting_pair`]: links, or link and obstacle.
    pub fn pair_names(&self, pair: PairKind) -> Option<(&str, &str)> {
        let c = self.collision.as_ref()?;
        let probe = crate::kinematics::Proximity {
            pair,
            distance: 0.0,
            point_a: Default::default(),
            point_b: Default::default(),
            normal: Default::default(),
        };
        Some(probe.names(&c.model, &c.obstacles))
    }

    /// The posture target (rad or m per joint) and its weight μ used by the last tick
    /// (an IK plan with `ik_posture_weight`, or the fixed `posture`).
    pub fn posture_target(&self) -> (&[f64], f64) {
        (&self.posture_target, self.posture_weight)
    }

    /// The result of the last tick.
    pub fn output(&self) -> &TickOutput {
        &self.out
    }

    /// The chain the controller drives.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The parameters in use.
    pub fn params(&self) -> &ControlParams {
        &self.params
    }

    /// Number of decision velocities: n arm joints + base components (3 omni, 2 differential `[ẋ, θ̇]`, 0 arm mode).
    pub fn decision_dof(&self) -> usize {
        self.problem.layout.nv
    }

    /// `J_ext` of the last tick (6 × [`Self::decision_dof`], base frame, `[linear; angular]`).
    pub fn extended_jacobian(&self) -> &Matrix6xX<f64> {
        self.ext.matrix()
    }

    /// The Jacobian of the last tick's tracking term: [`Self::extended_jacobian`], with
    /// its angular rows about the goal frame's axes on a pose tick whose `goal_axes`
    /// constrain one or two rotation axes (the frame of [`Self::tracked_error`]).
    pub fn tracking_jacobian(&self) -> &Matrix6xX<f64> {
        if self.goal_frame_rows {
            &self.goal_frame_jacobian
        } else {
            self.ext.matrix()
        }
    }

    /// The weights of the six components of the last tick's tracking term (0 for the
    /// components `goal_axes` leaves free on a pose tick).
    pub fn tracking_weights(&self) -> [f64; 6] {
        self.tracking_weights
    }

    /// The pose error tracked in the last tick (after clamping to the speed limits), m and
    /// rad: `[position (base frame); rotation]`, on the constrained components of
    /// `goal_axes` (the others 0), the rotation about the goal frame's axes when one or
    /// two rotation axes are constrained.
    pub fn tracked_error(&self) -> &[f64; 6] {
        &self.tracked_error
    }

    /// The hard velocity bounds `(lo, hi)` of each decision variable in the last tick
    /// (parameter bounds; outward motion closed for a joint at or beyond a limit and
    /// limited to what can still brake before it; base bounds 0 while an arm-only IK plan
    /// is followed without base acceleration limits).
    pub fn velocity_bounds(&self) -> Vec<(f64, f64)> {
        self.bounds.iter().map(|b| (b.lo, b.hi)).collect()
    }

    /// The acceleration box `(l, u)` of each decision variable in the last tick:
    /// `[v_prev − aΔt, v_prev + aΔt]` moved inside the hard bounds; `None` for a
    /// variable without an acceleration limit.
    pub fn acceleration_bounds(&self) -> Vec<Option<(f64, f64)>> {
        self.bounds
            .iter()
            .map(|b| b.accel.map(|(l, u, _)| (l, u)))
            .collect()
    }

    /// The last tick's program (the one its command came from) solved again by both
    /// solvers, Clarabel at tolerance `tol` with at most `max_iter` iterations, the dense
    /// solver at `dense_tol` (see [`SolverComparison`]); `None` before a tick that
    /// reached the solver. Allocates; for checks. The command already given is not changed.
    pub fn compare_solvers(
        &mut self,
        tol: f64,
        dense_tol: f64,
        max_iter: u32,
    ) -> Option<SolverComparison> {
        if self.out.iterations == 0 {
            return None;
        }
        Some(
            self.solved_program_mut()
                .compare_solvers(tol, dense_tol, max_iter),
        )
    }

    /// A copy of the last tick's conic program and Clarabel's solution (allocates; for
    /// checks): the barrier-free program after a [`TickStatus::SolvedWithoutBarriers`] tick.
    pub fn conic_snapshot(&self) -> Option<ConicSnapshot> {
        let problem = self.solved_program();
        let (x, z, s) = problem.solution()?;
        let triplets = |m: &clarabel::algebra::CscMatrix<f64>| {
            let mut t = Vec::with_capacity(m.nzval.len());
            for c in 0..m.n {
                for k in m.colptr[c]..m.colptr[c + 1] {
                    t.push((m.rowval[k], c, m.nzval[k]));
                }
            }
            t
        };
        let dt = self.params.dt();
        Some(ConicSnapshot {
            nx: problem.layout.nx,
            m: problem.layout.m,
            p: triplets(&problem.p),
            q: problem.q.clone(),
            a: triplets(&problem.a),
            b: problem.b.clone(),
            n_nonneg: problem.layout.n_lin,
            n_exp: problem.cones.len() - 1,
            x: x.to_vec(),
            z: z.to_vec(),
            s: s.to_vec(),
            kappa: 1.0 / (dt * dt),
        })
    }
}

/// The pose error of `current` against `goal` (base frame) on `params.goal_axes`: the
/// error `[position; rotation]` (see [`Controller::tracked_error`] for the frames), the
/// norms of its position and rotation parts (m, rad or the quaternion form's units), and
/// the constrained rotation angle (rad). With every axis it is [`pose_error`]'s.
fn goal_error(
    params: &ControlParams,
    goal: &Isometry3<f64>,
    current: &Isometry3<f64>,
) -> ([f64; 6], f64, f64, f64) {
    let axes = params.goal_axes;
    let (e, angle) = if axes.is_all() {
        pose_error(goal, current, params.orientation_error)
    } else {
        let a = axes.pose_error(goal, current);
        let mut e = a.error;
        if params.orientation_error == super::OrientationErrorKind::Quaternion && a.angle > 1e-12 {
            // 2 sin(θ/2)·axis instead of θ·axis, as for a full pose.
            let scale = 2.0 * (0.5 * a.angle).sin() / a.angle;
            e[3..].iter_mut().for_each(|w| *w *= scale);
        }
        (e, a.angle)
    };
    let pos_norm = (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt();
    let rot_norm = (e[3] * e[3] + e[4] * e[4] + e[5] * e[5]).sqrt();
    (e, pos_norm, rot_norm, angle)
}

/// Whether every barrier cone stays in the program (`solver_fixed_structure`, and always
/// with the dense solver: no tick rebuilds the program, so none allocates).
fn fixed_structure(params: &ControlParams) -> bool {
    params.solver_fixed_structure || params.solver == SolverKind::Dense
}

/// Whether joint `j` at `q` keeps (or gets) its low / high barrier cone: inside its
/// repulsion zone, or — when the cone is `present` already — less than
/// [`ZONE_HYSTERESIS`] of the zone's width outside it. Outside the zone the cone's slope
/// is the negligible `barrier_inactive_lambda`, so keeping it changes the command by
/// nothing measurable, while a joint hovering at the zone's edge (encoder noise, a goal
/// beyond reach) no longer rebuilds the program on every crossing.
fn zone_with_hysteresis(
    params: &ControlParams,
    limits: &[PositionLimits],
    present: &[(usize, bool)],
    j: usize,
    q: f64,
) -> (bool, bool) {
    let (lo, hi) = zone(params, j, q);
    let lim = limits[j];
    let (lo_edge, hi_edge) = (
        params.joint_repulsion_low[j],
        params.joint_repulsion_high[j],
    );
    let lo_band = ZONE_HYSTERESIS * (lo_edge - lim.lower);
    let hi_band = ZONE_HYSTERESIS * (lim.upper - hi_edge);
    (
        lo || (present.contains(&(j, false)) && q < lo_edge + lo_band),
        hi || (present.contains(&(j, true)) && q > hi_edge - hi_band),
    )
}

/// The barrier cones `(joint, high side?)` of the joints in a repulsion zone at `q`.
fn active_barriers(params: &ControlParams, limited: &[usize], q: &[f64]) -> Vec<(usize, bool)> {
    let mut v = Vec::new();
    for &j in limited {
        let (lo, hi) = zone(params, j, q[j]);
        if lo {
            v.push((j, false));
        }
        if hi {
            v.push((j, true));
        }
    }
    v
}

impl Collision {
    /// Whether the arm at `arm` (and the base displaced by `base`, a whole-body plan)
    /// keeps every checked pair at least `d_safe` apart (m).
    fn clears(
        &mut self,
        arm: &[f64],
        base: Option<[f64; 3]>,
        d_safe: f64,
        self_pairs: bool,
    ) -> bool {
        // Seen from the planned base pose: `new_base_T_old_base`.
        let new_t_old = planar_pose(base.unwrap_or([0.0; 3])).inverse();
        let new_t_old = nalgebra::IsometryMatrix3::from_parts(
            new_t_old.translation,
            new_t_old.rotation.to_rotation_matrix(),
        );
        self.ws
            .is_clear(
                &self.model,
                arm,
                &self.obstacles,
                &new_t_old,
                d_safe,
                self_pairs,
            )
            .unwrap_or(false)
    }
}
