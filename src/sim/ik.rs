//! Numerical inverse kinematics: multi-start damped least squares within the
//! joint limits. The experiments use it as the paper did: to reject goal poses
//! the arm cannot reach, before a trial starts.

use nalgebra::{Isometry3, Matrix6, UnitQuaternion, Vector6};
use rand::RngExt;

use crate::kinematics::{ChainWorkspace, compute_jacobian};
use crate::model::{Chain, PositionLimits};

/// Settings of [`IkSolver`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkSettings {
    /// Number of starts (the first from the given seed, the others uniform in the limits).
    pub starts: usize,
    /// Iterations per start.
    pub max_iterations: usize,
    /// Damping λ of `Jᵀ(JJᵀ + λ²I)⁻¹e` (m / rad).
    pub damping: f64,
    /// Largest joint step per iteration (rad or m).
    pub max_step: f64,
    /// Position tolerance of a solution (m).
    pub position_tolerance: f64,
    /// Orientation tolerance of a solution (rad).
    pub orientation_tolerance: f64,
}

impl Default for IkSettings {
    fn default() -> Self {
        Self {
            starts: 24,
            max_iterations: 150,
            damping: 0.05,
            max_step: 0.3,
            position_tolerance: 1e-3,
            orientation_tolerance: 5e-3,
        }
    }
}

/// Multi-start damped-least-squares IK for one chain (positions clamped to the limits).
#[derive(Debug, Clone)]
pub struct IkSolver {
    chain: Chain,
    ws: ChainWorkspace,
    limits: Vec<PositionLimits>,
    settings: IkSettings,
    q: Vec<f64>,
}

/// The pose error `[p_goal − p; log(R_goal·Rᵀ)]` (m, rad), base frame.
pub fn pose_error(goal: &Isometry3<f64>, current: &Isometry3<f64>) -> Vector6<f64> {
    let dp = goal.translation.vector - current.translation.vector;
    let dr = (goal.rotation * current.rotation.inverse()).scaled_axis();
    Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

impl IkSolver {
    /// A solver for `chain`; continuous joints are sampled in `[−π, π]`.
    pub fn new(chain: &Chain, settings: IkSettings) -> Self {
        let limits = chain
            .position_limits()
            .into_iter()
            .map(|l| PositionLimits {
                lower: l.lower.max(-std::f64::consts::PI),
                upper: l.upper.min(std::f64::consts::PI),
            })
            .collect();
        Self {
            ws: ChainWorkspace::new(chain),
            chain: chain.clone(),
            limits,
            settings,
            q: vec![0.0; chain.dof()],
        }
    }

    /// Joint positions inside the limits that put the tip at `goal` (root frame)
    /// within the tolerances, or `None` if no start converged.
    pub fn solve(
        &mut self,
        goal: &Isometry3<f64>,
        seed: &[f64],
        rng: &mut impl RngExt,
    ) -> Option<Vec<f64>> {
        for start in 0..self.settings.starts {
            if start == 0 && seed.len() == self.q.len() {
                for (q, (s, l)) in self.q.iter_mut().zip(seed.iter().zip(&self.limits)) {
                    *q = l.clamp(*s);
                }
            } else {
                for (q, l) in self.q.iter_mut().zip(&self.limits) {
                    *q = l.lower + (l.upper - l.lower) * rng.random::<f64>();
                }
            }
            if self.descend(goal) {
                return Some(self.q.clone());
            }
        }
        None
    }

    fn descend(&mut self, goal: &Isometry3<f64>) -> bool {
        let s = self.settings;
        for _ in 0..s.max_iterations {
            let Ok((tip, jac)) = compute_jacobian(&self.chain, &mut self.ws, &self.q) else {
                return false;
            };
            let current = Isometry3::from_parts(
                tip.translation,
                UnitQuaternion::from_rotation_matrix(&tip.rotation),
            );
            let e = pose_error(goal, &current);
            if e.fixed_rows::<3>(0).norm() < s.position_tolerance
                && e.fixed_rows::<3>(3).norm() < s.orientation_tolerance
            {
                return true;
            }
            let jjt: Matrix6<f64> =
                jac * jac.transpose() + Matrix6::identity() * (s.damping * s.damping);
            let Some(chol) = jjt.cholesky() else {
                return false;
            };
            let dq = jac.transpose() * chol.solve(&e);
            let scale = (s.max_step / dq.amax()).min(1.0);
            for ((q, d), l) in self.q.iter_mut().zip(dq.iter()).zip(&self.limits) {
                *q = l.clamp(*q + scale * d);
            }
        }
        false
    }
}
