//! Forward kinematics: the tip pose of a chain in its root frame.

use nalgebra::{
    Isometry3, IsometryMatrix3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3,
};

use super::{ChainWorkspace, KinematicsError};
use crate::model::{Chain, JointKind};

/// A pose as FK returns it (rotation matrix) as a unit-quaternion isometry, the form the
/// controller's pose errors and the node's tf use (same frames, same units).
#[must_use]
pub fn to_isometry(p: &IsometryMatrix3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(
        p.translation,
        UnitQuaternion::from_rotation_matrix(&p.rotation),
    )
}

/// The transform a joint's own motion adds: a rotation of `q` rad about `axis`
/// (revolute, continuous) or a translation of `q` m along it (prismatic).
pub fn joint_motion(kind: JointKind, axis: &Unit<Vector3<f64>>, q: f64) -> IsometryMatrix3<f64> {
    match kind {
        JointKind::Revolute | JointKind::Continuous => IsometryMatrix3::from_parts(
            Translation3::identity(),
            Rotation3::from_axis_angle(axis, q),
        ),
        JointKind::Prismatic => IsometryMatrix3::from_parts(
            Translation3::from(axis.into_inner() * q),
            Rotation3::identity(),
        ),
    }
}

/// Walks the chain at `q`, filling the joint frames, world axes and tip pose.
pub(crate) fn update_frames(chain: &Chain, ws: &mut ChainWorkspace, q: &[f64]) {
    let mut frame = IsometryMatrix3::identity();
    for (i, (step, &qi)) in ws.steps.iter().zip(q).enumerate() {
        let axis = step.apply_placement(&mut frame);
        ws.joint_frames[i] = frame;
        ws.world_axes[i] = axis;
        step.apply_motion(&mut frame, &axis, qi);
    }
    ws.root_t_tip = if ws.tip_rotated {
        frame * chain.tip_placement()
    } else {
        IsometryMatrix3::from_parts(
            Translation3::from(
                frame.translation.vector
                    + frame.rotation.matrix() * chain.tip_placement().translation.vector,
            ),
            frame.rotation,
        )
    };
}

/// Computes `root_T_tip(q)`: the tip link's pose in the chain's root frame
/// (metres, unit rotation). Allocates nothing.
///
/// Errors when `q` does not have one finite value per joint (radians or metres)
/// or the workspace belongs to another chain.
pub fn compute_forward_kinematics<'w>(
    chain: &Chain,
    ws: &'w mut ChainWorkspace,
    q: &[f64],
) -> Result<&'w IsometryMatrix3<f64>, KinematicsError> {
    ws.check(chain, q)?;
    update_frames(chain, ws, q);
    Ok(&ws.root_t_tip)
}

/// Computes the tip pose and every joint's frame `root_T_joint_i` (before the
/// joint's own motion: its axis passes through the frame's origin), in the root
/// frame. Used for geometry along the arm (e.g. line-of-sight tests).
pub fn compute_joint_frames<'w>(
    chain: &Chain,
    ws: &'w mut ChainWorkspace,
    q: &[f64],
) -> Result<(&'w IsometryMatrix3<f64>, &'w [IsometryMatrix3<f64>]), KinematicsError> {
    ws.check(chain, q)?;
    update_frames(chain, ws, q);
    Ok((&ws.root_t_tip, &ws.joint_frames))
}
