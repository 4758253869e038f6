//! Whole-body inverse kinematics of a mobile manipulator: arm joint positions and a
//! planar displacement of the base that together put the tip at a goal pose.
//!
//! Damped least squares as in [`super::IkSolver`], on the arm joints plus the base's
//! planar pose `(x, y, θ)` relative to where the base is now (the root frame of the
//! chain, REP 103: x forward, z up). An omnidirectional base may move in `x`, `y` and
//! turn; a differential base either drives straight along its heading (`x`,
//! [`BaseMotion::Forward`]) or turns in place and then drives straight
//! ([`BaseMotion::TurnDrive`]): motions it can follow without moving sideways.

use nalgebra::{Isometry3, Matrix6xX, Translation3, UnitQuaternion, Vector3};
use rand::RngExt;

use super::ik::{
    IkAttempt, IkProgress, StartRecord, continuous_joints, damped_step, ik_limits, max_abs,
    multi_start, pose_error, start_configuration, step_within,
};
use super::{ChainWorkspace, IkSettings, compute_jacobian, to_isometry};
use crate::model::{Chain, PositionLimits};

/// The base motions a [`WholeBodyIk`] solution may use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BaseMotion {
    /// Translation in `x` and `y` and rotation about `z` (omnidirectional base).
    Planar,
    /// Translation along the base's `x` axis only (a differential base that keeps its
    /// heading).
    Forward,
    /// A turn in place by `θ`, then a straight drive of `d ≥ 0` along the new heading:
    /// the pose `(d cos θ, d sin θ, θ)` (a differential base reaching a goal beside or
    /// behind it, facing where it drives).
    TurnDrive,
}

impl BaseMotion {
    /// Number of base variables in the IK (3 or 1).
    #[must_use]
    pub fn dof(self) -> usize {
        match self {
            Self::Planar => 3,
            Self::Forward => 1,
            Self::TurnDrive => 2,
        }
    }
}

/// A whole-body IK solution.
#[derive(Debug, Clone, PartialEq)]
pub struct WholeBodySolution {
    /// Arm joint positions (rad or m, chain order), inside the limits.
    pub q: Vec<f64>,
    /// The base's new planar pose `[x, y, θ]` in the current base frame (m, m, rad).
    pub base: [f64; 3],
}

impl WholeBodySolution {
    /// The new base pose as an isometry of the current base frame (a rotation about z).
    #[must_use]
    pub fn base_pose(&self) -> Isometry3<f64> {
        planar_pose(self.base)
    }
}

/// The planar pose `[x, y, θ]` as an isometry (translation in the xy-plane, yaw θ).
#[must_use]
pub fn planar_pose([x, y, theta]: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(x, y, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta),
    )
}

/// Multi-start damped-least-squares IK over the arm joints and the base.
#[derive(Debug, Clone)]
pub struct WholeBodyIk {
    chain: Chain,
    ws: ChainWorkspace,
    limits: Vec<PositionLimits>,
    settings: IkSettings,
    motion: BaseMotion,
    /// Largest base translation per iteration (m).
    max_base_step: f64,
    q: Vec<f64>,
    base: [f64; 3],
    /// `[d, θ]` of a [`BaseMotion::TurnDrive`] solution in progress.
    turn_drive: [f64; 2],
    jac: Matrix6xX<f64>,
    /// Scratch: the step `[Δq; Δbase]` of one iteration.
    dv: Vec<f64>,
    /// The start in progress.
    record: StartRecord,
    /// Which joints are continuous (wrapped into `[−π, π]`, not clamped).
    wraps: Vec<bool>,
}

impl WholeBodyIk {
    /// A solver for `chain` (root = the mobile base frame) with base `motion`. Each start
    /// begins with the base where it is; base steps are bounded by `settings.max_step`
    /// (m or rad) like the joints'.
    ///
    /// ```
    /// use whole_body_servo::kinematics::*;
    /// use whole_body_servo::model::RobotModel;
    /// use rand::SeedableRng;
    /// let model = RobotModel::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.urdf")).unwrap();
    /// let chain = model.chain("base_link", "left_arm_virtual_endeffector").unwrap();
    /// let q = [0.0, 0.5, 0.0, 1.0, 0.0, 0.5, 0.0];
    /// let mut ws = ChainWorkspace::new(&chain);
    /// let tip = compute_forward_kinematics(&chain, &mut ws, &q).unwrap();
    /// let here = whole_body_servo::kinematics::to_isometry(tip);
    /// // The same pose 2.5 m ahead: out of the arm's reach, not of the whole body's.
    /// let far = planar_pose([2.5, 0.0, 0.0]) * here;
    /// let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    /// assert!(IkSolver::new(&chain, IkSettings::default()).solve(&far, &q, &mut rng).is_none());
    /// let mut ik = WholeBodyIk::new(&chain, IkSettings::default(), BaseMotion::Forward);
    /// let sol = ik.solve(&far, &q, &mut rng).unwrap();
    /// assert!(sol.base[0] > 1.5 && sol.base[1] == 0.0);
    /// ```
    #[must_use]
    pub fn new(chain: &Chain, settings: IkSettings, motion: BaseMotion) -> Self {
        let n = chain.dof();
        Self {
            ws: ChainWorkspace::new(chain),
            chain: chain.clone(),
            limits: ik_limits(chain, settings.limit_margin),
            settings,
            motion,
            max_base_step: settings.max_step,
            q: vec![0.0; n],
            base: [0.0; 3],
            turn_drive: [0.0; 2],
            jac: Matrix6xX::zeros(n + motion.dof()),
            dv: vec![0.0; n + motion.dof()],
            record: StartRecord::new(),
            wraps: continuous_joints(chain),
        }
    }

    /// Moves each continuous joint of the arm solution by whole turns to within π of
    /// `reference` (see [`Chain::unwrap_toward`]); solutions are otherwise in `[−π, π]`
    /// for continuous joints.
    pub fn unwrap_solution_toward(&mut self, reference: &[f64]) {
        self.chain.unwrap_toward(&mut self.q, reference);
    }

    /// Arm joint positions and a base pose that put the tip at `goal` (current base
    /// frame) within the tolerances, or `None` if no start converged. The first start
    /// is the arm at `seed` (when it has one value per joint), the others uniform.
    pub fn solve(
        &mut self,
        goal: &Isometry3<f64>,
        seed: &[f64],
        rng: &mut impl RngExt,
    ) -> Option<WholeBodySolution> {
        multi_start(self.settings.starts, seed, |s| {
            self.solve_once(goal, s, rng)
        })
    }

    /// One start: the arm at `seed` (clamped into the limits) when it has one value per
    /// joint, otherwise uniform within them; the base where it is.
    pub fn solve_once(
        &mut self,
        goal: &Isometry3<f64>,
        seed: &[f64],
        rng: &mut impl RngExt,
    ) -> Option<WholeBodySolution> {
        self.attempt(goal, seed, rng)
            .converged
            .then(|| WholeBodySolution {
                q: self.q.clone(),
                base: self.base,
            })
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
        self.base = [0.0; 3];
        self.turn_drive = [0.0; 2];
        self.record = StartRecord::new();
    }

    /// Runs at most `budget` more iterations of the start begun last, toward `goal`
    /// (current base frame); returns where it stands and the iterations this call ran.
    /// A start run in several calls ends exactly as one run in a single call.
    pub fn resume(&mut self, goal: &Isometry3<f64>, budget: usize) -> (IkProgress, usize) {
        let first = self.record.iterations;
        let progress = self.descend(goal, budget);
        (progress, self.record.iterations - first)
    }

    /// The last attempt's arm joint positions (rad or m, chain order) and base pose
    /// `[x, y, θ]` (m, m, rad; current base frame): a solution when it converged.
    #[must_use]
    pub fn solution(&self) -> (&[f64], [f64; 3]) {
        (&self.q, self.base)
    }

    fn descend(&mut self, goal: &Isometry3<f64>, budget: usize) -> IkProgress {
        let s = self.settings;
        let n = self.q.len();
        let first = self.record.iterations;
        while self.record.iterations - first < budget {
            let Ok((tip, arm_jac)) = compute_jacobian(&self.chain, &mut self.ws, &self.q) else {
                return IkProgress::Failed;
            };
            let base = planar_pose(self.base);
            let current = base * to_isometry(tip);
            let axes = s.goal_axes;
            let e = if axes.is_all() {
                pose_error(goal, &current)
            } else {
                nalgebra::Vector6::from(axes.pose_error(goal, &current).error)
            };
            if let Some(end) = self.record.judge(&e, &s) {
                return end;
            }
            // Arm columns rotated into the current base frame; base columns for
            // increments of [x, y, θ] (θ about the base origin's z).
            let r = base.rotation.to_rotation_matrix();
            for c in 0..n {
                let lin = r * arm_jac.fixed_view::<3, 1>(0, c);
                let ang = r * arm_jac.fixed_view::<3, 1>(3, c);
                for k in 0..3 {
                    self.jac[(k, c)] = lin[k];
                    self.jac[(k + 3, c)] = ang[k];
                }
            }
            let p = current.translation.vector;
            let (c0, s0) = (self.base[2].cos(), self.base[2].sin());
            let turn_drive_columns: [[f64; 6]; 2];
            let columns: &[[f64; 6]] = match self.motion {
                BaseMotion::Planar => &[
                    [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                    [0.0, 1.0, 0.0, 0.0, 0.0, 0.0],
                    [
                        -(p.y - self.base[1]),
                        p.x - self.base[0],
                        0.0,
                        0.0,
                        0.0,
                        1.0,
                    ],
                ],
                BaseMotion::Forward => &[[c0, s0, 0.0, 0.0, 0.0, 0.0]],
                BaseMotion::TurnDrive => {
                    let [d, _] = self.turn_drive;
                    turn_drive_columns = [
                        [c0, s0, 0.0, 0.0, 0.0, 0.0],
                        [
                            -d * s0 - (p.y - self.base[1]),
                            d * c0 + (p.x - self.base[0]),
                            0.0,
                            0.0,
                            0.0,
                            1.0,
                        ],
                    ];
                    &turn_drive_columns
                }
            };
            for (k, col) in columns.iter().enumerate() {
                for (row, v) in col.iter().enumerate() {
                    self.jac[(row, n + k)] = *v;
                }
            }
            if !axes.is_all() {
                axes.express_jacobian(goal, &mut self.jac, true);
            }
            let dv = &mut self.dv;
            if !damped_step(&self.jac, &e, s.damping, dv) || dv.iter().any(|v| !v.is_finite()) {
                return IkProgress::Failed;
            }
            let scale = (s.max_step / max_abs(&dv[..n]))
                .min(self.max_base_step / max_abs(&dv[n..]))
                .min(1.0);
            for (((q, d), l), wraps) in self
                .q
                .iter_mut()
                .zip(dv.iter())
                .zip(&self.limits)
                .zip(&self.wraps)
            {
                *q = step_within(*q, scale * d, l, *wraps);
            }
            match self.motion {
                BaseMotion::Planar => {
                    for k in 0..3 {
                        self.base[k] += scale * dv[n + k];
                    }
                }
                BaseMotion::Forward => {
                    self.base[0] += scale * dv[n];
                }
                BaseMotion::TurnDrive => {
                    // Forward only: the base faces where it drives (the camera, the
                    // heading barrier), never reversing toward a goal behind it.
                    self.turn_drive[0] = (self.turn_drive[0] + scale * dv[n]).max(0.0);
                    self.turn_drive[1] += scale * dv[n + 1];
                    let [d, theta] = self.turn_drive;
                    self.base = [d * theta.cos(), d * theta.sin(), theta];
                }
            }
        }
        IkProgress::Running
    }
}
