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
    /// Joints with finite position limits (each has a low and a high barrier cone).
    pub limited: Vec<usize>,
    /// Whether the heading barrier is present (arm_base mode).
    pub heading: bool,
    /// First L1 epigraph variable `a` (`a_i ≥ |v_i|`).
    pub a0: usize,
    /// First barrier epigraph variable `t` (`t_lo`, `t_hi` per limited joint).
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
    pub fn new(chain: &Chain, params: &ControlParams) -> Self {
        let n = chain.dof();
        let nb = params.base_dof();
        let nv = n + nb;
        let base_vars = match (params.mode, params.base_kind) {
            (Mode::Arm, _) | (_, BaseKind::None) => [None; 3],
            (Mode::ArmBase, BaseKind::Omnidirectional) => [Some(n), Some(n + 1), Some(n + 2)],
            (Mode::ArmBase, BaseKind::Differential) => [Some(n), None, Some(n + 1)],
        };
        let limited: Vec<usize> = chain
            .position_limits()
            .iter()
            .enumerate()
            .filter(|(_, l)| l.lower.is_finite() && l.upper.is_finite())
            .map(|(i, _)| i)
            .collect();
        let heading = params.mode == Mode::ArmBase;
        let a0 = nv;
        let t0 = 2 * nv;
        let h = t0 + 2 * limited.len();
        let tb = h + 1;
        let nx = if heading { tb + 1 } else { h };
        let n_lin = 5 * nv + if heading { 2 } else { 0 };
        let m = n_lin + 3 * (2 * limited.len() + usize::from(heading));
        Self {
            n,
            nv,
            base_vars,
            limited,
            heading,
            a0,
            t0,
            h,
            tb,
            nx,
            n_lin,
            m,
        }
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
) -> (f64, f64) {
    if i < layout.n {
        let (mut lo, mut hi) = (params.joint_velocity_min[i], params.joint_velocity_max[i]);
        let l = limits[i];
        if q[i] < l.lower + LIMIT_CLEARANCE {
            lo = 0.0;
        }
        if q[i] > l.upper - LIMIT_CLEARANCE {
            hi = 0.0;
        }
        (lo, hi)
    } else {
        let k = layout
            .base_vars
            .iter()
            .position(|v| *v == Some(i))
            .unwrap_or(0);
        (params.base_velocity_min[k], params.base_velocity_max[k])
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
    /// Lays out the program for `chain` and `params` (structure only; data is filled by [`Self::fill`]).
    pub fn new(chain: &Chain, params: &ControlParams) -> Self {
        let layout = Layout::new(chain, params);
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
            let ai = layout.a0 + i;
            trip.push((i, i, 1.0)); // v_i ≤ hi
            trip.push((nv + i, i, -1.0)); // −v_i ≤ −lo
            trip.push((2 * nv + i, i, 1.0)); // v_i − a_i ≤ 0
            trip.push((2 * nv + i, ai, -1.0));
            trip.push((3 * nv + i, i, -1.0)); // −v_i − a_i ≤ 0
            trip.push((3 * nv + i, ai, -1.0));
            trip.push((4 * nv + i, ai, 1.0)); // a_i ≤ max(|lo|, |hi|)
        }
        let (hp, hm) = (5 * nv, 5 * nv + 1);
        if layout.heading {
            for var in layout.base_vars.iter().flatten() {
                trip.push((hp, *var, 1.0)); // gᵀv − h ≤ −γ₀
                trip.push((hm, *var, -1.0)); // −gᵀv − h ≤ γ₀
            }
            trip.push((hp, layout.h, -1.0));
            trip.push((hm, layout.h, -1.0));
        }
        for (k, &j) in layout.limited.iter().enumerate() {
            // low cone (−t_lo, 1, q − q_min + Δt v_j), high cone (−t_hi, 1, q_max − q − Δt v_j)
            let r = layout.cone_row(2 * k);
            trip.push((r, layout.t0 + 2 * k, 1.0));
            trip.push((r + 2, j, -dt));
            let r = layout.cone_row(2 * k + 1);
            trip.push((r, layout.t0 + 2 * k + 1, 1.0));
            trip.push((r + 2, j, dt));
        }
        if layout.heading {
            // (−t_b, 1, 180 − h)
            let r = layout.cone_row(2 * layout.limited.len());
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
        for _ in 0..(2 * layout.limited.len() + usize::from(layout.heading)) {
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
        let w6 = [
            params.position_error_weights[0],
            params.position_error_weights[1],
            params.position_error_weights[2],
            params.orientation_error_weights[0],
            params.orientation_error_weights[1],
            params.orientation_error_weights[2],
        ];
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
        }
        for i in 0..nv {
            self.q[l.a0 + i] = kappa * velocity_weight(l, params, i);
        }
        let eps = params.barrier_inactive_lambda;
        for (k, &jj) in l.limited.iter().enumerate() {
            let (lo_active, hi_active) = zone(params, jj, d.q[jj]);
            self.q[l.t0 + 2 * k] = kappa
                * if lo_active {
                    params.joint_limit_lambda.max(eps)
                } else {
                    eps
                };
            self.q[l.t0 + 2 * k + 1] = kappa
                * if hi_active {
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
            let (lo, hi) = variable_bounds(l, params, chain_limits, d.q, i);
            let (nlo, nhi) = nominal_bounds(l, params, i);
            self.b[i] = hi;
            self.b[nv + i] = -lo;
            self.b[2 * nv + i] = 0.0;
            self.b[3 * nv + i] = 0.0;
            self.b[4 * nv + i] = nlo.abs().max(nhi.abs());
        }
        if l.heading {
            let (gamma0, g) = heading_linearisation(params, d.goal_xy);
            self.b[5 * nv] = -gamma0;
            self.b[5 * nv + 1] = gamma0;
            for (k, nz) in self.heading_nz.iter().enumerate() {
                if let Some((ip, im)) = nz {
                    self.a.nzval[*ip] = g[k];
                    self.a.nzval[*im] = -g[k];
                }
            }
        }
        for (k, &jj) in l.limited.iter().enumerate() {
            let lim = chain_limits[jj];
            let qe = d.q[jj].clamp(lim.lower + LIMIT_CLEARANCE, lim.upper - LIMIT_CLEARANCE);
            let r = l.cone_row(2 * k);
            self.b[r] = 0.0;
            self.b[r + 1] = 1.0;
            self.b[r + 2] = qe - lim.lower;
            let r = l.cone_row(2 * k + 1);
            self.b[r] = 0.0;
            self.b[r + 1] = 1.0;
            self.b[r + 2] = lim.upper - qe;
        }
        if l.heading {
            let r = l.cone_row(2 * l.limited.len());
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
    /// Returns the status, iterations and Clarabel's solve time; the primal solution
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
        let Some(solver) = self.solver.as_mut() else {
            return (TickStatus::SolverSetupFailed, 0, Default::default());
        };
        solver.solve();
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
        let time = std::time::Duration::from_secs_f64(sol.solve_time.max(0.0));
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
