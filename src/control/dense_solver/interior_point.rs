//! A primal-dual interior-point method (Mehrotra predictor–corrector) for the program
//! of [`DenseProgram`]: a strictly convex quadratic plus log terms, under linear rows.
//!
//! With slacks `s = h − G y ≥ 0` and duals `z ≥ 0`, each iteration takes a Newton step
//! on the perturbed KKT conditions
//!
//! ```text
//!   P y + q + Gᵀz = 0,   G y + s − h = 0,   sᵢ zᵢ = σμ (linear rows),  sₖ zₖ = λₖ + σμ (log rows)
//! ```
//!
//! A log term `−λ ln(c − aᵀy)` is its row `aᵀy ≤ c` with the complementarity held at
//! `λ` instead of driven to 0 (its stationarity `λ a/(c − aᵀy) = a z`): the primal-dual
//! form of a barrier, which stays well-behaved where the primal form's Newton step
//! overshoots near the barrier's edge. The centring adds `σμ` to a log row's `λ` as to a
//! linear row's 0, so the iterates follow the central path of the log terms weighted
//! `λ + σμ`, which ends at the program's own (`σμ → 0`; the predictor aims at `λ`). Held at
//! `λ` alone, a log row far weaker than the linear rows' centring — the heading's, `λ`
//! 4e-7, against the rows `h ≥ ±γ/180` centred at `μ` ~ 1e-2 — is squeezed to its
//! boundary: a cold start then took steps of 1e-2, 1e-4, … of the Newton direction until
//! it gave up (braking programs, whose velocities start outside the box around the last
//! command: 221 solves handed to Clarabel in a run of `benches/worst_tick.rs`; none
//! since). Eliminating `ds` and `dz` leaves
//! `(P + Gᵀ S⁻¹Z G) dy = −r_d − Gᵀ S⁻¹(Z r_p − r_c)`, a dense symmetric positive-definite
//! system factored once per iteration by [`super::cholesky`] and solved for the
//! predictor and the corrector (`σ = (μ_aff/μ)³`), each refined once against the
//! unreduced system. The step keeps `s` and `z` positive (fraction to the boundary
//! 0.99). Each solve starts from the last one's solution when that one succeeded (the
//! next tick's program differs little: 5 iterations a tick instead of 9–13 in a closed
//! loop), and over again from a cold start if that does not converge — or gives up on
//! the warm start early, when its dual residual does not halve in its first iterations
//! or its steps keep hitting the boundary (the acceleration conflicts of the worst
//! ticks: a warm start that would fail anyway stops after 3–4 iterations instead of
//! 12). Everything lives in a [`Workspace`] allocated with the program: no allocation
//! per solve.

use std::time::Instant;

use super::cholesky;
use super::program::{DenseProgram, dot, for_each_row};

/// Fraction of the distance to the boundary a step may go.
const TO_BOUNDARY: f64 = 0.99;
/// Smallest pivot of the Newton matrix (relative to its column's diagonal entry).
const PIVOT_FLOOR: f64 = 1e-14;
/// A dual ray `z` with `‖Gᵀz‖∞ ≤` this `× (−hᵀz)` certifies that `G y ≤ h` has no solution.
const INFEASIBILITY_TOLERANCE: f64 = 1e-9;
/// The dual residual must be this much below the tolerance: the objective's flattest
/// directions (curvature `2ρ`, 2e-3 with the default damping) turn a residual `r` into a
/// velocity error of `r/2ρ`, so `r` is held tighter than the primal residual.
const DUAL_TOLERANCE_FACTOR: f64 = 1e-2;
/// The gap `sᵀz` of the linear rows (absolute, the program's scaled units) must be this
/// much below the tolerance: in the objective's flat directions a gap `g` can leave a
/// velocity error up to `√(g/ρ)`, and the last iterations that close it are cheap
/// (quadratic convergence). The log rows' `sₖzₖ` must be within the same of `λₖ`.
const GAP_TOLERANCE_FACTOR: f64 = 1e-3;
/// Smallest slack of the starting point.
const MIN_START_SLACK: f64 = 1e-3;
/// The corrector is refined once the gap per row is below this.
const REFINE_BELOW_MU: f64 = 1e-6;
/// Iterative-refinement steps of each Newton direction.
const REFINEMENT_STEPS: usize = 1;
/// The centring target `σμ` is kept above this fraction of the gap tolerance per row:
/// a complementarity far below it only spoils the Newton matrix's conditioning.
const MU_FLOOR_FRACTION: f64 = 1e-2;
/// Once the residuals meet the tolerance times this, a solve that stops improving
/// (the dual residual not halving in [`STALL_ITERATIONS`]) ends as almost solved.
const ALMOST_FACTOR: f64 = 100.0;
/// See [`ALMOST_FACTOR`].
const STALL_ITERATIONS: u32 = 3;
/// Smallest slack and dual of a warm start: the last solution's active rows (slack 0)
/// and inactive ones (dual 0) are moved this far inside, so the first step can change
/// which rows bind (1e-2 and 1e-4 took 2–4 % more iterations over the agreement test's
/// programs).
const WARM_MARGIN: f64 = 1e-3;
/// The smallest margin of a warm start (a program whose data did not change).
const WARM_MARGIN_MIN: f64 = 1e-8;
/// Iterations a warm start may take before the solve starts over from [`start_point`]
/// (a cold solve of the tick program takes 8–15, rarely up to 50). A warm start that
/// makes progress mostly ends in 4–11 (a few need 13–15: a limit of 12 threw those
/// away just before they ended, and paid a cold solve of 10–20 on top).
const WARM_ITERATIONS: u32 = 20;
/// A warm start whose dual residual has not fallen to [`WARM_PROGRESS`] of its first
/// value within this many iterations is abandoned for a cold start: a start that lands
/// far from the new optimum's duals (a row that began or stopped binding, an
/// acceleration conflict's relaxation) takes steps of ~1e-3 of the Newton direction at
/// first, and such a start rarely recovers within [`WARM_ITERATIONS`].
const WARM_PROBE_ITERATIONS: u32 = 4;
/// See [`WARM_PROBE_ITERATIONS`].
const WARM_PROGRESS: f64 = 0.5;
/// A warm start that takes this many steps in a row shorter than [`WARM_SHORT_STEP`]
/// (of the Newton direction) is abandoned for a cold start: it has run into the
/// boundary of a row it cannot yet leave, and its gap grows instead of closing.
const WARM_SHORT_STEPS: u32 = 3;
/// See [`WARM_SHORT_STEPS`].
const WARM_SHORT_STEP: f64 = 0.1;

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Outcome {
    /// Residuals and gap within the tolerance.
    Solved,
    /// Within [`ALMOST_FACTOR`] times the tolerance, and no longer improving.
    AlmostSolved,
    /// A Farkas certificate: the rows (log domains included) admit no point.
    Infeasible,
    /// No convergence within the iteration limit, or steps stalled.
    Failed,
    /// The solve's time limit (`solver_time_limit`) passed before it converged.
    TimeLimit,
}

impl Outcome {
    /// The tick status it reports (a failure as a numerical error: the tick then falls
    /// back to Clarabel).
    pub fn tick_status(self) -> crate::control::TickStatus {
        use crate::control::TickStatus;
        match self {
            Self::Solved => TickStatus::Solved,
            Self::AlmostSolved => TickStatus::AlmostSolved,
            Self::Infeasible => TickStatus::Infeasible,
            Self::Failed => TickStatus::NumericalError,
            Self::TimeLimit => TickStatus::TimeLimit,
        }
    }
}

/// Buffers of one solve, sized for one [`DenseProgram`].
#[derive(Debug, Clone)]
pub(crate) struct Workspace {
    /// Primal point.
    pub y: Vec<f64>,
    /// Slacks of the rows (for a log row, the log's argument).
    pub s: Vec<f64>,
    /// Duals of the rows.
    pub z: Vec<f64>,
    grad: Vec<f64>,
    rd: Vec<f64>,
    rp: Vec<f64>,
    rc: Vec<f64>,
    w: Vec<f64>,
    dy: Vec<f64>,
    ds: Vec<f64>,
    dz: Vec<f64>,
    e1: Vec<f64>,
    e2: Vec<f64>,
    e3: Vec<f64>,
    ddy: Vec<f64>,
    dds: Vec<f64>,
    ddz: Vec<f64>,
    /// `zᵢ/sᵢ` and `1/sᵢ` at the point the Newton matrix was built at.
    z_over_s: Vec<f64>,
    inv_s: Vec<f64>,
    kkt: Vec<f64>,
    nonzero: Vec<usize>,
    diag: Vec<f64>,
    /// Objective at the last point (`+∞` outside a log term's domain).
    pub objective: f64,
    /// Whether `y`, `z` hold the last solve's solution, to start the next one from.
    warm: bool,
}

impl Workspace {
    /// Buffers for `prog`.
    pub fn new(prog: &DenseProgram) -> Self {
        let (ny, m) = (prog.ny, prog.m);
        Self {
            y: vec![0.0; ny],
            s: vec![0.0; m],
            z: vec![0.0; m],
            grad: vec![0.0; ny],
            rd: vec![0.0; ny],
            rp: vec![0.0; m],
            rc: vec![0.0; m],
            w: vec![0.0; m],
            dy: vec![0.0; ny],
            ds: vec![0.0; m],
            dz: vec![0.0; m],
            e1: vec![0.0; ny],
            e2: vec![0.0; m],
            e3: vec![0.0; m],
            ddy: vec![0.0; ny],
            dds: vec![0.0; m],
            ddz: vec![0.0; m],
            z_over_s: vec![0.0; m],
            inv_s: vec![0.0; m],
            kkt: vec![0.0; ny * ny],
            nonzero: vec![0; ny],
            diag: vec![0.0; ny],
            objective: 0.0,
            warm: false,
        }
    }
}

fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |a, x| a.max(x.abs()))
}

/// Where the current point stands against the stopping rules.
struct Progress {
    rp: f64,
    rd: f64,
    gap: f64,
    log_gap: f64,
}

impl Progress {
    fn within(&self, factor: f64, tol: f64, q_norm: f64) -> bool {
        let gap_limit = factor * GAP_TOLERANCE_FACTOR * tol;
        self.rp <= factor * tol
            && self.rd <= dual_limit(factor, tol, q_norm)
            && self.gap <= gap_limit
            && self.log_gap <= gap_limit
    }
}

/// The dual residual a solve to `factor` times the tolerance `tol` must reach
/// ([`DUAL_TOLERANCE_FACTOR`]), for a cost vector of ∞-norm `q_norm`.
fn dual_limit(factor: f64, tol: f64, q_norm: f64) -> f64 {
    factor * DUAL_TOLERANCE_FACTOR * tol * (1.0 + q_norm)
}

/// Solves `prog` to tolerance `tol` (see the constants for how it applies to each
/// residual) within `max_iter` iterations and before `deadline`: from the last solution
/// when the last solve succeeded (a warm start, [`warm_start_point`]; at most
/// [`WARM_ITERATIONS`] of them), else — or when the warm start does not converge — from
/// [`start_point`]. Returns the outcome and the iterations taken (both attempts); the
/// solution is in `ws`.
pub(crate) fn solve(
    prog: &DenseProgram,
    ws: &mut Workspace,
    tol: f64,
    max_iter: u32,
    deadline: Option<Instant>,
) -> (Outcome, u32) {
    let mut taken = 0;
    let mut outcome = Outcome::Failed;
    if ws.warm {
        warm_start_point(prog, ws);
        (outcome, taken) = iterate(prog, ws, tol, max_iter.min(WARM_ITERATIONS), true, deadline);
    }
    if outcome == Outcome::Failed {
        start_point(prog, ws);
        let (cold, iterations) = iterate(prog, ws, tol, max_iter, false, deadline);
        (outcome, taken) = (cold, taken + iterations);
    }
    ws.warm = matches!(outcome, Outcome::Solved | Outcome::AlmostSolved);
    ws.objective = objective(prog, &ws.y);
    (outcome, taken)
}

/// The interior-point iterations from the point in `ws`; a `warm` start that makes too
/// little progress early ([`WARM_PROBE_ITERATIONS`], [`WARM_SHORT_STEPS`]) ends as failed.
fn iterate(
    prog: &DenseProgram,
    ws: &mut Workspace,
    tol: f64,
    max_iter: u32,
    warm: bool,
    deadline: Option<Instant>,
) -> (Outcome, u32) {
    let (ny, m, m_lin) = (prog.ny, prog.m, prog.m_lin);
    let q_norm = inf_norm(&prog.q);
    let per_row = 1.0 / m_lin.max(1) as f64;
    let mut best_rd = f64::INFINITY;
    let mut first_rd = f64::INFINITY;
    let mut short_steps = 0;
    let mut since_best = 0;
    for iteration in 0..max_iter {
        if deadline.is_some_and(|d| Instant::now() >= d) {
            return (Outcome::TimeLimit, iteration);
        }
        residuals(prog, ws);
        let gap: f64 = (0..m_lin).map(|i| ws.s[i] * ws.z[i]).sum();
        let log_gap = (m_lin..m).fold(0.0_f64, |a, i| {
            a.max((ws.s[i] * ws.z[i] - prog.lambda[i - m_lin]).abs())
        });
        let progress = Progress {
            // Per row, relative to its own right-hand side.
            rp: ws
                .rp
                .iter()
                .zip(&prog.h)
                .fold(0.0_f64, |a, (r, h)| a.max(r.abs() / (1.0 + h.abs()))),
            rd: inf_norm(&ws.rd),
            gap,
            log_gap,
        };
        if progress.within(1.0, tol, q_norm) {
            return (Outcome::Solved, iteration);
        }
        if iteration == 0 {
            first_rd = progress.rd;
        } else if warm
            && iteration == WARM_PROBE_ITERATIONS
            && !(progress.rd <= WARM_PROGRESS * first_rd)
            && progress.rd > dual_limit(1.0, tol, q_norm)
        {
            return (Outcome::Failed, iteration);
        }
        if progress.rd < 0.5 * best_rd {
            best_rd = progress.rd;
            since_best = 0;
        } else {
            since_best += 1;
        }
        if since_best >= STALL_ITERATIONS && progress.within(ALMOST_FACTOR, tol, q_norm) {
            return (Outcome::AlmostSolved, iteration);
        }
        if certifies_infeasibility(prog, ws) {
            return (Outcome::Infeasible, iteration);
        }
        let mu = gap * per_row;
        newton_matrix(prog, ws);
        // Predictor: r_c = s∘z − (0 | λ).
        let (rc, s, z) = (&mut ws.rc[..m], &ws.s[..m], &ws.z[..m]);
        for i in 0..m_lin {
            rc[i] = s[i] * z[i];
        }
        for (k, &lambda) in prog.lambda.iter().enumerate() {
            let i = m_lin + k;
            rc[i] = s[i] * z[i] - lambda;
        }
        // The predictor only sets σ and the corrector's second-order term: no refinement.
        direction(prog, ws, false);
        let alpha_aff = max_step(prog, ws).min(1.0);
        let mu_aff = (0..m_lin)
            .map(|i| (ws.s[i] + alpha_aff * ws.ds[i]) * (ws.z[i] + alpha_aff * ws.dz[i]))
            .sum::<f64>()
            * per_row;
        let sigma = if mu > 0.0 {
            (mu_aff / mu).clamp(0.0, 1.0).powi(3)
        } else {
            0.0
        };
        let target = (sigma * mu).max(MU_FLOOR_FRACTION * GAP_TOLERANCE_FACTOR * tol * per_row);
        // Corrector: r_c = s∘z + ds_aff∘dz_aff − (σμ | λ + σμ).
        let (rc, s, z) = (&mut ws.rc[..m], &ws.s[..m], &ws.z[..m]);
        let (ds, dz) = (&ws.ds[..m], &ws.dz[..m]);
        for i in 0..m_lin {
            rc[i] = s[i] * z[i] + ds[i] * dz[i] - target;
        }
        for (k, &lambda) in prog.lambda.iter().enumerate() {
            let i = m_lin + k;
            rc[i] = s[i] * z[i] + ds[i] * dz[i] - (lambda + target);
        }
        // Refined once the gap is small, where the Newton matrix's `zᵢ/sᵢ` spread wide.
        direction(prog, ws, mu < REFINE_BELOW_MU);
        let alpha = (TO_BOUNDARY * max_step(prog, ws)).min(1.0);
        if !(alpha > 1e-12) {
            return (Outcome::Failed, iteration + 1);
        }
        short_steps = if alpha < WARM_SHORT_STEP {
            short_steps + 1
        } else {
            0
        };
        if warm && short_steps == WARM_SHORT_STEPS {
            return (Outcome::Failed, iteration + 1);
        }
        for j in 0..ny {
            ws.y[j] += alpha * ws.dy[j];
        }
        for i in 0..m {
            ws.s[i] += alpha * ws.ds[i];
            ws.z[i] += alpha * ws.dz[i];
        }
        if ws.y.iter().any(|v| !v.is_finite()) {
            return (Outcome::Failed, iteration + 1);
        }
    }
    residuals(prog, ws);
    (Outcome::Failed, max_iter)
}

/// The starting point: velocities 0, and every other variable (L1 epigraphs, the
/// heading's `h`, the relaxation) in the middle of the interval its rows leave it with
/// the velocities at 0 (one above its lower end when it has no upper one). A start
/// with all variables 0 can stall: the heading's `h` must land in
/// `[|γ₀|/180, Γ/180)`, a few thousandths wide when the goal is near ±179°, and its
/// log row's slack reaches the boundary long before its other rows are met.
/// Slacks are the rows' room there (at least [`MIN_START_SLACK`]), duals 1 (a log
/// row's `λ/s`).
fn start_point(prog: &DenseProgram, ws: &mut Workspace) {
    let (m, m_lin) = (prog.m, prog.m_lin);
    ws.y.fill(0.0);
    for k in 0..prog.ny - prog.nv {
        let j = prog.non_velocity(k);
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for i in 0..m {
            let mut coef = 0.0;
            let mut others = false;
            for &(c, g) in prog.row(i) {
                if c == j {
                    coef = g;
                } else if g != 0.0 && !prog.is_velocity(c) {
                    others = true;
                }
            }
            if coef == 0.0 || others {
                continue;
            }
            let bound = prog.h[i] / coef;
            if coef > 0.0 {
                hi = hi.min(bound);
            } else {
                lo = lo.max(bound);
            }
        }
        ws.y[j] = match (lo.is_finite(), hi.is_finite()) {
            (true, true) if lo < hi => 0.5 * (lo + hi),
            (true, false) => lo + 1.0,
            (false, true) => hi - 1.0,
            _ => 0.0,
        };
    }
    for i in 0..m {
        ws.s[i] = (prog.h[i] - prog.row_dot(i, &ws.y)).max(MIN_START_SLACK);
        ws.z[i] = if i < m_lin {
            1.0
        } else {
            prog.lambda[i - m_lin] / ws.s[i]
        };
    }
}

/// Warm start from the last solution (`y`, `s`, `z` in `ws`): the same `y`, slacks its
/// rows' room this tick and duals the last ones, both kept at least a margin from 0 so
/// that the first step can change which rows bind. The margin is how far this tick's
/// data moved the slacks (the largest change, between [`WARM_MARGIN_MIN`] and
/// [`WARM_MARGIN`]): an unchanged program restarts next to its solution, a changed one
/// far enough inside to find its new active rows.
fn warm_start_point(prog: &DenseProgram, ws: &mut Workspace) {
    let mut moved = 0.0_f64;
    let (y, s, h) = (&ws.y, &mut ws.s[..prog.m], &prog.h[..prog.m]);
    for_each_row!(prog, |i, row| {
        let room = h[i] - dot(row, y);
        moved = moved.max((room - s[i]).abs());
        s[i] = room;
    });
    let margin = moved.clamp(WARM_MARGIN_MIN, WARM_MARGIN);
    for i in 0..prog.m {
        ws.s[i] = ws.s[i].max(margin);
        ws.z[i] = if i < prog.m_lin {
            ws.z[i].max(margin)
        } else {
            prog.lambda[i - prog.m_lin] / ws.s[i]
        };
    }
}

/// `r_d = P y + q + Gᵀz`, `r_p = G y + s − h` at the current point (and `∇f = P y + q`).
fn residuals(prog: &DenseProgram, ws: &mut Workspace) {
    let y = &ws.y;
    ws.grad.copy_from_slice(&prog.q);
    for (&(i, j), &p) in prog.p_at.iter().zip(&prog.p) {
        ws.grad[i] += p * y[j];
        if i != j {
            ws.grad[j] += p * y[i];
        }
    }
    ws.rd.copy_from_slice(&ws.grad);
    let m = prog.m;
    let (z, s, h, rp) = (&ws.z[..m], &ws.s[..m], &prog.h[..m], &mut ws.rp[..m]);
    let rd = &mut ws.rd;
    for_each_row!(prog, |i, row| {
        let zi = z[i];
        let mut gy = 0.0;
        for &(c, g) in row {
            gy += g * y[c];
            rd[c] += g * zi;
        }
        rp[i] = gy + s[i] - h[i];
    });
}

/// The objective `½yᵀPy + qᵀy − Σ λₖ ln(cₖ − aₖᵀy)` at the current point (`+∞` outside
/// a log term's domain).
fn objective(prog: &DenseProgram, y: &[f64]) -> f64 {
    let mut f: f64 = prog.q.iter().zip(y).map(|(q, y)| q * y).sum();
    for (&(i, j), &p) in prog.p_at.iter().zip(&prog.p) {
        f += if i == j { 0.5 } else { 1.0 } * p * y[i] * y[j];
    }
    for (k, lambda) in prog.lambda.iter().enumerate() {
        let arg = prog.h[prog.m_lin + k] - prog.row_dot(prog.m_lin + k, y);
        f -= lambda
            * if arg > 0.0 {
                arg.ln()
            } else {
                f64::NEG_INFINITY
            };
    }
    f
}

/// Factors `P + Gᵀ S⁻¹Z G` (lower triangle) into `ws.kkt`, and keeps `S⁻¹Z` and `S⁻¹`
/// for the solves with it.
fn newton_matrix(prog: &DenseProgram, ws: &mut Workspace) {
    let n = prog.ny;
    let k = &mut ws.kkt;
    k.fill(0.0);
    for (&(i, j), &p) in prog.p_at.iter().zip(&prog.p) {
        k[i * n + j] += p;
    }
    let m = prog.m;
    let (s, z) = (&ws.s[..m], &ws.z[..m]);
    let (inv_s_out, z_over_s) = (&mut ws.inv_s[..m], &mut ws.z_over_s[..m]);
    for_each_row!(prog, |i, row| {
        let inv_s = 1.0 / s[i];
        let d = z[i] * inv_s;
        inv_s_out[i] = inv_s;
        z_over_s[i] = d;
        // Columns ascend within a row, so (c1, c2) with c2 ≤ c1 is in the lower triangle.
        for (e1, &(c1, g1)) in row.iter().enumerate() {
            let dg1 = d * g1;
            let k_row = &mut k[c1 * n..c1 * n + c1 + 1];
            for &(c2, g2) in &row[..=e1] {
                k_row[c2] += dg1 * g2;
            }
        }
    });
    cholesky::factor(k, n, PIVOT_FLOOR, &mut ws.nonzero, &mut ws.diag);
}

/// The step `(dy, ds, dz)` for complementarity residual `ws.rc`, with the factored
/// matrix: the Newton system `P dy + Gᵀdz = −r_d`, `G dy + ds = −r_p`,
/// `Z ds + S dz = −r_c` solved through the reduced matrix, then refined against that
/// unreduced system (the reduced matrix holds `zᵢ/sᵢ` up to 1e20 near the end).
fn direction(prog: &DenseProgram, ws: &mut Workspace, refine: bool) {
    let m = prog.m;
    for j in 0..prog.ny {
        ws.e1[j] = -ws.rd[j];
    }
    for i in 0..m {
        ws.e2[i] = -ws.rp[i];
        ws.e3[i] = -ws.rc[i];
    }
    reduced_solve(prog, ws);
    ws.dy.copy_from_slice(&ws.ddy);
    ws.ds.copy_from_slice(&ws.dds);
    ws.dz.copy_from_slice(&ws.ddz);
    for _ in 0..if refine { REFINEMENT_STEPS } else { 0 } {
        // e = rhs − K·(dy, ds, dz).
        ws.e1.fill(0.0);
        for (&(i, j), &p) in prog.p_at.iter().zip(&prog.p) {
            ws.e1[i] += p * ws.dy[j];
            if i != j {
                ws.e1[j] += p * ws.dy[i];
            }
        }
        for j in 0..prog.ny {
            ws.e1[j] = -ws.rd[j] - ws.e1[j];
        }
        let (dy, ds, dz) = (&ws.dy, &ws.ds[..m], &ws.dz[..m]);
        let (rp, rc, s, z) = (&ws.rp[..m], &ws.rc[..m], &ws.s[..m], &ws.z[..m]);
        let (e1, e2, e3) = (&mut ws.e1, &mut ws.e2[..m], &mut ws.e3[..m]);
        for_each_row!(prog, |i, row| {
            let dzi = dz[i];
            let mut gdy = 0.0;
            for &(c, g) in row {
                gdy += g * dy[c];
                e1[c] -= g * dzi;
            }
            e2[i] = -rp[i] - gdy - ds[i];
            e3[i] = -rc[i] - z[i] * ds[i] - s[i] * dz[i];
        });
        reduced_solve(prog, ws);
        for j in 0..prog.ny {
            ws.dy[j] += ws.ddy[j];
        }
        for i in 0..m {
            ws.ds[i] += ws.dds[i];
            ws.dz[i] += ws.ddz[i];
        }
    }
}

/// Solves `P ddy + Gᵀddz = e1`, `G ddy + dds = e2`, `Z dds + S ddz = e3` with the
/// factored reduced matrix: `ddz = w + S⁻¹Z G ddy` with `w = S⁻¹(e3 − Z e2)`,
/// `(P + GᵀS⁻¹ZG) ddy = e1 − Gᵀw`, `dds = e2 − G ddy`.
fn reduced_solve(prog: &DenseProgram, ws: &mut Workspace) {
    let m = prog.m;
    ws.ddy.copy_from_slice(&ws.e1);
    let (e2, e3, z, inv_s) = (&ws.e2[..m], &ws.e3[..m], &ws.z[..m], &ws.inv_s[..m]);
    let (w, ddy) = (&mut ws.w[..m], &mut ws.ddy);
    for_each_row!(prog, |i, row| {
        let wi = (e3[i] - z[i] * e2[i]) * inv_s[i];
        w[i] = wi;
        for &(c, g) in row {
            ddy[c] -= g * wi;
        }
    });
    cholesky::solve(&ws.kkt, prog.ny, ddy);
    let z_over_s = &ws.z_over_s[..m];
    let (dds, ddz) = (&mut ws.dds[..m], &mut ws.ddz[..m]);
    for_each_row!(prog, |i, row| {
        let gdy = dot(row, ddy);
        dds[i] = e2[i] - gdy;
        ddz[i] = w[i] + z_over_s[i] * gdy;
    });
}

/// The largest step along `(dy, ds, dz)` keeping `s` and `z` positive.
fn max_step(prog: &DenseProgram, ws: &Workspace) -> f64 {
    let m = prog.m;
    let mut alpha = f64::INFINITY;
    let (s, ds, z, dz) = (&ws.s[..m], &ws.ds[..m], &ws.z[..m], &ws.dz[..m]);
    for i in 0..m {
        if ds[i] < 0.0 {
            alpha = alpha.min(-s[i] / ds[i]);
        }
        if dz[i] < 0.0 {
            alpha = alpha.min(-z[i] / dz[i]);
        }
    }
    alpha
}

/// Whether `z ≥ 0` is (numerically) a Farkas certificate for `G y ≤ h`: `Gᵀz ≈ 0` and
/// `hᵀz < 0` (`Gᵀz = r_d − ∇f` from [`residuals`]).
fn certifies_infeasibility(prog: &DenseProgram, ws: &Workspace) -> bool {
    let hz: f64 = prog.h.iter().zip(&ws.z).map(|(h, z)| h * z).sum();
    if !(hz < 0.0) {
        return false;
    }
    let gz_max = ws
        .rd
        .iter()
        .zip(&ws.grad)
        .fold(0.0_f64, |a, (rd, g)| a.max((rd - g).abs()));
    gz_max <= INFEASIBILITY_TOLERANCE * -hz
}
