//! [`Controller`]: the chain, its workspace and the cached conic program; one `tick` per period.

use std::time::Instant;

use nalgebra::{Isometry3, Matrix6xX, Translation3, UnitQuaternion};

use super::pose_error::{is_valid_pose, pose_error};
use super::posture::PosturePlanner;
use super::problem::{
    ConicProblem, LIMIT_CLEARANCE, Layout, TickData, heading_linearisation, variable_bounds,
    velocity_weight, zone,
};
use super::{ControlError, ControlParams, CostTerms, Mode, TickInput, TickOutput, TickStatus};
use crate::kinematics::{ChainWorkspace, ExtendedJacobian, compute_jacobian};
use crate::model::{BaseKind, Chain, PositionLimits};

/// The whole-body velocity controller of one chain (root = the mobile base frame).
///
/// Built once from a [`Chain`] and [`ControlParams`]; [`Controller::tick`] then turns
/// joint positions and a goal pose (base frame) into joint and base velocities,
/// solving the conic program of the module docs with Clarabel. The program's data are
/// updated in place each tick; its structure changes (and the solver is rebuilt) only on
/// ticks where the set of joints inside their repulsion zones changes (never with
/// `solver_fixed_structure`).
#[derive(Debug)]
pub struct Controller {
    chain: Chain,
    params: ControlParams,
    limits: Vec<PositionLimits>,
    ws: ChainWorkspace,
    ext: ExtendedJacobian,
    problem: ConicProblem,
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
        let barriers = if params.solver_fixed_structure {
            all.clone()
        } else {
            active_barriers(&params, &limited, &q0)
        };
        let problem = ConicProblem::new(&chain, &params, &barriers);
        let planner = PosturePlanner::new(&chain, &params);
        let fallback = ConicProblem::without_barriers(&chain, &params);
        let mut c = Self {
            fallback,
            used_fallback: false,
            planner,
            posture_target: params.posture.clone(),
            posture_weight: params.posture_weight,
            out: TickOutput::new(n),
            q_last: q0.clone(),
            chain,
            params,
            limits,
            ws,
            ext,
            problem,
            tracked_error: [0.0; 6],
            goal_xy: [1.0, 0.0],
            limited,
            barriers: Vec::with_capacity(all.len()),
        };
        let (pose, jac) = compute_jacobian(&c.chain, &mut c.ws, &q0)?;
        let p = pose.translation.vector;
        c.ext.update(jac, &p)?;
        let err = [0.0; 6];
        let data = TickData {
            jacobian: c.ext.matrix(),
            error: &err,
            q: &q0,
            goal_xy: [p.x, p.y],
            posture: &c.posture_target,
            posture_weight: c.posture_weight,
            base_locked: false,
            base_target: None,
        };
        c.problem.fill(&c.limits, &c.params, &data);
        c.problem.build_solver().map_err(ControlError::Solver)?;
        Ok(c)
    }

    /// One control tick.
    ///
    /// * `q`: joint positions in chain order (rad or m);
    /// * `goal`: the goal pose of the end effector in the base (chain root) frame;
    /// * `ee_override`: the current end-effector pose in the base frame when measured
    ///   from outside (e.g. an end-effector marker); `None` uses FK at `q`. The Jacobian
    ///   always comes from `q`.
    ///
    /// Never panics: bad inputs and solver failures give a zero command and an error
    /// [`TickStatus`]. Allocates nothing in kinematics or in the problem data; a rebuild
    /// (see [`Controller`]) allocates, and Clarabel's solve may allocate a little internally.
    pub fn tick(
        &mut self,
        q: &[f64],
        goal: &Isometry3<f64>,
        ee_override: Option<&Isometry3<f64>>,
    ) -> &TickOutput {
        let start = Instant::now();
        let status = self.tick_inner(q, goal, ee_override);
        if status.is_ok() {
            self.out.status = status;
        } else {
            self.out.zero_command(status);
        }
        self.out.tick_time = start.elapsed();
        &self.out
    }

    fn tick_inner(
        &mut self,
        q: &[f64],
        goal: &Isometry3<f64>,
        ee_override: Option<&Isometry3<f64>>,
    ) -> TickStatus {
        let n = self.chain.dof();
        self.out.cost_terms = CostTerms::default();
        self.out.iterations = 0;
        self.out.solve_time = Default::default();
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
        if !is_valid_pose(goal) {
            return TickStatus::NonFiniteInput {
                input: TickInput::Goal,
            };
        }
        if let Some(ee) = ee_override {
            if !is_valid_pose(ee) {
                return TickStatus::NonFiniteInput {
                    input: TickInput::EndEffector,
                };
            }
        }
        let Ok((pose, jac)) = compute_jacobian(&self.chain, &mut self.ws, q) else {
            return TickStatus::NonFiniteInput {
                input: TickInput::JointPositions,
            };
        };
        let p = pose.translation.vector;
        let fk = Isometry3::from_parts(
            Translation3::from(p),
            UnitQuaternion::from_rotation_matrix(&pose.rotation),
        );
        if self.ext.update(jac, &p).is_err() {
            return TickStatus::SolverSetupFailed;
        }
        let current = ee_override.unwrap_or(&fk);
        let (e, angle) = pose_error(goal, current, self.params.orientation_error);
        self.out.pose_error = e;
        let pos_norm = (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt();
        let rot_norm = (e[3] * e[3] + e[4] * e[4] + e[5] * e[5]).sqrt();
        self.out.position_error_norm = pos_norm;
        self.out.orientation_error_norm = angle;
        self.out.within_tolerance = pos_norm <= self.params.position_tolerance
            && angle <= self.params.orientation_tolerance;

        // The error tracked this tick, clamped to what the end effector may do in Δt.
        let dt = self.params.dt();
        let sp = (self.params.max_linear_speed * dt / pos_norm.max(1e-300)).min(1.0);
        let sr = (self.params.max_angular_speed * dt / rot_norm.max(1e-300)).min(1.0);
        for k in 0..3 {
            self.tracked_error[k] = e[k] * sp;
            self.tracked_error[k + 3] = e[k + 3] * sr;
        }
        let gt = goal.translation.vector;
        self.goal_xy = [gt.x, gt.y];
        self.out.heading_deg = if self.params.mode == Mode::ArmBase {
            heading_linearisation(&self.params, self.goal_xy).0
        } else {
            0.0
        };
        self.q_last.copy_from_slice(q);
        let (target, weight) = self
            .planner
            .update(&self.params, q, goal, (pos_norm, angle));
        self.posture_target.copy_from_slice(target);
        self.posture_weight = weight;
        if !self.params.solver_fixed_structure {
            self.barriers.clear();
            for &j in &self.limited {
                let (lo, hi) = zone(&self.params, j, q[j]);
                if lo {
                    self.barriers.push((j, false));
                }
                if hi {
                    self.barriers.push((j, true));
                }
            }
            if self.barriers != self.problem.layout.barriers {
                // The set of joints in their repulsion zones changed: new structure.
                self.problem = ConicProblem::new(&self.chain, &self.params, &self.barriers);
            }
        }

        let data = TickData {
            jacobian: self.ext.matrix(),
            error: &self.tracked_error,
            q,
            goal_xy: self.goal_xy,
            posture: &self.posture_target,
            posture_weight: self.posture_weight,
            // An arm-only plan reaches the goal with the arm alone: the base waits
            // meanwhile; a whole-body plan pulls the base toward its planned pose.
            base_locked: self.planner.locks_base(),
            base_target: self.planner.base_target(),
        };
        self.problem.fill(&self.limits, &self.params, &data);
        let (mut status, mut iterations, mut solve_time) = self.problem.solve();
        self.used_fallback = false;
        if matches!(
            status,
            TickStatus::NumericalError | TickStatus::IterationLimit
        ) {
            // Near-degenerate barrier cones (a joint a hair from its limit) can defeat the
            // interior-point method; the bounds alone still keep the joints inside.
            self.fallback.fill(&self.limits, &self.params, &data);
            let (s, i, t) = self.fallback.solve();
            iterations += i;
            solve_time += t;
            if s.is_ok() {
                status = TickStatus::SolvedWithoutBarriers;
                self.used_fallback = true;
            }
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
        let nv = problem.layout.nv;
        if x[..nv].iter().any(|v| !v.is_finite()) {
            return TickStatus::NonFiniteSolution;
        }
        // Copy out, clamped to the bounds (they hold at the solution up to the tolerance).
        let layout = &self.problem.layout;
        for (i, (out, xi)) in self
            .out
            .joint_velocities
            .iter_mut()
            .zip(&x[..n])
            .enumerate()
        {
            let (lo, hi) = variable_bounds(
                layout,
                &self.params,
                &self.limits,
                q,
                i,
                self.planner.locks_base(),
            );
            *out = xi.clamp(lo, hi);
        }
        self.out.base_velocity = [0.0; 3];
        for (k, var) in layout.base_vars.iter().enumerate() {
            if let Some(var) = var {
                let (lo, hi) = variable_bounds(
                    layout,
                    &self.params,
                    &self.limits,
                    q,
                    *var,
                    self.planner.locks_base(),
                );
                self.out.base_velocity[k] = x[*var].clamp(lo, hi);
            }
        }
        self.out.cost_terms = self.cost_of_output();
        status
    }

    /// Eq. (4) at the last tick's data for the command currently in [`Self::output`].
    fn cost_of_output(&self) -> CostTerms {
        let mut v = [0.0; 16];
        let nv = self.problem.layout.nv;
        if nv <= v.len() {
            self.fill_v(&mut v[..nv]);
            self.cost_at(&v[..nv])
        } else {
            let mut v = vec![0.0; nv];
            self.fill_v(&mut v);
            self.cost_at(&v)
        }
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
        let j = self.ext.matrix();
        let w6 = p.pose_error_weights();
        let mut t = CostTerms::default();
        for k in 0..6 {
            let mut jv = 0.0;
            for (c, vc) in v.iter().enumerate().take(layout.nv) {
                jv += j[(k, c)] * vc;
            }
            let r = self.tracked_error[k] - jv * dt;
            t.tracking += w6[k] * r * r;
        }
        t.damping = p.damping * dt * dt * v.iter().map(|x| x * x).sum::<f64>();
        if self.posture_weight > 0.0 {
            t.posture = self.posture_weight
                * (0..layout.n)
                    .map(|i| (self.q_last[i] + v[i] * dt - self.posture_target[i]).powi(2))
                    .sum::<f64>();
            if let Some(target) = self.planner.base_target() {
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
            let barrier = |s: f64| {
                if s > 0.0 {
                    -p.joint_limit_lambda * s.ln() + p.joint_limit_beta
                } else {
                    f64::INFINITY
                }
            };
            if lo {
                t.joint_limits += barrier(qe - lim.lower + dt * v[jj]);
            }
            if hi {
                t.joint_limits += barrier(lim.upper - qe - dt * v[jj]);
            }
        }
        if layout.heading {
            let (g0, g) = heading_linearisation(p, self.goal_xy);
            let mut gamma = g0;
            for (k, var) in layout.base_vars.iter().enumerate() {
                if let Some(var) = var {
                    gamma += g[k] * v[*var];
                }
            }
            t.heading = if gamma.abs() < 180.0 {
                -p.heading_lambda * (180.0 - gamma.abs()).ln() + p.heading_beta
            } else {
                f64::INFINITY
            };
        }
        t.total =
            t.tracking + t.damping + t.posture + t.velocity_weights + t.joint_limits + t.heading;
        t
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

    /// The pose error tracked in the last tick (after clamping to the speed limits), m and rad.
    pub fn tracked_error(&self) -> &[f64; 6] {
        &self.tracked_error
    }

    /// The velocity bounds `(lo, hi)` of each decision variable at joint positions `q`
    /// (parameter bounds; outward motion closed for a joint at or beyond a limit; base
    /// bounds 0 while an arm-only IK plan is followed).
    /// `q` must have one value per joint.
    pub fn velocity_bounds(&self, q: &[f64]) -> Vec<(f64, f64)> {
        (0..self.problem.layout.nv)
            .map(|i| {
                variable_bounds(
                    &self.problem.layout,
                    &self.params,
                    &self.limits,
                    q,
                    i,
                    self.planner.locks_base(),
                )
            })
            .collect()
    }

    /// A copy of the last tick's conic program and Clarabel's solution (allocates; for
    /// checks): the barrier-free program after a [`TickStatus::SolvedWithoutBarriers`] tick.
    pub fn conic_snapshot(&self) -> Option<ConicSnapshot> {
        let problem = if self.used_fallback {
            &self.fallback
        } else {
            &self.problem
        };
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
