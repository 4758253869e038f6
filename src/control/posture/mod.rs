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
//!
//! In `arm` mode with `ik_look_ahead`, each new goal (the first, or one that jumped) is
//! searched at once as well. The search's first start then follows the pose error the
//! way Cartesian tracking does (bounded steps, joints at a limit left out): where it
//! ends — at the goal, or pinned short of it — is where tracking would take the arm.
//! When that configuration collides (an arm folding into its own body, a gripper
//! reaching through the table) and the search found another arm configuration, the
//! planner pulls toward that one from the first ticks, rather than after tracking has
//! crept along the collision dampers into a stall (MBot's low goals on its arm's side:
//! 8.5 s → 5 s). A look-ahead that finds the way open changes nothing: even the random
//! starts it drew are given back.
//!
//! In `arm` mode with `ik_partial_gain` > 0, a stall search that finds no IK solution
//! clear of collisions — a goal beyond reach, or at its edge as perceived (shifted by a
//! calibration error), with none 2 cm clear of the body — plans for the nearest start
//! that ended short of the goal, clear of collisions, if its error is at most that
//! share of the arm's error: tracking finishes from nearer than the local minimum it
//! stalled in. Searches that find a solution, and `arm_base` mode (whose fallback is the
//! whole-body IK), are unchanged by it.
//!
//! The IK search runs off the tick's critical path: a bounded share of it per tick,
//! continued over the following ticks ([`search`]), so a planning tick costs at most a
//! few plain ticks and allocates nothing.

use nalgebra::Isometry3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::{ControlParams, PostureMode};
use crate::kinematics::{BaseMotion, IkSettings, IkSolver, WholeBodyIk, planar_pose};
use crate::model::{BaseKind, Chain};

mod blocked;
mod search;

use blocked::BlockedPlans;
use search::{IK_STARTS, Progress, Search};

/// A search begins once the pose error has not improved for this fraction of
/// `ik_stall_time`, so that its result (spread over ticks) is ready when the stall is
/// confirmed; progress before then cancels it. It does not begin early while the goal
/// drifts (see [`drifts_away`]): a search for a goal that will have moved on by the
/// stall's confirmation would be cancelled by that motion.
const SEARCH_AHEAD: f64 = 0.5;
/// Iterations per IK start.
const IK_ITERATIONS: usize = 100;
/// A start whose error has not fallen by 1 % for this many iterations gives up (pinned
/// at a limit or out of reach: the rest of its iterations would be wasted).
const IK_STALL_ITERATIONS: usize = 15;
/// An improvement of the pose error smaller than this does not count as progress
/// (m; orientation counted as 0.2 m per rad).
const PROGRESS: f64 = 2e-3;
/// The plan is done when every joint is this close to it (rad or m).
const ARRIVED: f64 = 0.05;
/// A plan whose remaining distance (max-norm, rad or m) has not shrunk by this much for
/// `ik_stall_time` is blocked (a damper row holds the arm on its way): it is dropped and
/// another solution is planned at once.
const PLAN_PROGRESS: f64 = 0.01;

/// Vets an IK solution `(arm, whole-body base displacement)` before it becomes the target.
pub(crate) type AcceptPlan<'a> = dyn FnMut(&[f64], Option<[f64; 3]>) -> bool + 'a;

/// Plans and holds the posture target between ticks.
#[derive(Debug, Clone)]
pub(crate) struct PosturePlanner {
    search: Search,
    /// The IK target (valid while `holds` is true).
    target: Vec<f64>,
    holds: bool,
    /// With a whole-body plan: the planned base pose relative to the goal (`goal_T_base`).
    goal_t_base: Option<Isometry3<f64>>,
    /// The base displacement `[x, y, θ]` still to go (current base frame), this tick.
    base_target: Option<[f64; 3]>,
    /// The goal the target (or the running search) was planned for (base frame).
    planned_for: Option<Isometry3<f64>>,
    /// Best pose error seen since the last progress, and ticks since then.
    best: f64,
    stalled_ticks: u32,
    /// The goal (base frame, moved with the base like `planned_for`) when the current
    /// spell without progress began: a goal that moves on by `ik_replan_distance` or
    /// `ik_replan_angle` during the spell is being tracked (a moving object followed
    /// with a steady lag), not stalled on, and the spell starts again.
    stall_anchor: Option<Isometry3<f64>>,
    /// While a plan is held: the smallest remaining distance to it so far, and ticks
    /// since it last shrank by [`PLAN_PROGRESS`].
    plan_best: f64,
    plan_stalled_ticks: u32,
    /// Targets (arm) found blocked for the current goal.
    blocked: BlockedPlans,
    /// The result of a finished search not yet used: the candidate chosen, or none found.
    outcome: Option<Option<usize>>,
    /// A stall (or a blocked plan) calls for a plan: the next search result is used.
    stall_confirmed: bool,
    /// A new goal (arm mode): a look-ahead search is due (see [`Self::update`]).
    look_ahead_due: bool,
}

impl PosturePlanner {
    pub(crate) fn new(chain: &Chain, params: &ControlParams) -> Self {
        let settings = IkSettings {
            starts: IK_STARTS,
            max_iterations: IK_ITERATIONS,
            limit_margin: params.ik_limit_margin,
            stall_iterations: IK_STALL_ITERATIONS,
            goal_axes: params.goal_axes,
            ..IkSettings::default()
        };
        let motion = match (params.mode, params.base_kind) {
            (super::Mode::ArmBase, BaseKind::Omnidirectional) => Some(BaseMotion::Planar),
            (super::Mode::ArmBase, BaseKind::Differential) => Some(BaseMotion::TurnDrive),
            _ => None,
        };
        let whole_body = motion
            .filter(|_| params.ik_move_base)
            .map(|m| WholeBodyIk::new(chain, settings, m));
        // Fixed seed: the same inputs give the same commands (bag replay relies on it).
        let rng = ChaCha8Rng::seed_from_u64(0x0057_0a11);
        Self {
            search: Search::new(IkSolver::new(chain, settings), whole_body, rng),
            target: vec![0.0; chain.dof()],
            holds: false,
            goal_t_base: None,
            base_target: None,
            planned_for: None,
            best: f64::INFINITY,
            stalled_ticks: 0,
            stall_anchor: None,
            plan_best: f64::INFINITY,
            plan_stalled_ticks: 0,
            blocked: BlockedPlans::new(chain.dof()),
            outcome: None,
            stall_confirmed: false,
            look_ahead_due: false,
        }
    }

    /// Whether an arm-only IK plan is held (it reaches the goal with the base where it
    /// is: the base waits meanwhile).
    pub(crate) fn locks_base(&self) -> bool {
        self.holds && self.goal_t_base.is_none()
    }

    /// Whether an IK plan (arm-only or whole-body) is held.
    pub(crate) fn holds_plan(&self) -> bool {
        self.holds
    }

    /// The arm's IK target (joint positions, chain order) while a plan is held.
    pub(crate) fn plan_target(&self) -> Option<&[f64]> {
        self.holds.then_some(self.target.as_slice())
    }

    /// Whether an IK search is running (its result becomes the target on a later tick).
    pub(crate) fn searching(&self) -> bool {
        self.search.running()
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
    ///
    /// A stall begins an IK search, which this and the following ticks advance by a
    /// bounded share ([`search`]); the target it finds is pulled toward from the tick
    /// the search ends on.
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
        for g in [self.planned_for.as_mut(), self.stall_anchor.as_mut()]
            .into_iter()
            .flatten()
        {
            *g = planar_pose(base_step).inverse() * *g;
        }
        // A goal that moved (in the world) invalidates the plan, the search and the
        // progress record.
        let moved = self
            .planned_for
            .is_some_and(|g| moved_beyond(&g, goal, params));
        if moved {
            self.drop_plan();
            self.search.cancel();
            self.outcome = None;
            self.stall_confirmed = false;
            self.look_ahead_due = look_ahead(params);
            self.planned_for = None;
            self.blocked.clear();
        }
        self.base_target = self.goal_t_base.map(|g| planar_displacement(&(goal * g)));
        let stall_ticks = params.ik_stall_time * params.rate;
        let mut blocked = false;
        if self.holds {
            let arm_left = max_abs_diff(&self.target, q);
            let base_left = self.base_target.map_or(0.0, |d| max_abs(&d));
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
                    self.blocked.push(&self.target);
                    self.drop_plan();
                    blocked = true;
                }
            }
        }
        let error = position_error + 0.2 * orientation_error;
        let first_goal = self.stall_anchor.is_none();
        let progressed = error < self.best - PROGRESS;
        if progressed {
            self.best = error;
            self.stalled_ticks = 0;
            self.stall_anchor = Some(*goal);
        } else {
            self.stalled_ticks = self.stalled_ticks.saturating_add(1);
        }
        // A goal that moved on during the spell is followed, not stalled on.
        let tracking = self
            .stall_anchor
            .is_some_and(|a| moved_beyond(&a, goal, params));
        if tracking {
            self.best = error;
            self.stalled_ticks = 0;
        }
        if tracking || first_goal {
            // A goal new to the planner (the first, or one that jumped or moved on).
            self.look_ahead_due = look_ahead(params);
        }
        if tracking || self.stall_anchor.is_none() {
            self.stall_anchor = Some(*goal);
        }
        let looking_ahead = self.search.running() && self.search.is_look_ahead();
        if progressed && !self.stall_confirmed && !looking_ahead {
            // Tracking moves on: a search begun ahead of a stall is not needed.
            self.search.cancel();
            self.outcome = None;
        }
        if blocked || f64::from(self.stalled_ticks) >= stall_ticks {
            self.stall_confirmed = true;
        }
        let reached = position_error <= params.position_tolerance
            && orientation_error <= params.orientation_tolerance;
        let early = f64::from(self.stalled_ticks) >= SEARCH_AHEAD * stall_ticks
            && !self.stall_anchor.is_some_and(|a| {
                drifts_away(&a, goal, f64::from(self.stalled_ticks), stall_ticks, params)
            });
        if reached {
            // Cartesian tracking got there: no plan is needed.
            self.search.cancel();
            self.outcome = None;
            self.stall_confirmed = false;
            self.look_ahead_due = false;
        } else {
            let stall_search = self.stall_confirmed || early;
            if stall_search && looking_ahead {
                // A stall came first: its own search takes over, on the tick it would
                // have begun without the look-ahead.
                self.search.cancel();
            }
            if !self.holds
                && !self.search.running()
                && self.outcome.is_none()
                && (stall_search || self.look_ahead_due)
            {
                self.look_ahead_due = false;
                // Partial plans for a stall's search in arm mode only (arm + base mode
                // falls back on the whole-body IK).
                let partial_error = if stall_search && params.mode == super::Mode::Arm {
                    params.ik_partial_gain * error
                } else {
                    0.0
                };
                self.search.begin(goal, q, !stall_search, partial_error);
                if stall_search {
                    self.planned_for = Some(*goal);
                }
            }
        }
        if let Progress::Finished(chosen) = self.search.advance(&self.blocked, accept) {
            self.outcome = Some(chosen);
            if self.search.is_look_ahead() {
                // Look-ahead: where the configuration tracking would lead to is refused
                // (the arm's own body or an obstacle in the way) and another arm
                // configuration reaches the goal (the nearest with a clear path, else
                // the nearest), go there now rather than after tracking has crept along
                // the dampers into a stall.
                let detour = chosen.is_some_and(|k| self.search.candidate(k).1.is_none())
                    && self.search.tracking_blocked();
                if detour {
                    self.stall_confirmed = true;
                    self.planned_for = Some(*goal);
                } else {
                    self.outcome = None;
                    self.search.forget();
                }
            }
        }
        if let (true, Some(chosen)) = (self.stall_confirmed, self.outcome) {
            if let Some(k) = chosen {
                let (arm, base) = self.search.candidate(k);
                self.target.copy_from_slice(arm);
                self.holds = true;
                self.goal_t_base = base.map(|b| self.search.goal().inverse() * planar_pose(b));
                self.base_target = self.goal_t_base.map(|g| planar_displacement(&(goal * g)));
                self.plan_best = f64::INFINITY;
                self.plan_stalled_ticks = 0;
            }
            // Whether or not a plan was found, wait a full stall period before the next attempt.
            self.outcome = None;
            self.stall_confirmed = false;
            self.stalled_ticks = 0;
            self.best = error;
            self.stall_anchor = Some(*goal);
        }
        if self.holds {
            (&self.target, params.ik_posture_weight)
        } else {
            (&params.posture, params.posture_weight)
        }
    }

    /// Drops the plan and the progress record.
    fn drop_plan(&mut self) {
        self.holds = false;
        self.goal_t_base = None;
        self.base_target = None;
        self.best = f64::INFINITY;
        self.plan_best = f64::INFINITY;
        self.plan_stalled_ticks = 0;
    }
}

/// Whether new goals get a look-ahead search (`ik_look_ahead`, arm mode: in `arm_base`
/// mode the base's motion opens other ways, and whole-body plans stay a stall's remedy).
fn look_ahead(params: &ControlParams) -> bool {
    params.ik_look_ahead && params.mode == super::Mode::Arm
}

/// Whether `goal` is more than `ik_replan_distance` (m) or `ik_replan_angle` (rad) from
/// `from` (both in the same frame).
fn moved_beyond(from: &Isometry3<f64>, goal: &Isometry3<f64>, params: &ControlParams) -> bool {
    beyond_replan(from, goal, 1.0, params)
}

/// Whether `scale` times the motion from `from` to `goal` (same frame) exceeds
/// `ik_replan_distance` (m) or `ik_replan_angle` (rad).
fn beyond_replan(
    from: &Isometry3<f64>,
    goal: &Isometry3<f64>,
    scale: f64,
    params: &ControlParams,
) -> bool {
    (from.translation.vector - goal.translation.vector).norm() * scale > params.ik_replan_distance
        || from.rotation.angle_to(&goal.rotation) * scale > params.ik_replan_angle
}

/// Whether a goal that moved from `anchor` to `goal` in `ticks` ticks (one frame: the
/// base's, moved with the base) goes on, at that pace, beyond `ik_replan_distance` or
/// `ik_replan_angle` of `anchor` within `horizon` ticks: a moving object followed with a
/// steady lag (or a goal carried along with a base that is commanded but does not
/// move), for which an early search's result would be dropped before it is used.
fn drifts_away(
    anchor: &Isometry3<f64>,
    goal: &Isometry3<f64>,
    ticks: f64,
    horizon: f64,
    params: &ControlParams,
) -> bool {
    ticks >= 1.0 && beyond_replan(anchor, goal, horizon / ticks, params)
}

/// The planar part `[x, y, yaw]` of a pose (m, m, rad).
fn planar_displacement(pose: &Isometry3<f64>) -> [f64; 3] {
    [
        pose.translation.x,
        pose.translation.y,
        pose.rotation.euler_angles().2,
    ]
}

/// The largest `|v_i|`.
fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// The largest `|a_i − b_i|`.
fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}
