//! The Rust Jacobians against central finite differences of the Rust FK
//! (position, and orientation through the rotation log), on MBot and the
//! public models; and the whole-body Jacobian's base columns against finite
//! differences of a moved base.

mod kinematics_support;

use kinematics_support::{ALL_CHAINS, MBOT_BASE, configurations};
use nalgebra::{IsometryMatrix3, Rotation3, Translation3, Vector3, Vector6};
use whole_body_servo::kinematics::{
    ChainWorkspace, ExtendedJacobian, compute_forward_kinematics, compute_jacobian,
};
use whole_body_servo::model::{BaseKind, Chain};

/// Step (rad or m): central differences have an O(h²) truncation error
/// (≈ 1e-10 here) and an O(ε/h) rounding error (≈ 1e-11); the largest
/// difference seen is ≈ 5e-11.
const STEP: f64 = 1e-5;
const TOLERANCE: f64 = 1e-9;

/// The twist `[linear; angular]` (root frame, tip reference point) that takes
/// `before` to `after` in a time of `2 * STEP`, to second order.
fn central_twist(before: &IsometryMatrix3<f64>, after: &IsometryMatrix3<f64>) -> Vector6<f64> {
    let v = (after.translation.vector - before.translation.vector) / (2.0 * STEP);
    // after.R = exp([ω]× 2h) before.R  ⇒  ω = log(after.R before.Rᵀ) / 2h.
    let w = rotation_log(&(after.rotation * before.rotation.inverse())) / (2.0 * STEP);
    Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z)
}

/// The SO(3) log `θ·axis`, accurate for small angles (nalgebra's
/// `scaled_axis` goes through `acos`, whose error near 0 is √ε).
fn rotation_log(r: &Rotation3<f64>) -> Vector3<f64> {
    let m = r.matrix();
    // (R − Rᵀ)∨ / 2 = sin θ · axis; (tr R − 1) / 2 = cos θ.
    let sin_axis = Vector3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    ) / 2.0;
    let sin = sin_axis.norm();
    let cos = (m.trace() - 1.0) / 2.0;
    if sin == 0.0 {
        return Vector3::zeros();
    }
    sin_axis * (sin.atan2(cos) / sin)
}

fn fk(chain: &Chain, ws: &mut ChainWorkspace, q: &[f64]) -> IsometryMatrix3<f64> {
    *compute_forward_kinematics(chain, ws, q).unwrap()
}

#[test]
fn jacobians_match_finite_differences_of_fk() {
    for (k, case) in ALL_CHAINS.iter().enumerate() {
        let chain = case.chain();
        let mut ws = ChainWorkspace::new(&chain);
        let mut worst = 0.0_f64;
        for q in configurations(&chain, 200, 100 + k as u64) {
            let jacobian = compute_jacobian(&chain, &mut ws, &q).unwrap().1.clone();
            for i in 0..chain.dof() {
                let mut plus = q.clone();
                let mut minus = q.clone();
                plus[i] += STEP;
                minus[i] -= STEP;
                let numeric =
                    central_twist(&fk(&chain, &mut ws, &minus), &fk(&chain, &mut ws, &plus));
                let error = (jacobian.column(i) - numeric).amax();
                assert!(
                    error <= TOLERANCE,
                    "{}: column {i} ({}) at q = {q:?} differs by {error:e}\nanalytic {}\nnumeric {}",
                    case.name,
                    chain.joints()[i].name(),
                    jacobian.column(i).transpose(),
                    numeric.transpose()
                );
                worst = worst.max(error);
            }
        }
        eprintln!("{}: max |J − J_fd| = {worst:.3e}", case.name);
    }
}

/// `world_T_base` of a planar base displaced by `(x, y, θ)`.
fn planar(x: f64, y: f64, theta: f64) -> IsometryMatrix3<f64> {
    IsometryMatrix3::from_parts(
        Translation3::new(x, y, 0.0),
        Rotation3::from_axis_angle(&Vector3::z_axis(), theta),
    )
}

#[test]
fn base_columns_match_finite_differences_of_a_moving_base() {
    let chain = MBOT_BASE.chain();
    let mut ws = ChainWorkspace::new(&chain);
    for (base, moves) in [
        (
            BaseKind::Omnidirectional,
            vec![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        ),
        (
            BaseKind::Differential,
            vec![[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
        ),
    ] {
        let mut extended = ExtendedJacobian::new(chain.dof(), base);
        for q in configurations(&chain, 100, 7) {
            let (pose, jacobian) = compute_jacobian(&chain, &mut ws, &q).unwrap();
            let base_t_tip = *pose;
            let matrix = extended
                .update(jacobian, &base_t_tip.translation.vector)
                .unwrap();
            assert_eq!(matrix.ncols(), chain.dof() + moves.len());
            // The arm columns are the arm Jacobian.
            assert_eq!(
                matrix.columns(0, chain.dof()),
                jacobian.columns(0, chain.dof())
            );
            for (c, [dx, dy, dt]) in moves.iter().enumerate() {
                let before = planar(-dx * STEP, -dy * STEP, -dt * STEP) * base_t_tip;
                let after = planar(dx * STEP, dy * STEP, dt * STEP) * base_t_tip;
                let numeric = central_twist(&before, &after);
                let error = (matrix.column(chain.dof() + c) - numeric).amax();
                assert!(
                    error <= TOLERANCE,
                    "{base:?} base column {c} at q = {q:?} differs by {error:e}"
                );
            }
        }
    }
}
