//! Numerical inverse kinematics: multi-start damped least squares within the
//! joint limits (shrunk by an optional margin). The experiments use it as the
//! paper did, to reject goal poses the arm cannot reach; the controller uses it
//! to plan its posture target (see `control::posture`).

use nalgebra::{Isometry3, Matrix6, UnitQuaternion, Vector6};
use rand::RngExt;

use super::{ChainWorkspace, compute_jacobian};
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
    /// Solutions stay this far inside each joint limit (rad or m).
    pub limit_margin: f64,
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
            limit_margin: 0.0,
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
    /// Scratch: the step of one iteration.
    dq: Vec<f64>,
}

/// The damped-least-squares step `out = Jᵀ (J Jᵀ + δ² I)⁻¹ e` of a 6 × `out.len()`
/// Jacobian (the first `out.len()` columns of `jac`), allocating nothing; `false` when
/// `J Jᵀ + δ² I` is not positive definite (non-finite data).
pub(super) fn damped_step<S>(
    jac: &nalgebra::Matrix<f64, nalgebra::U6, nalgebra::Dyn, S>,
    e: &Vector6<f64>,
    damping: f64,
    out: &mut [f64],
) -> bool
where
    S: nalgebra::storage::Storage<f64, nalgebra::U6, nalgebra::Dyn>,
{
    let mut jjt = Matrix6::<f64>::identity() * (damping * damping);
    for r in 0..6 {
        for c in r..6 {
            let s: f64 = (0..out.len()).map(|k| jac[(r, k)] * jac[(c, k)]).sum();
            jjt[(r, c)] += s;
            if c != r {
                jjt[(c, r)] += s;
            }
        }
    }
    let Some(chol) = jjt.cholesky() else {
        return false;
    };
    let y = chol.solve(e);
    for (k, o) in out.iter_mut().enumerate() {
        *o = (0..6).map(|r| jac[(r, k)] * y[r]).sum();
    }
    true
}

/// The largest `|x|` of `v` (0 when empty).
pub(super) fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// The joint limits IK solutions stay within: the chain's, continuous joints cut to
/// `[−π, π]`, each shrunk by `margin` (a margin larger than half the range collapses
/// to the middle).
pub(super) fn ik_limits(chain: &Chain, margin: f64) -> Vec<PositionLimits> {
    chain
        .position_limits()
        .into_iter()
        .map(|l| {
            let (lower, upper) = (
                l.lower.max(-std::f64::consts::PI),
                l.upper.min(std::f64::consts::PI),
            );
            let m = margin.max(0.0).min(0.5 * (upper - lower));
            PositionLimits {
                lower: lower + m,
                upper: upper - m,
            }
        })
        .collect()
}

/// Fills `q` from `seed` (clamped into `limits`) when it has one value per joint,
/// otherwise uniformly at random within `limits`.
pub(super) fn start_configuration(
    q: &mut [f64],
    seed: &[f64],
    limits: &[PositionLimits],
    rng: &mut impl RngExt,
) {
    if seed.len() == q.len() {
        for (q, (s, l)) in q.iter_mut().zip(seed.iter().zip(limits)) {
            *q = l.clamp(*s);
        }
    } else {
        for (q, l) in q.iter_mut().zip(limits) {
            *q = l.lower + (l.upper - l.lower) * rng.random::<f64>();
        }
    }
}

/// The first success of `once` over `starts` starts: the first from `seed`, the
/// others from random configurations (`once` gets an empty seed).
pub(super) fn multi_start<T>(
    starts: usize,
    seed: &[f64],
    mut once: impl FnMut(&[f64]) -> Option<T>,
) -> Option<T> {
    (0..starts).find_map(|start| once(if start == 0 { seed } else { &[] }))
}

/// The pose error `[p_goal − p; log(R_goal·Rᵀ)]` (m, rad), root frame.
pub(super) fn pose_error(goal: &Isometry3<f64>, current: &Isometry3<f64>) -> Vector6<f64> {
    let dp = goal.translation.vector - current.translation.vector;
    let dr = (goal.rotation * current.rotation.inverse()).scaled_axis();
    Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

impl IkSolver {
    /// A solver for `chain`; continuous joints are sampled in `[−π, π]`.
    ///
    /// ```
    /// use whole_body_servo::kinematics::{IkSettings, IkSolver};
    /// use whole_body_servo::model::RobotModel;
    /// use rand::SeedableRng;
    /// let model = RobotModel::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.urdf")).unwrap();
    /// let chain = model.chain("base_link", "left_arm_virtual_endeffector").unwrap();
    /// let mut ik = IkSolver::new(&chain, IkSettings::default());
    /// let far = nalgebra::Isometry3::translation(3.0, 0.0, 0.5);
    /// let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    /// assert!(ik.solve(&far, &[0.0; 7], &mut rng).is_none());
    /// ```
    pub fn new(chain: &Chain, settings: IkSettings) -> Self {
        Self {
            ws: ChainWorkspace::new(chain),
            chain: chain.clone(),
            limits: ik_limits(chain, settings.limit_margin),
            settings,
            q: vec![0.0; chain.dof()],
            dq: vec![0.0; chain.dof()],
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
        multi_start(self.settings.starts, seed, |s| {
            self.solve_once(goal, s, rng)
        })
    }

    /// One start: from `seed` (clamped into the limits) when it has one value per
    /// joint, otherwise from a uniform random configuration. `None` if it did not converge.
    pub fn solve_once(
        &mut self,
        goal: &Isometry3<f64>,
        seed: &[f64],
        rng: &mut impl RngExt,
    ) -> Option<Vec<f64>> {
        start_configuration(&mut self.q, seed, &self.limits, rng);
        self.descend(goal).then(|| self.q.clone())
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
            if !damped_step(jac, &e, s.damping, &mut self.dq) {
                return false;
            }
            let scale = (s.max_step / max_abs(&self.dq)).min(1.0);
            for ((q, d), l) in self.q.iter_mut().zip(&self.dq).zip(&self.limits) {
                *q = l.clamp(*q + scale * d);
            }
        }
        false
    }
}
