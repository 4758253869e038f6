//! The posture target of the controller's posture term (see [`PostureMode`]).
//!
//! With [`PostureMode::Ik`] the target is the fixed `posture` (weight
//! `posture_weight`) while the tracking term makes progress. When the pose error
//! has not improved for `ik_stall_time` — the arm is in one of the tracking term's
//! local minima, typically pinned at a joint limit — the planner solves the IK of
//! the goal (multi-start damped least squares within the limits), takes the
//! solution nearest to the current configuration, and pulls the arm toward it with
//! the much larger `ik_posture_weight`: a straight joint-space path between two
//! configurations inside the limits stays inside them. Near that configuration
//! (or when the goal moves) the plan is dropped and Cartesian tracking finishes.
//!
//! In `arm_base` mode with `ik_move_base`, when no arm-only solution reaches the goal
//! from where the base stands (the base stopped too far, too close or beside it), the
//! planner solves a whole-body IK instead ([`WholeBodyIk`]: arm joints plus a planar
//! base displacement; for a differential base a turn in place then a straight drive) and pulls the base
//! toward its planned pose with the same weight. That pose is kept relative to the
//! goal, so the base target stays put in the world while the base moves.

use nalgebra::Isometry3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::{ControlParams, PostureMode};
use crate::kinematics::{BaseMotion, IkSettings, IkSolver, WholeBodyIk, planar_pose};
use crate::model::{BaseKind, Chain};

/// Starts of one planning attempt (the first from the current configuration).
const IK_STARTS: usize = 12;
/// Iterations per start.
const IK_ITERATIONS: usize = 100;
/// An improvement of the pose error smaller than this does not count as progress
/// (m; orientation counted as 0.2 m per rad).
const PROGRESS: f64 = 2e-3;
/// The plan is done when every joint is this close to it (rad or m).
const ARRIVED: f64 = 0.05;

/// Vets an IK solution `(arm, whole-body base displacement)` before it becomes the target.
pub(crate) type AcceptPlan<'a> = dyn FnMut(&[f64], Option<[f64; 3]>) -> bool + 'a;

/// Plans and holds the posture target between ticks.
#[derive(Debug, Clone)]
pub(crate) struct PosturePlanner {
    ik: IkSolver,
    /// Whole-body IK (`arm_base` mode with `ik_move_base` only).
    whole_body: Option<WholeBodyIk>,
    rng: ChaCha8Rng,
    /// The IK target, when one is held.
    target: Option<Vec<f64>>,
    /// With a whole-body plan: the planned base pose relative to the goal (`goal_T_base`).
    goal_t_base: Option<Isometry3<f64>>,
    /// The base displacement `[x, y, θ]` still to go (current base frame), this tick.
    base_target: Option<[f64; 3]>,
    /// The goal the target was planned for (base frame).
    planned_for: Option<Isometry3<f64>>,
    /// Best pose error seen since the last progress, and ticks since then.
    best: f64,
    stalled_ticks: u32,
}

impl PosturePlanner {
    pub(crate) fn new(chain: &Chain, params: &ControlParams) -> Self {
        let settings = IkSettings {
            starts: IK_STARTS,
            max_iterations: IK_ITERATIONS,
            limit_margin: params.ik_limit_margin,
            ..IkSettings::default()
        };
        let motion = match (params.mode, params.base_kind) {
            (super::Mode::ArmBase, BaseKind::Omnidirectional) => Some(BaseMotion::Planar),
            (super::Mode::ArmBase, BaseKind::Differential) => Some(BaseMotion::TurnDrive),
            _ => None,
        };
        Self {
            ik: IkSolver::new(chain, settings),
            whole_body: motion
                .filter(|_| params.ik_move_base)
                .map(|m| WholeBodyIk::new(chain, settings, m)),
            goal_t_base: None,
            base_target: None,
            // Fixed seed: the same inputs give the same commands (bag replay relies on it).
            rng: ChaCha8Rng::seed_from_u64(0x0057_0a11),
            target: None,
            planned_for: None,
            best: f64::INFINITY,
            stalled_ticks: 0,
        }
    }

    /// Whether an arm-only IK plan is held (it reaches the goal with the base where it
    /// is: the base waits meanwhile).
    pub(crate) fn locks_base(&self) -> bool {
        self.target.is_some() && self.goal_t_base.is_none()
    }

    /// With a whole-body plan: the base displacement `[x, y, θ]` (m, m, rad; current
    /// base frame) still to go, weighted like the arm's target.
    pub(crate) fn base_target(&self) -> Option<[f64; 3]> {
        self.base_target
    }

    /// The posture target and weight for this tick at positions `q`, with the
    /// goal (base frame) and the current pose error norms (m, rad).
    ///
    /// `accept(arm, base)` vets an IK solution before it becomes the target (the
    /// controller rejects colliding ones; `base` is a whole-body plan's displacement).
    pub(crate) fn update<'a>(
        &'a mut self,
        params: &'a ControlParams,
        q: &[f64],
        goal: &Isometry3<f64>,
        (position_error, orientation_error): (f64, f64),
        accept: &mut AcceptPlan<'_>,
    ) -> (&'a [f64], f64) {
        if params.posture_mode == PostureMode::Fixed {
            return (&params.posture, params.posture_weight);
        }
        // A goal that moved invalidates the plan and the progress record.
        let moved = self.planned_for.is_some_and(|g| {
            (g.translation.vector - goal.translation.vector).norm() > params.ik_replan_distance
                || g.rotation.angle_to(&goal.rotation) > params.ik_replan_angle
        });
        if moved {
            self.drop_plan();
            self.planned_for = None;
        }
        self.base_target = self.goal_t_base.map(|g| {
            let b = goal * g;
            [
                b.translation.x,
                b.translation.y,
                b.rotation.euler_angles().2,
            ]
        });
        if let Some(t) = &self.target {
            let arm_there = max_abs_diff(t, q) < ARRIVED;
            let base_there = self
                .base_target
                .is_none_or(|d| d.iter().all(|v| v.abs() < ARRIVED));
            if arm_there && base_there {
                self.drop_plan();
            }
        }
        let error = position_error + 0.2 * orientation_error;
        if error < self.best - PROGRESS {
            self.best = error;
            self.stalled_ticks = 0;
        } else {
            self.stalled_ticks = self.stalled_ticks.saturating_add(1);
        }
        let stalled = f64::from(self.stalled_ticks) >= params.ik_stall_time * params.rate;
        let reached = position_error <= params.position_tolerance
            && orientation_error <= params.orientation_tolerance;
        if self.target.is_none() && stalled && !reached {
            self.target = self.nearest_solution(goal, q, accept);
            if self.target.is_none() {
                if let Some((arm, base)) = self.nearest_whole_body_solution(goal, q, accept) {
                    self.target = Some(arm);
                    self.goal_t_base = Some(goal.inverse() * planar_pose(base));
                    self.base_target = Some(base);
                }
            }
            self.planned_for = Some(*goal);
            // Whether or not a plan was found, wait a full stall period before the next attempt.
            self.stalled_ticks = 0;
            self.best = error;
        }
        match &self.target {
            Some(t) => (t, params.ik_posture_weight),
            None => (&params.posture, params.posture_weight),
        }
    }

    /// Drops the plan and the progress record.
    fn drop_plan(&mut self) {
        self.target = None;
        self.goal_t_base = None;
        self.base_target = None;
        self.best = f64::INFINITY;
    }

    /// The whole-body solution (arm, base `[x, y, θ]`) nearest to `q` and the base
    /// where it is (max-norm over joints and base coordinates), over all starts.
    fn nearest_whole_body_solution(
        &mut self,
        goal: &Isometry3<f64>,
        q: &[f64],
        accept: &mut AcceptPlan<'_>,
    ) -> Option<(Vec<f64>, [f64; 3])> {
        let ik = self.whole_body.as_mut()?;
        let rng = &mut self.rng;
        let best = nearest_of_starts(
            q,
            |seed| {
                ik.solve_once(goal, seed, rng)
                    .filter(|sol| accept(&sol.q, Some(sol.base)))
            },
            |sol| max_abs_diff(&sol.q, q).max(sol.base.iter().fold(0.0, |m, b| m.max(b.abs()))),
        )?;
        Some((best.q, best.base))
    }

    /// The accepted IK solution nearest to `q` (max-norm) over all starts that converge.
    fn nearest_solution(
        &mut self,
        goal: &Isometry3<f64>,
        q: &[f64],
        accept: &mut AcceptPlan<'_>,
    ) -> Option<Vec<f64>> {
        let (ik, rng) = (&mut self.ik, &mut self.rng);
        nearest_of_starts(
            q,
            |seed| {
                ik.solve_once(goal, seed, rng)
                    .filter(|sol| accept(sol, None))
            },
            |sol| max_abs_diff(sol, q),
        )
    }
}

/// The largest `|a_i − b_i|`.
fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}

/// Over [`IK_STARTS`] starts of `once` (the first seeded with `q`, the others with an
/// empty seed: random), the solution with the smallest `distance`.
fn nearest_of_starts<T>(
    q: &[f64],
    mut once: impl FnMut(&[f64]) -> Option<T>,
    distance: impl Fn(&T) -> f64,
) -> Option<T> {
    let mut best: Option<(f64, T)> = None;
    for start in 0..IK_STARTS {
        let seed = if start == 0 { q } else { &[] };
        if let Some(sol) = once(seed) {
            let d = distance(&sol);
            if best.as_ref().is_none_or(|(bd, _)| d < *bd) {
                best = Some((d, sol));
            }
        }
    }
    best.map(|(_, s)| s)
}
