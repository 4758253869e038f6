//! Singularity handling: the arm Jacobian's smallest singular value and the damping
//! schedule that grows smoothly as it falls (MoveIt Servo slows down near
//! singularities; here the damped least-squares term does it inside the program).
//!
//! With `σ_min` the smallest of the `min(6, n)` singular values of the arm's 6 × n
//! geometric Jacobian (base frame, rows `[linear (m/rad); angular (1)]`) and
//! `ε = singularity_threshold`, the damping of the tick is
//!
//! ```text
//!   ρ = damping + singularity_damping · (1 − (σ_min/ε)²)   for σ_min < ε,  else damping,
//! ```
//!
//! continuous at `σ_min = ε` with a continuous slope, so a goal at or beyond the arm's
//! reach gives commands that settle instead of chattering or swinging the wrist.
//! Manipulability `√det(J Jᵀ)` (Yoshikawa) is reported beside it.

use nalgebra::{Matrix6, Matrix6xX};

use super::ControlParams;

/// `(σ_min, manipulability)` of a 6 × n arm Jacobian; allocates nothing.
pub(crate) fn singular_measures(jacobian: &Matrix6xX<f64>, n: usize) -> (f64, f64) {
    let mut jjt = Matrix6::<f64>::zeros();
    for r in 0..6 {
        for c in r..6 {
            let mut s = 0.0;
            for k in 0..n {
                s += jacobian[(r, k)] * jacobian[(c, k)];
            }
            jjt[(r, c)] = s;
            jjt[(c, r)] = s;
        }
    }
    // Eigenvalues only: the eigenvectors are not needed (the same sweeps, not accumulated).
    let mut eig = jjt.symmetric_eigenvalues();
    eig.as_mut_slice().sort_by(|a, b| b.total_cmp(a));
    // J Jᵀ has rank ≤ min(6, n): its smallest non-trivial eigenvalue is σ_min².
    let rank = n.clamp(1, 6);
    let sigma_min = eig[rank - 1].max(0.0).sqrt();
    let manipulability = if n >= 6 {
        eig.iter().map(|e| e.max(0.0)).product::<f64>().sqrt()
    } else {
        eig.iter()
            .take(rank)
            .map(|e| e.max(0.0))
            .product::<f64>()
            .sqrt()
    };
    (sigma_min, manipulability)
}

/// The damping `ρ` for a smallest singular value `sigma_min` (see the module docs).
pub(crate) fn damping_at(params: &ControlParams, sigma_min: f64) -> f64 {
    let eps = params.singularity_threshold;
    if eps > 0.0 && sigma_min < eps {
        let x = sigma_min / eps;
        params.damping + params.singularity_damping * (1.0 - x * x)
    } else {
        params.damping
    }
}
