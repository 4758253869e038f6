//! The conic program of one tick, in Clarabel's standard form, built once and
//! refilled each tick (see the module docs of [`super`] for the maths).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::Matrix6xX;

use super::bounds::{ACCELERATION_RELAXATION_WEIGHT, VariableBounds, acceleration_limit};
use super::collision_rows::DamperRows;
use super::dense_solver::{DenseSolver, Outcome};
use super::{ControlParams, Mode, SolverKind, TickStatus};
use crate::model::{BaseKind, Chain};

/// Clearance (rad or m) kept between a joint position and its limit when the log
/// barrier's argument is formed: positions closer than this (or outside the limits,
/// a bad encoder) are treated as being this far inside, and the joint may then only
/// move inwards.
pub const LIMIT_CLEARANCE: f64 = 1e-4;
/// The linearised heading angle's offset γ₀ is clamped to ±this (degrees) so that the
/// barrier's domain `|γ| < 180` contains `v = 0`.
pub(crate) const MAX_HEADING_DEG: f64 = 179.0;

/// Degrees per unit of the heading epigraph variable `h`: the heading rows and cone are
/// written in half-turns (`h ≥ |γ|/180`, `t_b ≥ −ln(1 − h)`), so that their data are near
/// unit size like the rest of the program. `−ln(180 − |γ|) = −ln 180 − ln(1 − |γ|/180)`:
/// the same minimiser as the barrier in degrees, with its constant dropped. (Written in
/// degrees, the cone's `180` set the scale of the whole dual: ~1.5× the iterations.)
const HEADING_SCALE: f64 = 180.0;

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
    /// Heading epigraph variables `h ≥ |γ|/180`, `t_b ≥ −ln(Γ/180 − h)` (see
    /// [`HEADING_SCALE`]; `Γ` = 180° unless widened by [`heading_domain`]).
    pub h: usize,
    /// See `h`.
    pub tb: usize,
    /// Variables with a finite acceleration limit: each has two acceleration rows.
    pub accel: Vec<usize>,
    /// The acceleration rows' relaxation variable `r ≥ 0` (present when `accel` is not empty).
    pub relax: Option<usize>,
    /// Collision damper rows (a fixed capacity; unused rows are `0·v ≤ 1`).
    pub dampers: usize,
    /// Number of variables.
    pub nx: usize,
    /// Rows of the nonnegative cone.
    pub n_lin: usize,
    /// All rows.
    pub m: usize,
}

impl Layout {
    /// The layout for `chain`, with barrier cones for `barriers` ((joint, high side?) pairs)
    /// and room for `dampers` collision damper rows.
    pub fn new(
        chain: &Chain,
        params: &ControlParams,
        barriers: &[(usize, bool)],
        dampers: usize,
    ) -> Self {
        Self::with_heading(
            chain,
            params,
            barriers,
            params.mode == Mode::ArmBase,
            dampers,
        )
    }

    /// As [`Self::new`], with the heading barrier present or not.
    fn with_heading(
        chain: &Chain,
        params: &ControlParams,
        barriers: &[(usize, bool)],
        heading: bool,
        dampers: usize,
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
            accel: Vec::new(),
            relax: None,
            dampers,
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
        layout.accel = (0..nv)
            .filter(|&i| acceleration_limit(&layout, params, i).is_finite())
            .collect();
        if !layout.accel.is_empty() {
            layout.relax = Some(layout.nx);
            layout.nx += 1;
        }
        layout.n_lin = 2 * nv
            + 3 * nl1
            + if layout.heading { 2 } else { 0 }
            + 2 * layout.accel.len()
            + usize::from(layout.relax.is_some())
            + layout.dampers;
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

    /// The base part `[x, y, θ]` of a decision vector `v` (m/s, rad/s; 0 for an axis the
    /// base lacks), `None` when the program has no base variable.
    pub fn base_part(&self, v: &[f64]) -> Option<[f64; 3]> {
        let mut base = [0.0; 3];
        let mut any = false;
        for (b, var) in base.iter_mut().zip(&self.base_vars) {
            if let Some(var) = var {
                *b = v[*var];
                any = true;
            }
        }
        any.then_some(base)
    }

    /// The base axis (0 = x, 1 = y, 2 = θ) of decision variable `i`, if it is a base variable.
    pub fn base_axis(&self, i: usize) -> Option<usize> {
        self.base_vars.iter().position(|v| *v == Some(i))
    }

    /// Row of the heading rows (`h ≥ ±γ`).
    fn heading_row(&self) -> usize {
        2 * self.nv + 3 * self.l1.len()
    }

    /// First acceleration row (`v − aΔt·r ≤ u`, `−v − aΔt·r ≤ −l` per entry of `accel`,
    /// then `−r ≤ 0`).
    fn accel_row(&self) -> usize {
        self.heading_row() + if self.heading { 2 } else { 0 }
    }

    /// First collision damper row (`−rowᵀv ≤ allowed approach rate`).
    pub fn damper_row(&self) -> usize {
        self.accel_row() + 2 * self.accel.len() + usize::from(self.relax.is_some())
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
    /// nzval index of each damper row's coefficients (`k·nv + i`).
    damper_nz: Vec<usize>,
    /// `x_r / r` ([`relaxation_scale`]).
    relax_scale: f64,
    /// Which solver [`Self::solve`] runs first.
    kind: SolverKind,
    /// The dense solver of this layout, built when first needed (`None` before, or if
    /// the pattern did not fit it: see `dense_tried`).
    dense: Option<DenseSolver>,
    /// Whether building `dense` was tried.
    dense_tried: bool,
    /// Whether the last solution is the dense solver's.
    by_dense: bool,
    /// Whether the last solve fell back from the dense solver to Clarabel.
    fell_back: bool,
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
    /// `J_ext` (6 × nv), its angular rows in the frame of `error` (see
    /// [`super::Controller::tracking_jacobian`]).
    pub jacobian: &'a Matrix6xX<f64>,
    /// Weights of the six tracked components (pose error weights; 0 for free axes).
    pub weights: [f64; 6],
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
    /// A whole-body IK plan's base displacement `[x, y, θ]` still to go (base frame),
    /// pulled toward with `posture_weight`: `μ‖ḃΔt − d‖²` per base variable.
    pub base_target: Option<[f64; 3]>,
    /// The bounds of each decision variable ([`super::bounds::compute_bounds`]).
    pub bounds: &'a [VariableBounds],
    /// The damping `ρ` this tick (`damping`, raised near singularities).
    pub damping: f64,
    /// A braking tick: no tracking term and no barrier slopes, so that the objective is
    /// the posture term's pull toward the braking aim `s·v₀` (the controller sets the
    /// posture target and base target to it) plus `ρ‖vΔt‖²` and L1: every variable slows
    /// down together, none speeds up to cancel another's motion (the bounds,
    /// acceleration and collision rows still hold).
    pub braking: bool,
    /// The tracking term's weight relative to a pose tick (1): `twist_tracking_weight`
    /// on a twist tick, 0 when braking.
    pub tracking_scale: f64,
    /// Collision damper rows this tick.
    pub dampers: &'a DamperRows,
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

/// The heading barrier's domain is kept at least this far (degrees) beyond the smallest
/// `|γ|` the acceleration box can reach (see [`heading_domain`]).
const HEADING_DOMAIN_MARGIN_DEG: f64 = 0.5;

/// The heading barrier's domain `|γ| < Γ` (degrees) this tick: 180, widened where the
/// acceleration box cannot keep the linearised heading `γ₀ + g·v` inside it (a base turning
/// from a goal near ±180° behind it that cannot brake in one tick): `Γ` is then the
/// smallest `|γ|` over the box (separable: `g·v` spans `Σ min(g_i l_i, g_i u_i)` to
/// `Σ max(…)`) plus [`HEADING_DOMAIN_MARGIN_DEG`]. The barrier keeps the goal in front
/// of the robot; it is not a safety row, so it yields to the acceleration limits rather
/// than conflict with them (the goal is seen from a little farther round for a tick).
pub(crate) fn heading_domain(
    layout: &Layout,
    gamma0: f64,
    g: &[f64; 3],
    bounds: &[VariableBounds],
) -> f64 {
    let (mut lo, mut hi) = (gamma0, gamma0);
    for (k, var) in layout.base_vars.iter().enumerate() {
        let Some(b) = var.and_then(|v| bounds.get(v)) else {
            continue;
        };
        let (l, u) = b.accel.map_or((b.lo, b.hi), |(l, u, _)| (l, u));
        lo += (g[k] * l).min(g[k] * u);
        hi += (g[k] * l).max(g[k] * u);
    }
    let nearest = if lo <= 0.0 && hi >= 0.0 {
        0.0
    } else {
        lo.abs().min(hi.abs())
    };
    HEADING_SCALE.max(nearest + HEADING_DOMAIN_MARGIN_DEG)
}

impl ConicProblem {
    /// Lays out the program for `chain` and `params` with the given barrier cones
    /// (structure only; data is filled by [`Self::fill`], the solver built by [`Self::solve`]).
    pub fn new(
        chain: &Chain,
        params: &ControlParams,
        barriers: &[(usize, bool)],
        dampers: usize,
    ) -> Self {
        Self::from_layout(Layout::new(chain, params, barriers, dampers), params)
    }

    /// The program without its exponential cones (no joint-limit or heading barrier):
    /// a QP whose velocity bounds still keep every joint inside its limits (and whose
    /// acceleration and collision rows are those of the full program). The
    /// controller falls back to it when the full program fails numerically.
    pub fn without_barriers(chain: &Chain, params: &ControlParams, dampers: usize) -> Self {
        Self::from_layout(
            Layout::with_heading(chain, params, &[], false, dampers),
            params,
        )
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
                trip.push((hp, *var, 1.0)); // (gᵀv + γ₀)/180 − h ≤ 0
                trip.push((hm, *var, -1.0)); // −(gᵀv + γ₀)/180 − h ≤ 0
            }
            trip.push((hp, layout.h, -1.0));
            trip.push((hm, layout.h, -1.0));
        }
        let relax_scale = relaxation_scale(params);
        if let Some(r) = layout.relax {
            // The variable is x_r = κM·r (see `relaxation_scale`).
            let row0 = layout.accel_row();
            for (k, &i) in layout.accel.iter().enumerate() {
                let c = acceleration_limit(&layout, params, i) * dt / relax_scale;
                trip.push((row0 + 2 * k, i, 1.0)); // v_i − aΔt r ≤ u_i
                trip.push((row0 + 2 * k, r, -c));
                trip.push((row0 + 2 * k + 1, i, -1.0)); // −v_i − aΔt r ≤ −l_i
                trip.push((row0 + 2 * k + 1, r, -c));
            }
            trip.push((row0 + 2 * layout.accel.len(), r, -1.0)); // −r ≤ 0
        }
        let damper0 = layout.damper_row();
        for k in 0..layout.dampers {
            for i in 0..nv {
                // Coefficients refilled each tick (explicit zeros stay in the pattern).
                trip.push((damper0 + k, i, 0.0));
            }
        }
        for (k, &(j, high)) in layout.barriers.iter().enumerate() {
            // low: (−t, 1, q − q_min + Δt v_j); high: (−t, 1, q_max − q − Δt v_j)
            let r = layout.cone_row(k);
            trip.push((r, layout.t0 + k, 1.0));
            trip.push((r + 2, j, if high { dt } else { -dt }));
        }
        if layout.heading {
            // (−t_b, 1, 1 − h)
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
        // nzval index of damper row k's coefficient of v_i: k·nv + i (rows are dense).
        let damper_nz: Vec<usize> = (0..layout.dampers)
            .flat_map(|k| (0..nv).map(move |i| (damper0 + k, i)))
            .map(|(r, c)| find(r, c).unwrap_or(0))
            .collect();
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
            damper_nz,
            relax_scale,
            kind: params.solver,
            dense: None,
            dense_tried: false,
            by_dense: false,
            fell_back: false,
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
        let tracking = if d.braking { 0.0 } else { d.tracking_scale };
        let w6 = d.weights.map(|w| w * tracking);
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
                    // The singularity's extra damping is the arm's: the base keeps `damping`.
                    s += if c < l.n {
                        d.damping
                    } else {
                        params.damping.min(d.damping)
                    };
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
            let active = !d.braking && if high { hi_active } else { lo_active };
            let lambda = if active {
                params.joint_limit_lambda.max(eps)
            } else {
                eps
            };
            self.q[l.t0 + k] = kappa * lambda;
            if active && params.joint_limit_barrier_smooth {
                // + λ s/s_L: the barrier's slope vanishes at the zone edge (C¹).
                let lim = chain_limits[jj];
                let width = if high {
                    lim.upper - params.joint_repulsion_high[jj]
                } else {
                    params.joint_repulsion_low[jj] - lim.lower
                };
                let ds_dv = if high { -dt } else { dt };
                self.q[jj] += kappa * lambda * ds_dv / width.max(LIMIT_CLEARANCE);
            }
        }
        if l.heading {
            self.q[l.h] = 0.0;
            self.q[l.tb] = kappa
                * if d.braking {
                    eps
                } else {
                    params.heading_lambda.max(eps)
                };
        }

        // b: bounds, L1 caps, heading rows, cone constants.
        for (i, bounds) in d.bounds.iter().enumerate().take(nv) {
            self.b[i] = bounds.hi;
            self.b[nv + i] = -bounds.lo;
        }
        if let Some(r) = l.relax {
            // x_r = κM·r: its cost κM·r is x_r itself.
            self.q[r] = 1.0;
            let row0 = l.accel_row();
            for (k, &i) in l.accel.iter().enumerate() {
                let (lo, hi) = match d.bounds[i].accel {
                    Some((lo, hi, _)) => (lo, hi),
                    None => (d.bounds[i].lo, d.bounds[i].hi),
                };
                self.b[row0 + 2 * k] = hi;
                self.b[row0 + 2 * k + 1] = -lo;
            }
            self.b[row0 + 2 * l.accel.len()] = 0.0;
        }
        let damper0 = l.damper_row();
        for k in 0..l.dampers {
            let row = d.dampers.program_row(k);
            for i in 0..nv {
                self.a.nzval[self.damper_nz[k * nv + i]] = row.map_or(0.0, |(c, _)| -c[i]);
            }
            self.b[damper0 + k] = row.map_or(1.0, |(_, allowed)| allowed);
        }
        for (k, &i) in l.l1.iter().enumerate() {
            let (nlo, nhi) = super::bounds::nominal_bounds(l, params, i);
            let r = 2 * nv + 3 * k;
            self.b[r] = 0.0;
            self.b[r + 1] = 0.0;
            self.b[r + 2] = nlo.abs().max(nhi.abs());
        }
        if l.heading {
            let (gamma0, g) = heading_linearisation(params, d.goal_xy);
            self.b[l.heading_row()] = -gamma0 / HEADING_SCALE;
            self.b[l.heading_row() + 1] = gamma0 / HEADING_SCALE;
            for (k, nz) in self.heading_nz.iter().enumerate() {
                if let Some((ip, im)) = nz {
                    self.a.nzval[*ip] = g[k] / HEADING_SCALE;
                    self.a.nzval[*im] = -g[k] / HEADING_SCALE;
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
            let (gamma0, g) = heading_linearisation(params, d.goal_xy);
            let r = l.cone_row(l.barriers.len());
            self.b[r] = 0.0;
            self.b[r + 1] = 1.0;
            self.b[r + 2] = heading_domain(l, gamma0, &g, d.bounds) / HEADING_SCALE;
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

    /// Solves with the current data by the configured solver: the dense solver (Clarabel
    /// after a failure of it, see [`Self::fell_back`]), or Clarabel. Returns the status,
    /// iterations and the wall time of the solves; the solution is then in
    /// [`Self::solution`].
    pub fn solve(&mut self) -> (TickStatus, u32, std::time::Duration) {
        self.fell_back = false;
        self.by_dense = false;
        if self.kind == SolverKind::Dense {
            let (tol, max_iter) = (self.settings.tol_gap_abs, self.settings.max_iter);
            let time_limit = self.settings.time_limit;
            if let Some((outcome, iterations, time)) = self.solve_dense(tol, max_iter, time_limit) {
                if outcome != Outcome::Failed {
                    // A time limit ends the tick's solve as Clarabel's does: no fallback.
                    self.by_dense = matches!(outcome, Outcome::Solved | Outcome::AlmostSolved);
                    return (outcome.tick_status(), iterations, time);
                }
                self.fell_back = true;
                let (s, i, t) = self.solve_clarabel();
                return (s, i + iterations, t + time);
            }
            self.fell_back = true;
        }
        self.solve_clarabel()
    }

    /// Runs the dense solver on the current data to tolerance `tol` within `max_iter`
    /// iterations and `time_limit` seconds (`∞`: none), building it on first use (`None`
    /// if the pattern does not fit it).
    pub fn solve_dense(
        &mut self,
        tol: f64,
        max_iter: u32,
        time_limit: f64,
    ) -> Option<(Outcome, u32, std::time::Duration)> {
        if !self.dense_tried {
            self.dense_tried = true;
            self.dense = DenseSolver::new(&self.layout, &self.p, &self.a);
        }
        let dense = self.dense.as_mut()?;
        let start = std::time::Instant::now();
        let (outcome, iterations) = dense.solve(
            &self.p, &self.q, &self.a, &self.b, tol, max_iter, time_limit,
        );
        Some((outcome, iterations, start.elapsed()))
    }

    /// Whether the last [`Self::solve`] fell back from the dense solver to Clarabel.
    pub fn fell_back(&self) -> bool {
        self.fell_back
    }

    /// Clarabel with the current data: updates the cached solver's data, or builds one.
    /// Returns the status, iterations and the wall time of Clarabel's `solve`.
    pub fn solve_clarabel(&mut self) -> (TickStatus, u32, std::time::Duration) {
        self.by_dense = false;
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

    /// Solves the current data with both solvers for a check (allocates): Clarabel
    /// freshly built at tolerance `tol` (gap and feasibility, with iterative refinement,
    /// up to `max_iter` iterations) and again at `10·tol` (how far its velocities still
    /// move: its own accuracy), the dense solver at `dense_tol` and at `dense_tol/100`
    /// (a reference). The program's own last solution is left as it was.
    pub fn compare_solvers(&mut self, tol: f64, dense_tol: f64, max_iter: u32) -> SolverComparison {
        let nv = self.layout.nv;
        let clarabel_at = |this: &Self, tol: f64| {
            let settings = DefaultSettings {
                tol_gap_abs: tol,
                tol_gap_rel: tol,
                tol_feas: tol,
                max_iter,
                time_limit: f64::INFINITY,
                iterative_refinement_enable: true,
                ..this.settings.clone()
            };
            DefaultSolver::new(&this.p, &this.q, &this.a, &this.b, &this.cones, settings)
                .ok()
                .map(|mut s| {
                    s.solve();
                    (
                        clarabel_status(s.solution.status),
                        s.solution.x[..nv].to_vec(),
                        s.solution.obj_val,
                        s.solution.iterations,
                    )
                })
                .unwrap_or((TickStatus::SolverSetupFailed, vec![], f64::NAN, 0))
        };
        let (c_status, c_v, c_obj, c_it) = clarabel_at(self, tol);
        let (_, c_v_loose, _, _) = clarabel_at(self, 10.0 * tol);
        let saved = self.by_dense.then(|| self.dense.clone()).flatten();
        let dense_at = |this: &mut Self, tol: f64, max_iter: u32| match this.solve_dense(
            tol,
            max_iter,
            f64::INFINITY,
        ) {
            Some((outcome, it, _)) => {
                let (v, obj) = this.dense.as_ref().map_or((vec![], f64::NAN), |d| {
                    (d.solution().0[..nv].to_vec(), d.objective())
                });
                (outcome.tick_status(), v, obj, it)
            }
            None => (TickStatus::SolverSetupFailed, vec![], f64::NAN, 0),
        };
        let own_max_iter = self.settings.max_iter;
        let (d_status, d_v, d_obj, d_it) = dense_at(self, dense_tol, own_max_iter);
        let (r_status, r_v, _, _) = dense_at(self, dense_tol * 1e-2, own_max_iter.max(100));
        if let Some(d) = saved {
            self.dense = Some(d);
        }
        let spread = |a: &[f64], b: &[f64]| {
            if a.len() == b.len() {
                a.iter()
                    .zip(b)
                    .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()))
            } else {
                f64::INFINITY
            }
        };
        SolverComparison {
            clarabel_status: c_status,
            clarabel_spread: spread(&c_v, &c_v_loose),
            clarabel_velocities: c_v,
            clarabel_objective: c_obj,
            clarabel_iterations: c_it,
            dense_status: d_status,
            dense_velocities: d_v,
            dense_objective: d_obj,
            dense_iterations: d_it,
            reference_status: r_status,
            reference_velocities: r_v,
        }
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
        (clarabel_status(sol.status), sol.iterations, time)
    }

    /// The acceleration rows' relaxation `r` (≥ 0) in the primal solution `x`; 0 without
    /// acceleration rows.
    pub fn relaxation(&self, x: &[f64]) -> f64 {
        self.layout
            .relax
            .map_or(0.0, |r| (x[r] / self.relax_scale).max(0.0))
    }

    /// The last solution's `(x, z, s)` (primal, dual, slack), if a solver exists.
    pub fn solution(&self) -> Option<(&[f64], &[f64], &[f64])> {
        if self.by_dense {
            return self.dense.as_ref().map(DenseSolver::solution);
        }
        self.solver.as_ref().map(|s| {
            (
                s.solution.x.as_slice(),
                s.solution.z.as_slice(),
                s.solution.s.as_slice(),
            )
        })
    }
}

/// The tick status of a Clarabel solver status.
fn clarabel_status(status: SolverStatus) -> TickStatus {
    match status {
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
    }
}

/// One program solved by both solvers ([`super::Controller::compare_solvers`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SolverComparison {
    /// Clarabel's status.
    pub clarabel_status: TickStatus,
    /// Clarabel's velocities `v` (rad/s, m/s; the decision vector's order).
    pub clarabel_velocities: Vec<f64>,
    /// Clarabel's objective `½xᵀPx + qᵀx` (the program's scaled units).
    pub clarabel_objective: f64,
    /// Clarabel's iterations.
    pub clarabel_iterations: u32,
    /// How far Clarabel's velocities move between tolerance `10·tol` and `tol`
    /// (∞-norm): where this is not small, Clarabel has not yet settled its velocities.
    pub clarabel_spread: f64,
    /// The dense solver's status (`NumericalError` when it did not converge).
    pub dense_status: TickStatus,
    /// The dense solver's velocities.
    pub dense_velocities: Vec<f64>,
    /// The dense solver's objective.
    pub dense_objective: f64,
    /// The dense solver's iterations.
    pub dense_iterations: u32,
    /// The dense solver's status at a hundredth of its tolerance (at least 100
    /// iterations; the reference).
    pub reference_status: TickStatus,
    /// Its velocities.
    pub reference_velocities: Vec<f64>,
}

/// The program's relaxation variable is `x_r = κM·r` (κ = 1/Δt², M =
/// `ACCELERATION_RELAXATION_WEIGHT`) rather than `r`: the same program, with its cost
/// coefficient 1 instead of κM (4000 at 20 Hz). Equilibration does not rescale the cost
/// vector per entry, so a coefficient of κM set the scale of the whole objective (and of
/// the relaxation's dual) and cost the interior-point method iterations.
pub(crate) fn relaxation_scale(params: &ControlParams) -> f64 {
    let dt = params.dt();
    ACCELERATION_RELAXATION_WEIGHT / (dt * dt)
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
        let k = layout.base_axis(i).unwrap_or(0);
        params.base_velocity_weights[k]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::RobotConfig;

    fn mbot_arm_base() -> (Chain, ControlParams) {
        let cfg = RobotConfig::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml"))
            .unwrap();
        let (_, chain) = cfg.load_chain().unwrap();
        let params = ControlParams::default_for(&chain, Mode::ArmBase, BaseKind::Omnidirectional);
        (chain, params)
    }

    /// Bounds whose acceleration box is `v_prev ± aΔt` on every variable (velocity bounds ±10).
    fn boxes(nv: usize, v_prev: &[(usize, f64)], half_width: f64) -> Vec<VariableBounds> {
        let mut out = vec![
            VariableBounds {
                lo: -10.0,
                hi: 10.0,
                accel: Some((-half_width, half_width, half_width)),
                conflict: false,
            };
            nv
        ];
        for &(i, v) in v_prev {
            out[i].accel = Some((v - half_width, v + half_width, half_width));
        }
        out
    }

    #[test]
    fn heading_domain_widens_only_where_the_box_cannot_stay_inside() {
        let (chain, params) = mbot_arm_base();
        let layout = Layout::new(&chain, &params, &[], 0);
        let yaw = layout.base_vars[2].unwrap();
        // A goal 179.0° round (behind, a little to the left).
        let a = 179.0_f64.to_radians();
        let (gamma0, g) = heading_linearisation(&params, [a.cos(), a.sin()]);
        assert!((gamma0 - 179.0).abs() < 1e-9, "{gamma0}");
        // At rest: the box holds v = 0, inside |γ| < 180.
        let at_rest = boxes(layout.nv, &[], 0.05);
        assert_eq!(heading_domain(&layout, gamma0, &g, &at_rest), 180.0);
        // Turning away from the goal at 1 rad/s (γ grows by ~2.9° a tick) with 0.05 rad/s
        // of braking a tick: the box cannot keep γ below 180; the domain holds the box's
        // best point with the margin.
        let turning_away = boxes(layout.nv, &[(yaw, -1.0)], 0.05);
        // (x and y within ±0.05 m/s bring the goal's bearing round too.)
        let xy = 0.05 * (g[0].abs() + g[1].abs());
        let best = gamma0 + g[2] * -0.95 - xy;
        assert!(best > 180.0, "{best}");
        let domain = heading_domain(&layout, gamma0, &g, &turning_away);
        assert!(
            (domain - (best + HEADING_DOMAIN_MARGIN_DEG)).abs() < 1e-9,
            "{domain}"
        );
        // Turning toward the goal: no widening.
        let turning_toward = boxes(layout.nv, &[(yaw, 1.0)], 0.05);
        assert_eq!(heading_domain(&layout, gamma0, &g, &turning_toward), 180.0);
        // Mirrored: a goal at −179° and a turn the other way.
        let (gamma0, g) = heading_linearisation(&params, [a.cos(), -a.sin()]);
        let turning_away = boxes(layout.nv, &[(yaw, 1.0)], 0.05);
        let best = gamma0 + g[2] * 0.95 + xy;
        assert!(best < -180.0, "{best}");
        let domain = heading_domain(&layout, gamma0, &g, &turning_away);
        assert!(
            (domain - (best.abs() + HEADING_DOMAIN_MARGIN_DEG)).abs() < 1e-9,
            "{domain}"
        );
    }
}
