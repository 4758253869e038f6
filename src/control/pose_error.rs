//! The 6-D pose error between the goal and the current end-effector pose.

use nalgebra::{Isometry3, UnitQuaternion, Vector3};

use super::OrientationErrorKind;

/// The pose error `e = [p_g − p_c; ω]` (m; rad), both poses in the same (base) frame.
///
/// `ω` is the rotation taking the current orientation to the goal's, expressed in
/// that frame: `q_err = q_g ⊗ q_c⁻¹` (sign chosen so `w ≥ 0`), `ω = θ·axis`
/// ([`OrientationErrorKind::Log`]) or `2·vec(q_err)` ([`OrientationErrorKind::Quaternion`]).
/// Also returns the rotation angle `θ ∈ [0, π]` (rad) whatever the kind.
pub fn pose_error(
    goal: &Isometry3<f64>,
    current: &Isometry3<f64>,
    kind: OrientationErrorKind,
) -> ([f64; 6], f64) {
    let dp: Vector3<f64> = goal.translation.vector - current.translation.vector;
    let q: UnitQuaternion<f64> = goal.rotation * current.rotation.inverse();
    let (mut w, mut v) = (q.w, q.imag());
    if w < 0.0 {
        w = -w;
        v = -v;
    }
    let sin_half = v.norm();
    let angle = 2.0 * sin_half.atan2(w);
    let rot = match kind {
        OrientationErrorKind::Quaternion => 2.0 * v,
        OrientationErrorKind::Log => {
            if sin_half > 1e-12 {
                v * (angle / sin_half)
            } else {
                2.0 * v
            }
        }
    };
    ([dp.x, dp.y, dp.z, rot.x, rot.y, rot.z], angle)
}

/// Whether every coordinate of a pose is finite and its quaternion has unit norm (±1e-6).
pub(crate) fn is_valid_pose(pose: &Isometry3<f64>) -> bool {
    let t = &pose.translation.vector;
    let q = pose.rotation.coords;
    t.iter().all(|c| c.is_finite())
        && q.iter().all(|c| c.is_finite())
        && (q.norm() - 1.0).abs() < 1e-6
}
