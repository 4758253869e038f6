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
/// A plan whose remaining distance (max-norm, rad or m) has not shrunk by this much for
/// `ik_stall_time` is blocked (a damper row holds the arm on its way): it is dropped and
/// another solution is planned at once.
const PLAN_PROGRESS: f64 = 0.01;
/// Spacing (max-norm, rad or m) of the configurations at which a plan's straight
/// joint-space path is checked for clearance, and the most checked per candidate.
const PATH_STEP: f64 = 0.1;
const PATH_POINTS: usize = 24;
/// Plans found blocked for the current goal, not planned again (nearer than [`ARRIVED`]·2).
const BLOCKED_CAPACITY: usize = 8;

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
    /// While a plan is held: the smallest remaining distance to it so far, and ticks
    /// since it last shrank by [`PLAN_PROGRESS`].
    plan_best: f64,
    plan_stalled_ticks: u32,
    /// Targets (arm) found blocked for the current goal.
    blocked: Vec<Vec<f64>>,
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
            plan_best: f64::INFINITY,
            plan_stalled_ticks: 0,
            blocked: Vec::with_capacity(BLOCKED_CAPACITY),
        }
    }

    /// Whether an arm-only IK plan is held (it reaches the goal with the base where it
    /// is: the base waits meanwhile).
    pub(crate) fn locks_base(&self) -> bool {
        self.target.is_some() && self.goal_t_base.is_none()
    }

    /// Whether an IK plan (arm-only or whole-body) is held.
    pub(crate) fn holds_plan(&self) -> bool {
        self.target.is_some()
    }

    /// With a whole-body plan: the base displacement `[x, y, θ]` (m, m, rad; current
    /// base frame) still to go, weighted like the arm's target.
    pub(crate) fn base_target(&self) -> Option<[f64; 3]> {
        self.base_target
    }

    /// The posture target and weight for this tick at positions `q`, with the
    /// goal (base frame) and the current pose error norms (m, rad).
    ///
    /// `base_step` is the base's displacement `[x, y, θ]` since the last tick (the last
    /// command times Δt, in the last tick's base frame): a goal fixed in the world moves
    /// by its inverse in the base frame, which is not a goal motion.
    ///
    /// `accept(arm, base)` vets an IK solution before it becomes the target (the
    /// controller rejects colliding ones; `base` is a whole-body plan's displacement).
    pub(crate) fn update<'a>(
        &'a mut self,
        params: &'a ControlParams,
        q: &[f64],
        goal: &Isometry3<f64>,
        base_step: [f64; 3],
        (position_error, orientation_error): (f64, f64),
        accept: &mut AcceptPlan<'_>,
    ) -> (&'a [f64], f64) {
        if params.posture_mode == PostureMode::Fixed {
            return (&params.posture, params.posture_weight);
        }
        // Where the goal the plan was made for is now seen from the moved base.
        if let Some(g) = self.planned_for.as_mut() {
            *g = planar_pose(base_step).inverse() * *g;
        }
        // A goal that moved (in the world) invalidates the plan and the progress record.
        let moved = self.planned_for.is_some_and(|g| {
            (g.translation.vector - goal.translation.vector).norm() > params.ik_replan_distance
                || g.rotation.angle_to(&goal.rotation) > params.ik_replan_angle
        });
        if moved {
            self.drop_plan();
            self.planned_for = None;
            self.blocked.clear();
        }
        self.base_target = self.goal_t_base.map(|g| {
            let b = goal * g;
            [
                b.translation.x,
                b.translation.y,
                b.rotation.euler_angles().2,
            ]
        });
        let stall_ticks = params.ik_stall_time * params.rate;
        let mut blocked = false;
        if let Some(t) = &self.target {
            let arm_left = max_abs_diff(t, q);
            let base_left = self
                .base_target
                .map_or(0.0, |d| d.iter().fold(0.0, |m: f64, v| m.max(v.abs())));
            if arm_left < ARRIVED && base_left < ARRIVED {
                self.drop_plan();
            } else {
                let left = arm_left.max(base_left);
                if left < self.plan_best - PLAN_PROGRESS {
                    self.plan_best = left;
                    self.plan_stalled_ticks = 0;
                } else {
                    self.plan_stalled_ticks = self.plan_stalled_ticks.saturating_add(1);
                }
                if f64::from(self.plan_stalled_ticks) >= stall_ticks {
                    // Held on its way (a damper row): remember it and plan another.
                    if self.blocked.len() == BLOCKED_CAPACITY {
                        self.blocked.remove(0);
                    }
                    self.blocked.push(t.clone());
                    self.drop_plan();
                    blocked = true;
                }
            }
        }
        let error = position_error + 0.2 * orientation_error;
        if error < self.best - PROGRESS {
            self.best = error;
            self.stalled_ticks = 0;
        } else {
            self.stalled_ticks = self.stalled_ticks.saturating_add(1);
        }
        let stalled = blocked || f64::from(self.stalled_ticks) >= stall_ticks;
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
            self.plan_best = f64::INFINITY;
            self.plan_stalled_ticks = 0;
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
        self.plan_best = f64::INFINITY;
        self.plan_stalled_ticks = 0;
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
            |seed| ik.solve_once(goal, seed, rng),
            |sol| (&sol.q, Some(sol.base)),
            &self.blocked,
            accept,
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
            |seed| ik.solve_once(goal, seed, rng),
            |sol| (sol, None),
            &self.blocked,
            accept,
        )
    }
}

/// The largest `|a_i − b_i|`.
fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}

/// Whether `target` is within `2·ARRIVED` of a plan found blocked.
fn is_blocked(blocked: &[Vec<f64>], target: &[f64]) -> bool {
    blocked
        .iter()
        .any(|b| max_abs_diff(b, target) < 2.0 * ARRIVED)
}

/// Whether the straight path from `q` to `target` (and, for a whole-body plan, the base
/// from where it is to `base`) passes `accept` at configurations [`PATH_STEP`] apart
/// (at most [`PATH_POINTS`], the ends excluded: `target` was vetted on its own).
fn path_clear(
    q: &[f64],
    target: &[f64],
    base: Option<[f64; 3]>,
    accept: &mut AcceptPlan<'_>,
) -> bool {
    let span = base.map_or(0.0, |b| b.iter().fold(0.0, |m: f64, v| m.max(v.abs())));
    let span = max_abs_diff(q, target).max(span);
    // Checks at most PATH_POINTS configurations (coarser on very long paths).
    let steps = ((span / PATH_STEP).ceil() as usize).clamp(1, PATH_POINTS + 1);
    let mut point = q.to_vec();
    (1..steps).all(|k| {
        let s = k as f64 / steps as f64;
        for ((p, a), b) in point.iter_mut().zip(q).zip(target) {
            *p = a + s * (b - a);
        }
        accept(&point, base.map(|b| b.map(|v| v * s)))
    })
}

/// Over [`IK_STARTS`] starts of `once` (the first seeded with `q`, the others with an
/// empty seed: random), the accepted solution (`parts`: its arm and whole-body base
/// displacement) nearest to `q` and the base where it is (max-norm) among those whose
/// straight path is clear ([`path_clear`]); the nearest accepted one when no path is
/// clear (the dampers then hold the arm where the path is blocked, and the plan is
/// dropped as blocked). Solutions near a `blocked` plan are skipped.
fn nearest_of_starts<T>(
    q: &[f64],
    mut once: impl FnMut(&[f64]) -> Option<T>,
    parts: impl Fn(&T) -> (&[f64], Option<[f64; 3]>),
    blocked: &[Vec<f64>],
    accept: &mut AcceptPlan<'_>,
) -> Option<T> {
    let mut found: Vec<(f64, T)> = Vec::new();
    for start in 0..IK_STARTS {
        let seed = if start == 0 { q } else { &[] };
        let Some(sol) = once(seed) else { continue };
        let (arm, base) = parts(&sol);
        if is_blocked(blocked, arm) || !accept(arm, base) {
            continue;
        }
        let base_span = base.map_or(0.0, |b| b.iter().fold(0.0, |m: f64, v| m.max(v.abs())));
        found.push((max_abs_diff(arm, q).max(base_span), sol));
    }
    found.sort_by(|a, b| a.0.total_cmp(&b.0));
    let k = found
        .iter()
        .position(|(_, sol)| {
            let (arm, base) = parts(sol);
            path_clear(q, arm, base, accept)
        })
        .unwrap_or(0);
    (k < found.len()).then(|| found.swap_remove(k).1)
}
