//! The conic program of one tick, in Clarabel's standard form, built once and
//! refilled each tick (see the module docs of [`super`] for the maths).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::Matrix6xX;

use super::{ControlParams, Mode, TickStatus};
use crate::model::{BaseKind, Chain};

/// Clearance (rad or m) kept between a joint position and its limit when the log
/// barrier's argument is formed: positions closer than this (or outside the limits,
/// a bad encoder) are treated as being this far inside, and the joint may then only
/// move inwards.
pub const LIMIT_CLEARANCE: f64 = 1e-4;
/// The linearised heading angle's offset γ₀ is clamped to ±this (degrees) so that the
/// barrier's domain `|γ| < 180` contains `v = 0`.
pub(crate) const MAX_HEADING_DEG: f64 = 179.0;

/// Where each variable and constraint lives.
#[derive(Debug, Clone)]
pub(crate) struct Layout {
    /// Arm joints.
    pub n: usize,
    /// Velocity variables `v` (arm + base).
    pub nv: usize,
    /// Variable index of ḃx, ḃy, ḃθ, when present.
    pub base_vars: [Option<usize>; 3],
    /// Variables with a nonzero L1 weight: each has an epigraph variable `a`.
    pub l1: Vec<usize>,
    /// The joint-limit barrier cones present: (joint, high side?).
    pub barriers: Vec<(usize, bool)>,
    /// Whether the heading barrier is present (arm_base mode).
    pub heading: bool,
    /// First L1 epigraph variable `a` (`a_k ≥ |v_{l1[k]}|`).
    pub a0: usize,
    /// First barrier epigraph variable `t` (one per entry of `barriers`).
    pub t0: usize,
    /// Heading epigraph variables `h ≥ |γ|`, `t_b ≥ −ln(180 − h)`.
    pub h: usize,
    /// See `h`.
    pub tb: usize,
    /// Number of variables.
    pub nx: usize,
    /// Rows of the nonnegative cone.
    pub n_lin: usize,
    /// All rows.
    pub m: usize,
}

impl Layout {
    /// The layout for `chain`, with barrier cones for `barriers` ((joint, high side?) pairs).
    pub fn new(chain: &Chain, params: &ControlParams, barriers: &[(usize, bool)]) -> Self {
        Self::with_heading(chain, params, barriers, params.mode == Mode::ArmBase)
    }

    /// As [`Self::new`], with the heading barrier present or not.
    fn with_heading(
        chain: &Chain,
        params: &ControlParams,
        barriers: &[(usize, bool)],
        heading: bool,
    ) -> Self {
        let n = chain.dof();
        let nb = params.base_dof();
        let nv = n + nb;
        let base_vars = match (params.mode, params.base_kind) {
            (Mode::Arm, _) | (_, BaseKind::None) => [None; 3],
            (Mode::ArmBase, BaseKind::Omnidirectional) => [Some(n), Some(n + 1), Some(n + 2)],
            (Mode::ArmBase, BaseKind::Differential) => [Some(n), None, Some(n + 1)],
        };
        let mut layout = Self {
            n,
            nv,
            base_vars,
            l1: Vec::new(),
            barriers: barriers.to_vec(),
            heading,
            a0: nv,
            t0: 0,
            h: 0,
            tb: 0,
            nx: 0,
            n_lin: 0,
            m: 0,
        };
        layout.l1 = (0..nv)
            .filter(|&i| velocity_weight(&layout, params, i) > 0.0)
            .collect();
        let nl1 = layout.l1.len();
        layout.t0 = nv + nl1;
        layout.h = layout.t0 + barriers.len();
        layout.tb = layout.h + 1;
        layout.nx = if layout.heading {
            layout.tb + 1
        } else {
            layout.h
        };
        layout.n_lin = 2 * nv + 3 * nl1 + if layout.heading { 2 } else { 0 };
        layout.m = layout.n_lin + 3 * (barriers.len() + usize::from(layout.heading));
        layout
    }

    /// Every barrier cone of `chain`: both sides of each joint with finite limits.
    pub fn all_barriers(chain: &Chain) -> Vec<(usize, bool)> {
        chain
            .position_limits()
            .iter()
            .enumerate()
            .filter(|(_, l)| l.lower.is_finite() && l.upper.is_finite())
            .flat_map(|(i, _)| [(i, false), (i, true)])
            .collect()
    }

    /// Row of the heading rows (`h ≥ ±γ`).
    fn heading_row(&self) -> usize {
        2 * self.nv + 3 * self.l1.len()
    }

    /// Row of the first component of exponential cone `k` (joint cones first, low then high).
    fn cone_row(&self, k: usize) -> usize {
        self.n_lin + 3 * k
    }
}

/// `min ½xᵀPx + qᵀx  s.t.  Ax + s = b, s ∈ K` with the Clarabel solver that solves it.
pub(crate) struct ConicProblem {
    pub layout: Layout,
    /// Upper triangle of P; only the dense v-block has entries.
    pub p: CscMatrix<f64>,
    pub q: Vec<f64>,
    pub a: CscMatrix<f64>,
    pub b: Vec<f64>,
    pub cones: Vec<SupportedConeT<f64>>,
    settings: DefaultSettings<f64>,
    solver: Option<DefaultSolver<f64>>,
    reuse: bool,
    /// nzval indices of the heading rows' coefficients, per base component: (row +, row −).
    heading_nz: [Option<(usize, usize)>; 3],
}

impl std::fmt::Debug for ConicProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ConicProblem")
            .field("layout", &self.layout)
            .field("reuse", &self.reuse)
            .finish_non_exhaustive()
    }
}

/// The data of one tick the program is filled from (all in the base frame).
pub(crate) struct TickData<'a> {
    /// `J_ext` (6 × nv).
    pub jacobian: &'a Matrix6xX<f64>,
    /// The (clamped) pose error tracked this tick.
    pub error: &'a [f64; 6],
    /// Joint positions.
    pub q: &'a [f64],
    /// Goal position x, y (m), for the heading barrier.
    pub goal_xy: [f64; 2],
    /// The posture target (rad or m per arm joint) and its weight μ this tick.
    pub posture: &'a [f64],
    /// Weight μ of the posture term this tick.
    pub posture_weight: f64,
    /// Base velocities bounded to 0 this tick (an arm-only IK plan is being followed).
    pub base_locked: bool,
    /// A whole-body IK plan's base displacement `[x, y, θ]` still to go (base frame),
    /// pulled toward with `posture_weight`: `μ‖ḃΔt − d‖²` per base variable.
    pub base_target: Option<[f64; 3]>,
}

/// Heading linearisation: `γ(v) ≈ γ₀ + gᵀ[ḃx, ḃy, ḃθ]` (degrees).
pub(crate) fn heading_linearisation(params: &ControlParams, goal_xy: [f64; 2]) -> (f64, [f64; 3]) {
    let [x, y] = goal_xy;
    let dt = params.dt();
    let deg = 180.0 / std::f64::consts::PI;
    let gamma0 = (y.atan2(x) * deg).clamp(-MAX_HEADING_DEG, MAX_HEADING_DEG);
    let r2 = (x * x + y * y).max(params.heading_min_distance.powi(2));
    (gamma0, [deg * dt * y / r2, -deg * dt * x / r2, -deg * dt])
}

/// Velocity bounds of variable `i` at positions `q`: the parameter bounds, with the
/// outward direction closed for a joint at (or beyond) a limit.
pub(crate) fn variable_bounds(
    layout: &Layout,
    params: &ControlParams,
    limits: &[crate::model::PositionLimits],
    q: &[f64],
    i: usize,
    base_locked: bool,
) -> (f64, f64) {
    if i < layout.n {
        let dt = params.dt();
        let (mut lo, mut hi) = (params.joint_velocity_min[i], params.joint_velocity_max[i]);
        let l = limits[i];
        // The next position stays at least LIMIT_CLEARANCE inside the limits; a joint
        // already closer (or outside) may only move inwards.
        lo = lo.max((l.lower + LIMIT_CLEARANCE - q[i]) / dt).min(0.0);
        hi = hi.min((l.upper - LIMIT_CLEARANCE - q[i]) / dt).max(0.0);
        (lo, hi)
    } else if base_locked {
        (0.0, 0.0)
    } else {
        nominal_bounds(layout, params, i)
    }
}

/// The nominal bounds of variable `i` (no limit adjustment): `(lo, hi)`.
fn nominal_bounds(layout: &Layout, params: &ControlParams, i: usize) -> (f64, f64) {
    if i < layout.n {
        (params.joint_velocity_min[i], params.joint_velocity_max[i])
    } else {
        let k = layout
            .base_vars
            .iter()
            .position(|v| *v == Some(i))
            .unwrap_or(0);
        (params.base_velocity_min[k], params.base_velocity_max[k])
    }
}

impl ConicProblem {
    /// Lays out the program for `chain` and `params` with the given barrier cones
    /// (structure only; data is filled by [`Self::fill`], the solver built by [`Self::solve`]).
    pub fn new(chain: &Chain, params: &ControlParams, barriers: &[(usize, bool)]) -> Self {
        Self::from_layout(Layout::new(chain, params, barriers), params)
    }

    /// The program without its exponential cones (no joint-limit or heading barrier):
    /// a QP whose velocity bounds still keep every joint inside its limits. The
    /// controller falls back to it when the full program fails numerically.
    pub fn without_barriers(chain: &Chain, params: &ControlParams) -> Self {
        Self::from_layout(Layout::with_heading(chain, params, &[], false), params)
    }

    fn from_layout(layout: Layout, params: &ControlParams) -> Self {
        let (nv, nx, m) = (layout.nv, layout.nx, layout.m);
        let dt = params.dt();

        // P: dense upper triangle of the v-block.
        let mut colptr = Vec::with_capacity(nx + 1);
        let mut rowval = Vec::with_capacity(nv * (nv + 1) / 2);
        colptr.push(0);
        for j in 0..nx {
            if j < nv {
                rowval.extend(0..=j);
            }
            colptr.push(rowval.len());
        }
        let nnz = rowval.len();
        let p = CscMatrix::new(nx, nx, colptr, rowval, vec![0.0; nnz]);

        // A from triplets (row, col, value); the heading coefficients get placeholder 1.0.
        let mut trip: Vec<(usize, usize, f64)> = Vec::new();
        for i in 0..nv {
            trip.push((i, i, 1.0)); // v_i ≤ hi
            trip.push((nv + i, i, -1.0)); // −v_i ≤ −lo
        }
        let nl1 = layout.l1.len();
        for (k, &i) in layout.l1.iter().enumerate() {
            let ak = layout.a0 + k;
            let r = 2 * nv + 3 * k;
            trip.push((r, i, 1.0)); // v_i − a_k ≤ 0
            trip.push((r, ak, -1.0));
            trip.push((r + 1, i, -1.0)); // −v_i − a_k ≤ 0
            trip.push((r + 1, ak, -1.0));
            trip.push((r + 2, ak, 1.0)); // a_k ≤ max(|lo|, |hi|)
        }
        let _ = nl1;
        let (hp, hm) = (layout.heading_row(), layout.heading_row() + 1);
        if layout.heading {
            for var in layout.base_vars.iter().flatten() {
                trip.push((hp, *var, 1.0)); // gᵀv − h ≤ −γ₀
                trip.push((hm, *var, -1.0)); // −gᵀv − h ≤ γ₀
            }
            trip.push((hp, layout.h, -1.0));
            trip.push((hm, layout.h, -1.0));
        }
        for (k, &(j, high)) in layout.barriers.iter().enumerate() {
            // low: (−t, 1, q − q_min + Δt v_j); high: (−t, 1, q_max − q − Δt v_j)
            let r = layout.cone_row(k);
            trip.push((r, layout.t0 + k, 1.0));
            trip.push((r + 2, j, if high { dt } else { -dt }));
        }
        if layout.heading {
            // (−t_b, 1, 180 − h)
            let r = layout.cone_row(layout.barriers.len());
            trip.push((r, layout.tb, 1.0));
            trip.push((r + 2, layout.h, 1.0));
        }
        trip.sort_by_key(|&(r, c, _)| (c, r));
        let mut colptr = vec![0usize; nx + 1];
        for &(_, c, _) in &trip {
            colptr[c + 1] += 1;
        }
        for c in 0..nx {
            colptr[c + 1] += colptr[c];
        }
        let rowval: Vec<usize> = trip.iter().map(|t| t.0).collect();
        let nzval: Vec<f64> = trip.iter().map(|t| t.2).collect();
        let find = |row: usize, col: usize| trip.iter().position(|t| t.0 == row && t.1 == col);
        let mut heading_nz = [None; 3];
        if layout.heading {
            for (k, var) in layout.base_vars.iter().enumerate() {
                if let Some(var) = var {
                    heading_nz[k] = find(hp, *var).zip(find(hm, *var));
                }
            }
        }
        let a = CscMatrix::new(m, nx, colptr, rowval, nzval);

        let mut cones = vec![SupportedConeT::NonnegativeConeT(layout.n_lin)];
        for _ in 0..(layout.barriers.len() + usize::from(layout.heading)) {
            cones.push(SupportedConeT::ExponentialConeT());
        }

        let tol = params.solver_tolerance;
        let settings = DefaultSettings {
            verbose: false,
            max_iter: params.solver_max_iter,
            time_limit: params.solver_time_limit,
            tol_gap_abs: tol,
            tol_gap_rel: tol,
            tol_feas: tol,
            equilibrate_enable: params.solver_equilibrate,
            presolve_enable: false,
            input_sparse_dropzeros: false,
            direct_solve_method: "qdldl".to_owned(),
            max_threads: 1,
            iterative_refinement_enable: false,
            ..DefaultSettings::default()
        };

        Self {
            layout,
            p,
            q: vec![0.0; nx],
            a,
            b: vec![0.0; m],
            cones,
            settings,
            solver: None,
            reuse: params.solver_reuse,
            heading_nz,
        }
    }

    /// Fills `P, q, A, b` from this tick's data. The objective is eq. (4) scaled by
    /// `κ = 1/Δt²` (same minimiser; keeps the data near unit size for the solver's
    /// absolute tolerances), with its constant terms dropped.
    pub fn fill(
        &mut self,
        chain_limits: &[crate::model::PositionLimits],
        params: &ControlParams,
        d: &TickData<'_>,
    ) {
        let l = &self.layout;
        let nv = l.nv;
        let dt = params.dt();
        let kappa = 1.0 / (dt * dt);
        let w6 = params.pose_error_weights();
        let j = d.jacobian;

        // P = 2 (Jᵀ W J + ρ I) on the v-block (κ·2Δt² = 2).
        let pv = &mut self.p.nzval;
        let mut idx = 0;
        for c in 0..nv {
            for r in 0..=c {
                let mut s = 0.0;
                for k in 0..6 {
                    s += w6[k] * j[(k, r)] * j[(k, c)];
                }
                if r == c {
                    s += params.damping;
                    if c < l.n || d.base_target.is_some() {
                        s += d.posture_weight;
                    }
                }
                pv[idx] = 2.0 * s;
                idx += 1;
            }
        }

        // q: v-block −2 JᵀW e /Δt; L1 weights; barrier slopes.
        for c in 0..nv {
            let mut s = 0.0;
            for k in 0..6 {
                s += w6[k] * j[(k, c)] * d.error[k];
            }
            self.q[c] = -2.0 * s / dt;
            if c < l.n && d.posture_weight > 0.0 {
                self.q[c] += 2.0 * d.posture_weight * (d.q[c] - d.posture[c]) / dt;
            }
        }
        if let Some(target) = d.base_target {
            for (var, goal) in l.base_vars.iter().zip(target) {
                if let Some(var) = var {
                    self.q[*var] -= 2.0 * d.posture_weight * goal / dt;
                }
            }
        }
        for (k, &i) in l.l1.iter().enumerate() {
            self.q[l.a0 + k] = kappa * velocity_weight(l, params, i);
        }
        let eps = params.barrier_inactive_lambda;
        for (k, &(jj, high)) in l.barriers.iter().enumerate() {
            let (lo_active, hi_active) = zone(params, jj, d.q[jj]);
            let active = if high { hi_active } else { lo_active };
            self.q[l.t0 + k] = kappa
                * if active {
                    params.joint_limit_lambda.max(eps)
                } else {
                    eps
                };
        }
        if l.heading {
            self.q[l.h] = 0.0;
            self.q[l.tb] = kappa * params.heading_lambda.max(eps);
        }

        // b: bounds, L1 caps, heading rows, cone constants.
        for i in 0..nv {
            let (lo, hi) = variable_bounds(l, params, chain_limits, d.q, i, d.base_locked);
            self.b[i] = hi;
            self.b[nv + i] = -lo;
        }
        for (k, &i) in l.l1.iter().enumerate() {
            let (nlo, nhi) = nominal_bounds(l, params, i);
            let r = 2 * nv + 3 * k;
            self.b[r] = 0.0;
            self.b[r + 1] = 0.0;
            self.b[r + 2] = nlo.abs().max(nhi.abs());
        }
        if l.heading {
            let (gamma0, g) = heading_linearisation(params, d.goal_xy);
            self.b[l.heading_row()] = -gamma0;
            self.b[l.heading_row() + 1] = gamma0;
            for (k, nz) in self.heading_nz.iter().enumerate() {
                if let Some((ip, im)) = nz {
                    self.a.nzval[*ip] = g[k];
                    self.a.nzval[*im] = -g[k];
                }
            }
        }
        for (k, &(jj, high)) in l.barriers.iter().enumerate() {
            let lim = chain_limits[jj];
            let qe = d.q[jj].clamp(lim.lower + LIMIT_CLEARANCE, lim.upper - LIMIT_CLEARANCE);
            let r = l.cone_row(k);
            self.b[r] = 0.0;
            self.b[r + 1] = 1.0;
            self.b[r + 2] = if high { lim.upper - qe } else { qe - lim.lower };
        }
        if l.heading {
            let r = l.cone_row(l.barriers.len());
            self.b[r] = 0.0;
            self.b[r + 1] = 1.0;
            self.b[r + 2] = 180.0;
        }
    }

    /// Builds the Clarabel solver from the current data (done by [`Self::solve`] as needed).
    pub fn build_solver(&mut self) -> Result<(), String> {
        let solver = DefaultSolver::new(
            &self.p,
            &self.q,
            &self.a,
            &self.b,
            &self.cones,
            self.settings.clone(),
        )
        .map_err(|e| e.to_string())?;
        self.solver = Some(solver);
        Ok(())
    }

    /// Solves with the current data: updates the cached solver's data, or builds one.
    /// Returns the status, iterations and the wall time of Clarabel's `solve`; the primal solution
    /// is then in [`Self::solution`].
    pub fn solve(&mut self) -> (TickStatus, u32, std::time::Duration) {
        let updated = match (&mut self.solver, self.reuse) {
            (Some(s), true) => s
                .update_P(&self.p.nzval)
                .and_then(|()| s.update_q(&self.q))
                .and_then(|()| s.update_A(&self.a.nzval))
                .and_then(|()| s.update_b(&self.b))
                .is_ok(),
            _ => false,
        };
        if !updated && self.build_solver().is_err() {
            return (TickStatus::SolverSetupFailed, 0, Default::default());
        }
        let (mut status, mut iterations, mut time) = self.solve_cached();
        if updated && status == TickStatus::NumericalError {
            // A solver refilled over many ticks can lose numerical accuracy in its KKT
            // factors (seen on near-degenerate exponential cones): build a fresh one once.
            if self.build_solver().is_err() {
                return (TickStatus::SolverSetupFailed, iterations, time);
            }
            let (s, i, t) = self.solve_cached();
            (status, iterations, time) = (s, iterations + i, time + t);
        }
        (status, iterations, time)
    }

    /// Runs the cached solver on its current data.
    fn solve_cached(&mut self) -> (TickStatus, u32, std::time::Duration) {
        let Some(solver) = self.solver.as_mut() else {
            return (TickStatus::SolverSetupFailed, 0, Default::default());
        };
        // Measured here: Clarabel's own `solve_time` also counts set-up work.
        let start = std::time::Instant::now();
        solver.solve();
        let time = start.elapsed();
        let sol = &solver.solution;
        let status = match sol.status {
            SolverStatus::Solved => TickStatus::Solved,
            SolverStatus::AlmostSolved => TickStatus::AlmostSolved,
            SolverStatus::PrimalInfeasible
            | SolverStatus::DualInfeasible
            | SolverStatus::AlmostPrimalInfeasible
            | SolverStatus::AlmostDualInfeasible => TickStatus::Infeasible,
            SolverStatus::MaxIterations => TickStatus::IterationLimit,
            SolverStatus::MaxTime => TickStatus::TimeLimit,
            SolverStatus::NumericalError
            | SolverStatus::InsufficientProgress
            | SolverStatus::CallbackTerminated
            | SolverStatus::Unsolved => TickStatus::NumericalError,
        };
        (status, sol.iterations, time)
    }

    /// The last solution's `(x, z, s)` (primal, dual, slack), if a solver exists.
    pub fn solution(&self) -> Option<(&[f64], &[f64], &[f64])> {
        self.solver.as_ref().map(|s| {
            (
                s.solution.x.as_slice(),
                s.solution.z.as_slice(),
                s.solution.s.as_slice(),
            )
        })
    }
}

/// Whether joint position `q` is in the low / high repulsion zone.
pub(crate) fn zone(params: &ControlParams, joint: usize, q: f64) -> (bool, bool) {
    (
        q < params.joint_repulsion_low[joint],
        q > params.joint_repulsion_high[joint],
    )
}

/// The L1 weight of variable `i`.
pub(crate) fn velocity_weight(layout: &Layout, params: &ControlParams, i: usize) -> f64 {
    if i < layout.n {
        params.velocity_weights[i]
    } else {
        let k = layout
            .base_vars
            .iter()
            .position(|v| *v == Some(i))
            .unwrap_or(0);
        params.velocity_weights[layout.n + k]
    }
}
