//! The whole-body ("extended") Jacobian of paper eq. (3): arm columns plus base columns.

use nalgebra::{Matrix6xX, Vector3};

use super::KinematicsError;
use crate::model::BaseKind;

/// `J_ext = [J_arm(q) | J_base]`, 6 × (n + base dof), expressed in the base frame.
///
/// The chain must be rooted at the mobile base's frame (`base_link`), so that
/// the tip position `(x, y)` is in that frame. The base columns are the tip
/// twists per unit base velocity, `[linear; angular]`:
///
/// * omnidirectional `[ẋ, ẏ, θ̇]`: `[1,0,0,0,0,0]ᵀ`, `[0,1,0,0,0,0]ᵀ`, `[−y, x, 0, 0, 0, 1]ᵀ`;
/// * differential `[ẋ, θ̇]`: `[1,0,0,0,0,0]ᵀ`, `[−y, x, 0, 0, 0, 1]ᵀ`;
/// * none: no column.
///
/// The matrix is allocated once by [`ExtendedJacobian::new`]; [`ExtendedJacobian::update`]
/// refills it without allocating.
#[derive(Debug, Clone)]
pub struct ExtendedJacobian {
    base: BaseKind,
    arm_dof: usize,
    matrix: Matrix6xX<f64>,
}

impl ExtendedJacobian {
    /// Allocates a 6 × (arm_dof + base.dof()) matrix of zeros.
    pub fn new(arm_dof: usize, base: BaseKind) -> Self {
        let mut matrix = Matrix6xX::zeros(arm_dof + base.dof());
        // The constant entries of the base columns.
        match base {
            BaseKind::None => {}
            BaseKind::Omnidirectional => {
                matrix[(0, arm_dof)] = 1.0;
                matrix[(1, arm_dof + 1)] = 1.0;
                matrix[(5, arm_dof + 2)] = 1.0;
            }
            BaseKind::Differential => {
                matrix[(0, arm_dof)] = 1.0;
                matrix[(5, arm_dof + 1)] = 1.0;
            }
        }
        Self {
            base,
            arm_dof,
            matrix,
        }
    }

    /// The base kind the columns were laid out for.
    pub fn base(&self) -> BaseKind {
        self.base
    }

    /// Refills the matrix from the arm Jacobian (6 × arm_dof, base frame) and the
    /// tip position in the base frame (m).
    pub fn update(
        &mut self,
        arm_jacobian: &Matrix6xX<f64>,
        base_p_tip: &Vector3<f64>,
    ) -> Result<&Matrix6xX<f64>, KinematicsError> {
        if arm_jacobian.ncols() != self.arm_dof {
            return Err(KinematicsError::SizeMismatch {
                what: "arm Jacobian columns",
                given: arm_jacobian.ncols(),
                required: self.arm_dof,
            });
        }
        self.matrix
            .columns_mut(0, self.arm_dof)
            .copy_from(arm_jacobian);
        let yaw_col = match self.base {
            BaseKind::None => return Ok(&self.matrix),
            BaseKind::Omnidirectional => self.arm_dof + 2,
            BaseKind::Differential => self.arm_dof + 1,
        };
        self.matrix[(0, yaw_col)] = -base_p_tip.y;
        self.matrix[(1, yaw_col)] = base_p_tip.x;
        Ok(&self.matrix)
    }

    /// The matrix as last updated.
    pub fn matrix(&self) -> &Matrix6xX<f64> {
        &self.matrix
    }
}
