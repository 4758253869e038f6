//! Numerical inverse kinematics: multi-start damped least squares within the
//! joint limits (shrunk by an optional margin). The experiments use it as the
//! paper did, to reject goal poses the arm cannot reach; the controller uses it
//! to plan its posture target (see `control::posture`).

use nalgebra::{Isometry3, Matrix6, Matrix6xX, Vector6};
use rand::RngExt;

use super::{ChainWorkspace, GoalAxes, compute_jacobian, to_isometry};
use crate::model::{Chain, JointKind, PositionLimits, wrap_angle};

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
    /// A start whose error (position in m plus 0.2 × orientation in rad) has not fallen
    /// below 0.99 × its best for this many iterations gives up (pinned at a joint
    /// limit, or the goal out of reach); 0: every start runs `max_iterations`.
    pub stall_iterations: usize,
    /// The components of the goal pose solved for (default all six; see [`GoalAxes`]):
    /// a 5-DoF arm solves `[x, y, z, rx, ry]`. The tolerances apply to the constrained
    /// components.
    pub goal_axes: GoalAxes,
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
            stall_iterations: 0,
            goal_axes: GoalAxes::ALL,
        }
    }
}

/// What one IK start did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct IkAttempt {
    /// Whether it reached the goal within the tolerances.
    pub converged: bool,
    /// Iterations it took (each one FK + Jacobian + a 6 × 6 Cholesky solve).
    pub iterations: usize,
}

/// Where a resumable IK start stands (see [`IkSolver::resume`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IkProgress {
    /// It goes on at the next call.
    Running,
    /// It reached the goal within the tolerances.
    Converged,
    /// It ran out of iterations, stalled, or met non-finite data.
    Failed,
}

/// The iteration count and progress record of a start in progress, shared by
/// [`IkSolver`] and [`super::WholeBodyIk`].
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct StartRecord {
    /// Iterations done.
    pub(super) iterations: usize,
    /// Smallest error so far (m + 0.2 × rad), and the iteration it was reached at.
    best: f64,
    best_at: usize,
    /// The error (m + 0.2 × rad) at the last judged configuration.
    last: f64,
}

impl StartRecord {
    pub(super) fn new() -> Self {
        Self {
            iterations: 0,
            best: f64::INFINITY,
            best_at: 0,
            last: f64::INFINITY,
        }
    }

    /// Whether the start has converged at pose error `e`, and otherwise whether it has
    /// stalled (`settings.stall_iterations`) or used its iterations: `None` to go on.
    /// Counts the iteration.
    pub(super) fn judge(&mut self, e: &Vector6<f64>, s: &IkSettings) -> Option<IkProgress> {
        let (pos, rot) = (e.fixed_rows::<3>(0).norm(), e.fixed_rows::<3>(3).norm());
        self.iterations += 1;
        let error = pos + 0.2 * rot;
        self.last = error;
        if pos < s.position_tolerance && rot < s.orientation_tolerance {
            return Some(IkProgress::Converged);
        }
        if error < 0.99 * self.best {
            self.best = error;
            self.best_at = self.iterations;
        }
        let stalled =
            s.stall_iterations > 0 && self.iterations - self.best_at >= s.stall_iterations;
        (stalled || self.iterations >= s.max_iterations).then_some(IkProgress::Failed)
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
    /// The start in progress.
    record: StartRecord,
    /// With [`Self::begin_tracking`]: the most the pose error may count in one
    /// iteration's step (m; orientation at 0.2 m per rad).
    task_step: Option<f64>,
    /// Scratch of a tracking start: the Jacobian without the joints held at a limit.
    jac_free: Matrix6xX<f64>,
    /// Scratch: the Jacobian in the frame of the constrained error (`goal_axes`).
    jac_axes: Matrix6xX<f64>,
    /// Which joints are continuous (wrapped into `[−π, π]`, not clamped).
    wraps: Vec<bool>,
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

/// Fills `q` from `seed` (clamped into `limits`; a continuous joint's wrapped into
/// `[−π, π]` instead, `wraps[k]`) when it has one value per joint, otherwise uniformly
/// at random within `limits`.
pub(super) fn start_configuration(
    q: &mut [f64],
    seed: &[f64],
    limits: &[PositionLimits],
    wraps: &[bool],
    rng: &mut impl RngExt,
) {
    if seed.len() == q.len() {
        for ((q, (s, l)), wraps) in q.iter_mut().zip(seed.iter().zip(limits)).zip(wraps) {
            *q = if *wraps { wrap_angle(*s) } else { l.clamp(*s) };
        }
    } else {
        for (q, l) in q.iter_mut().zip(limits) {
            *q = l.lower + (l.upper - l.lower) * rng.random::<f64>();
        }
    }
}

/// Which joints of `chain` are continuous: IK wraps them into `[−π, π]` where it clamps
/// the others into their limits.
pub(super) fn continuous_joints(chain: &Chain) -> Vec<bool> {
    chain
        .joints()
        .iter()
        .map(|j| j.kind() == JointKind::Continuous)
        .collect()
}

/// `q + step` kept inside `limit`: clamped, or for a continuous joint (`wraps`)
/// wrapped into `[−π, π]`.
pub(super) fn step_within(q: f64, step: f64, limit: &PositionLimits, wraps: bool) -> f64 {
    if wraps {
        wrap_angle(q + step)
    } else {
        limit.clamp(q + step)
    }
}

/// The pose error of `current` against `goal` for `axes` and the Jacobian rows that map
/// onto it: with every axis, `[p_goal − p; log(R_goal·Rᵀ)]` (m, rad, root frame) and
/// `jac` as it is; otherwise [`GoalAxes::pose_error`]'s constrained error, with `jac`
/// expressed in its frame and the free rows zeroed.
pub(super) fn tracked_error(
    axes: &GoalAxes,
    goal: &Isometry3<f64>,
    current: &Isometry3<f64>,
    jac: &mut Matrix6xX<f64>,
) -> Vector6<f64> {
    if axes.is_all() {
        return pose_error(goal, current);
    }
    axes.express_jacobian(goal, jac, true);
    Vector6::from(axes.pose_error(goal, current).error)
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
            record: StartRecord::new(),
            task_step: None,
            jac_free: Matrix6xX::zeros(chain.dof()),
            jac_axes: Matrix6xX::zeros(chain.dof()),
            wraps: continuous_joints(chain),
        }
    }

    /// The chain it solves for.
    #[must_use]
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// Moves each continuous joint of [`Self::solution`] by whole turns to within π of
    /// `reference` (see [`Chain::unwrap_toward`]): the same pose, reached the short way
    /// from there. Solutions are otherwise in `[−π, π]` for continuous joints.
    pub fn unwrap_solution_toward(&mut self, reference: &[f64]) {
        self.chain.unwrap_toward(&mut self.q, reference);
    }

    /// Joint positions inside the limits (continuous joints in `[−π, π]`) that put the
    /// tip at `goal` (root frame) within the tolerances, or `None` if no start converged.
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
        self.attempt(goal, seed, rng)
            .converged
            .then(|| self.q.clone())
    }

    /// One start as [`Self::solve_once`], allocating nothing: on convergence the
    /// solution is [`Self::solution`] until the next attempt.
    pub fn attempt(
        &mut self,
        goal: &Isometry3<f64>,
        seed: &[f64],
        rng: &mut impl RngExt,
    ) -> IkAttempt {
        self.begin(seed, rng);
        let (progress, _) = self.resume(goal, usize::MAX);
        IkAttempt {
            converged: progress == IkProgress::Converged,
            iterations: self.record.iterations,
        }
    }

    /// Begins a start (from `seed` as in [`Self::solve_once`]) to be run by [`Self::resume`].
    pub fn begin(&mut self, seed: &[f64], rng: &mut impl RngExt) {
        start_configuration(&mut self.q, seed, &self.limits, &self.wraps, rng);
        self.record = StartRecord::new();
        self.task_step = None;
    }

    /// Begins a start from `seed` that follows the pose error the way resolved-rate
    /// tracking does: each iteration steps toward at most `task_step` of it (m, the
    /// orientation counted at 0.2 m per rad) instead of all of it, so the joints move
    /// along the path a Cartesian controller would take from `seed` rather than jumping
    /// to wherever a full Gauss–Newton step lands. Its solution is (nearly) the one
    /// tracking heads for.
    pub fn begin_tracking(&mut self, seed: &[f64], task_step: f64, rng: &mut impl RngExt) {
        self.begin(seed, rng);
        self.task_step = Some(task_step);
    }

    /// Runs at most `budget` more iterations of the start begun last, toward `goal`
    /// (root frame); returns where it stands and the iterations this call ran. A start
    /// run in several calls ends exactly as one run in a single call.
    pub fn resume(&mut self, goal: &Isometry3<f64>, budget: usize) -> (IkProgress, usize) {
        let first = self.record.iterations;
        let progress = self.descend(goal, budget);
        (progress, self.record.iterations - first)
    }

    /// Iterations of the current (or last) start so far.
    #[must_use]
    pub fn iterations(&self) -> usize {
        self.record.iterations
    }

    /// The joint positions of the last attempt (rad or m, chain order): a solution
    /// when that attempt converged.
    #[must_use]
    pub fn solution(&self) -> &[f64] {
        &self.q
    }

    /// The pose error (m + 0.2 × rad) of [`Self::solution`] as the last iteration judged
    /// it: how far short of the goal a start that failed ended (`+∞` before the first
    /// iteration).
    #[must_use]
    pub fn last_error(&self) -> f64 {
        self.record.last
    }

    fn descend(&mut self, goal: &Isometry3<f64>, budget: usize) -> IkProgress {
        let s = self.settings;
        let first = self.record.iterations;
        while self.record.iterations - first < budget {
            let Ok((tip, jac)) = compute_jacobian(&self.chain, &mut self.ws, &self.q) else {
                return IkProgress::Failed;
            };
            let current = to_isometry(tip);
            let axes = s.goal_axes;
            let e = if axes.is_all() {
                pose_error(goal, &current)
            } else {
                self.jac_axes.copy_from(jac);
                tracked_error(&axes, goal, &current, &mut self.jac_axes)
            };
            let jac = if axes.is_all() { jac } else { &self.jac_axes };
            if let Some(end) = self.record.judge(&e, &s) {
                return end;
            }
            if let Some(step) = self.task_step {
                // Resolved-rate tracking: a bounded share of the error, and a joint held
                // at its limit leaves the others to make up its share (as the
                // controller's barrier does), rather than pinning the start there.
                // The error's size as the judge just measured it.
                let size = self.record.last;
                let e = if size > step { e * (step / size) } else { e };
                self.jac_free.copy_from(jac);
                let mut ok = damped_step(&self.jac_free, &e, s.damping, &mut self.dq);
                for _ in 0..self.q.len() {
                    let mut held = false;
                    for (k, (q, l)) in self.q.iter().zip(&self.limits).enumerate() {
                        let d = self.dq[k];
                        let pushing = !self.wraps[k]
                            && ((*q <= l.lower && d < 0.0) || (*q >= l.upper && d > 0.0));
                        if pushing && self.jac_free.column(k).iter().any(|x| *x != 0.0) {
                            self.jac_free.column_mut(k).fill(0.0);
                            held = true;
                        }
                    }
                    if !ok || !held {
                        break;
                    }
                    ok = damped_step(&self.jac_free, &e, s.damping, &mut self.dq);
                }
                if !ok {
                    return IkProgress::Failed;
                }
            } else if !damped_step(jac, &e, s.damping, &mut self.dq) {
                return IkProgress::Failed;
            }
            let scale = (s.max_step / max_abs(&self.dq)).min(1.0);
            for (((q, d), l), wraps) in self
                .q
                .iter_mut()
                .zip(&self.dq)
                .zip(&self.limits)
                .zip(&self.wraps)
            {
                *q = step_within(*q, scale * d, l, *wraps);
            }
        }
        IkProgress::Running
    }
}
