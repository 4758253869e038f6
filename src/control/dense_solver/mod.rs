//! A dense interior-point solver written for exactly the tick program (`solver: dense`).
//!
//! Clarabel solves the tick program as a general sparse conic program: exponential cones
//! for the log barriers, a sparse LDLᵀ of the full KKT system with equilibration. The
//! program is tiny and dense (≈ 10 velocities, their L1 epigraphs, a few barriers, a few
//! dozen linear rows), so this solver keeps the log terms in the objective instead of
//! cones ([`program`]: the same data, read through Clarabel's own matrices), eliminates
//! slacks and duals, and factors one dense system in the variables per iteration
//! ([`interior_point`], [`cholesky`]). Clarabel stays the reference: the controller
//! falls back to it when this solver does not converge, and the agreement test
//! (`tests/control_dense_solver.rs`) holds the two to the same solutions.

// `!(x > y)` is meant: a NaN must take the failing branch. Index loops over rows and
// columns read like the maths of the interior-point method.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

mod cholesky;
mod interior_point;
mod program;

use clarabel::algebra::CscMatrix;

pub(crate) use interior_point::Outcome;

use super::problem::Layout;

/// The dense solver of one program layout, with its pre-allocated buffers and the last
/// solution in Clarabel's layout (`x`, and `z`, `s` over all of Clarabel's rows).
#[derive(Debug, Clone)]
pub(crate) struct DenseSolver {
    prog: program::DenseProgram,
    ws: interior_point::Workspace,
    x: Vec<f64>,
    z: Vec<f64>,
    s: Vec<f64>,
}

impl DenseSolver {
    /// The solver for the program laid out as `layout` with cost pattern `p` (upper
    /// triangle) and constraint pattern `a`; `None` if the pattern is not the tick
    /// program's.
    pub fn new(layout: &Layout, p: &CscMatrix<f64>, a: &CscMatrix<f64>) -> Option<Self> {
        let prog = program::DenseProgram::new(layout, p, a)?;
        let ws = interior_point::Workspace::new(&prog);
        Some(Self {
            x: vec![0.0; prog.nx],
            z: vec![0.0; prog.m_total],
            s: vec![0.0; prog.m_total],
            prog,
            ws,
        })
    }

    /// Solves `min ½xᵀPx + qᵀx s.t. Ax + s = b, s ∈ K` (the tick program's data) to
    /// tolerance `tol` within `max_iter` iterations and `time_limit` seconds (`∞`: none;
    /// checked before each iteration, as Clarabel's `time_limit`).
    #[allow(clippy::too_many_arguments)]
    pub fn solve(
        &mut self,
        p: &CscMatrix<f64>,
        q: &[f64],
        a: &CscMatrix<f64>,
        b: &[f64],
        tol: f64,
        max_iter: u32,
        time_limit: f64,
    ) -> (Outcome, u32) {
        let deadline = (time_limit.is_finite() && time_limit >= 0.0)
            .then(|| std::time::Instant::now() + std::time::Duration::from_secs_f64(time_limit));
        if !self.prog.load(p, q, a, b) {
            return (Outcome::Failed, 0);
        }
        let (outcome, iterations) =
            interior_point::solve(&self.prog, &mut self.ws, tol, max_iter, deadline);
        if matches!(outcome, Outcome::Solved | Outcome::AlmostSolved) && !self.write_solution() {
            return (Outcome::Failed, iterations);
        }
        (outcome, iterations)
    }

    /// The last solved point in Clarabel's layout: `t = −ln(arg)` for each barrier, and
    /// the exponential cones' slacks `(−t, 1, arg)` and duals `(−λ, −λ(1 − ln arg), λ/arg)`
    /// (on the cone's boundary, complementary to the slack).
    /// `false` if a log argument is not positive at the solution.
    fn write_solution(&mut self) -> bool {
        let (prog, ws) = (&self.prog, &self.ws);
        for (yi, &xi) in prog.y_to_x.iter().enumerate() {
            self.x[xi] = ws.y[yi];
        }
        let m_lin = prog.m_lin;
        self.s[..m_lin].copy_from_slice(&ws.s[..m_lin]);
        self.z[..m_lin].copy_from_slice(&ws.z[..m_lin]);
        for (k, term) in prog.logs.iter().enumerate() {
            let arg = prog.h[m_lin + k] - prog.row_dot(m_lin + k, &ws.y);
            if !(arg > 0.0) {
                return false;
            }
            let lam = prog.lambda[k];
            let t = -arg.ln();
            self.x[term.t] = t;
            let r = term.cone_row;
            self.s[r..r + 3].copy_from_slice(&[-t, 1.0, arg]);
            self.z[r..r + 3].copy_from_slice(&[-lam, -lam * (1.0 - arg.ln()), lam / arg]);
        }
        true
    }

    /// The last solution `(x, z, s)` (valid after [`Outcome::Solved`]).
    pub fn solution(&self) -> (&[f64], &[f64], &[f64]) {
        (&self.x, &self.z, &self.s)
    }

    /// The objective `½xᵀPx + qᵀx` at the last solution.
    pub fn objective(&self) -> f64 {
        self.ws.objective
    }
}
