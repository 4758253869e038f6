//! Pre-allocated per-chain buffers: FK and Jacobian calls write here and allocate nothing.

use nalgebra::{IsometryMatrix3, Matrix3, Matrix6xX, Vector3};

use super::KinematicsError;
use super::joint_step::JointStep;
use crate::model::Chain;

/// Mutable data for one [`Chain`] (Pinocchio's `Data`): joint frames, the tip
/// pose and the Jacobian, plus each joint's FK step precomputed from the chain.
/// Make one with [`ChainWorkspace::new`] and reuse it.
#[derive(Debug, Clone)]
pub struct ChainWorkspace {
    pub(crate) chain_id: u64,
    /// How each joint moves the running frame (derived from the chain once).
    pub(crate) steps: Vec<JointStep>,
    /// Whether the chain's tip placement has a rotation (else it only translates).
    pub(crate) tip_rotated: bool,
    /// `root_T_joint_i` before joint i's own motion (its axis point and direction in the root frame).
    pub(crate) joint_frames: Vec<IsometryMatrix3<f64>>,
    /// Joint axes expressed in the root frame.
    pub(crate) world_axes: Vec<Vector3<f64>>,
    pub(crate) root_t_tip: IsometryMatrix3<f64>,
    pub(crate) jacobian: Matrix6xX<f64>,
}

impl ChainWorkspace {
    /// Allocates the buffers for `chain`.
    pub fn new(chain: &Chain) -> Self {
        let n = chain.dof();
        Self {
            chain_id: chain.id(),
            steps: chain.joints().iter().map(JointStep::new).collect(),
            tip_rotated: *chain.tip_placement().rotation.matrix() != Matrix3::identity(),
            joint_frames: vec![IsometryMatrix3::identity(); n],
            world_axes: vec![Vector3::zeros(); n],
            root_t_tip: IsometryMatrix3::identity(),
            jacobian: Matrix6xX::zeros(n),
        }
    }

    /// Checks that `q` fits `chain` and that this workspace was made for it.
    pub(crate) fn check(&self, chain: &Chain, q: &[f64]) -> Result<(), KinematicsError> {
        if self.chain_id != chain.id() {
            return Err(KinematicsError::WorkspaceMismatch {
                expected: chain.id(),
                found: self.chain_id,
            });
        }
        if q.len() != chain.dof() {
            return Err(KinematicsError::SizeMismatch {
                what: "joint positions",
                given: q.len(),
                required: chain.dof(),
            });
        }
        if let Some((j, &v)) = chain.joints().iter().zip(q).find(|(_, v)| !v.is_finite()) {
            return Err(KinematicsError::NonFinite {
                joint: j.name().to_owned(),
                value: v,
            });
        }
        Ok(())
    }
}
