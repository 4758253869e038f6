//! The geometric Jacobian of a chain, KDL's `ChainJntToJacSolver` convention.

use nalgebra::{IsometryMatrix3, Matrix6xX};

use super::forward::update_frames;
use super::{ChainWorkspace, KinematicsError};
use crate::model::{Chain, JointKind};

/// Computes the tip pose and the 6×n geometric Jacobian at `q`.
///
/// Column `i` is the tip's twist `[linear; angular]` per unit velocity of joint
/// `i`, expressed in the root frame with the tip as reference point (m/s and
/// rad/s per rad/s or m/s) — the same as KDL's `ChainJntToJacSolver`.
/// Allocates nothing; errors as [`super::compute_forward_kinematics`].
pub fn compute_jacobian<'w>(
    chain: &Chain,
    ws: &'w mut ChainWorkspace,
    q: &[f64],
) -> Result<(&'w IsometryMatrix3<f64>, &'w Matrix6xX<f64>), KinematicsError> {
    ws.check(chain, q)?;
    update_frames(chain, ws, q);
    let tip = ws.root_t_tip.translation.vector;
    for (i, joint) in chain.joints().iter().enumerate() {
        let z = ws.world_axes[i];
        let mut col = ws.jacobian.column_mut(i);
        match joint.kind() {
            JointKind::Revolute | JointKind::Continuous => {
                let lever = tip - ws.joint_frames[i].translation.vector;
                let v = z.cross(&lever);
                col[0] = v.x;
                col[1] = v.y;
                col[2] = v.z;
                col[3] = z.x;
                col[4] = z.y;
                col[5] = z.z;
            }
            JointKind::Prismatic => {
                col[0] = z.x;
                col[1] = z.y;
                col[2] = z.z;
                col[3] = 0.0;
                col[4] = 0.0;
                col[5] = 0.0;
            }
        }
    }
    Ok((&ws.root_t_tip, &ws.jacobian))
}
