//! The planner's multi-start IK search, spread over ticks so that no tick waits for it.
//!
//! A search runs [`IK_STARTS`] starts of the arm's IK (the first from the configuration
//! the search began at, the others random) and, when none gives an accepted solution and
//! a whole-body IK exists, as many starts of that; then it checks the straight paths to
//! the accepted solutions, nearest first, and picks the first whose path is clear (the
//! nearest accepted one when none is). An arm-only stall search that accepts no
//! solution vets the starts that ended short of the goal within `ik_partial_gain` of the
//! arm's error, nearest first, and plans for the first clear one. Each tick it does at
//! most [`TICK_BUDGET`] units of that work — one unit per IK iteration (FK, Jacobian and
//! a 6 × 6 Cholesky solve), and [`CHECK_COST`] per clearance check — and carries on at
//! the next tick, so the tick time stays within a small multiple of a plain tick,
//! planning or not.
//!
//! The budget is counted in work, not in time, so the same inputs give the same plan on
//! the same tick (bag replay and the experiments rely on it), and the starts draw from
//! the planner's seeded generator in a fixed order. Every buffer is allocated when the
//! planner is built: a planning tick allocates nothing.

use nalgebra::Isometry3;
use rand_chacha::ChaCha8Rng;

use super::blocked::BlockedPlans;
use super::{AcceptPlan, max_abs, max_abs_diff};
use crate::kinematics::{IkProgress, IkSolver, WholeBodyIk};

/// Starts of one stage (arm, then whole body) of a search.
pub(super) const IK_STARTS: usize = 12;
/// Work done per tick, in IK iterations (see the module documentation); a start that
/// does not end within a tick's share goes on at the next tick. A tick exceeds it by at
/// most one clearance check.
pub(super) const TICK_BUDGET: usize = 60;
/// What one clearance check (`accept`: a collision clearance test) costs against the
/// budget, in IK iterations. Measured on MBot at pregrasp beside a table (2026-12-21):
/// an IK iteration ~0.3–0.5 µs, a check 4 µs on the scene alone and 10–15 µs with the
/// self-collision pairs, i.e. 10–40 iterations; kept at 10, the value the experiment
/// table was tuned with (a higher one spreads a search over more ticks).
pub(super) const CHECK_COST: usize = 10;
/// A look-ahead search's first start steps toward at most this much of the pose error
/// per iteration (m, orientation at 0.2 m per rad): small enough that it follows the
/// path tracking takes, large enough to end within a start's iterations.
const TRACKING_STEP: f64 = 0.02;
/// Spacing (max-norm, rad or m) of the configurations at which a candidate's straight
/// joint-space path is checked for clearance, and the most checked per candidate.
const PATH_STEP: f64 = 0.1;
const PATH_POINTS: usize = 24;

/// Where a search is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stage {
    /// No search.
    Idle,
    /// Running start `index` of a stage (arm, or whole body); `begun`: it has begun and
    /// goes on.
    Starts {
        whole_body: bool,
        index: usize,
        begun: bool,
    },
    /// Vetting the `index`-th nearest of the starts that ended short of the goal (no
    /// start reached it): the first accepted becomes the only candidate.
    Partials { index: usize },
    /// Checking the path to candidate `candidate` (in order of distance) at its `point`-th
    /// configuration.
    Paths { candidate: usize, point: usize },
}

/// An accepted IK solution.
#[derive(Debug, Clone)]
struct Candidate {
    /// Max-norm distance from the search's configuration (joints and base coordinates).
    distance: f64,
    /// The start that found it (ties in distance keep the starts' order).
    start: usize,
    arm: Vec<f64>,
    /// A whole-body solution's base displacement `[x, y, θ]` (m, m, rad).
    base: Option<[f64; 3]>,
}

/// What [`Search::advance`] did this tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Progress {
    /// No search is running.
    Idle,
    /// The search goes on next tick.
    Running,
    /// The search ended: the chosen candidate (see [`Search::candidate`]), or none.
    Finished(Option<usize>),
}

/// A multi-start IK search in progress (see the module documentation).
#[derive(Debug, Clone)]
pub(super) struct Search {
    ik: IkSolver,
    /// Whole-body IK (`arm_base` mode with `ik_move_base` only).
    whole_body: Option<WholeBodyIk>,
    rng: ChaCha8Rng,
    stage: Stage,
    /// The goal searched for (base frame when the search began).
    goal: Isometry3<f64>,
    /// The configuration the search began at.
    q: Vec<f64>,
    /// Candidates found (the first `found` entries of `candidates`).
    candidates: Vec<Candidate>,
    found: usize,
    /// Starts of an arm-only stall search that ended short of the goal with at most
    /// `partial_error` (the first `short` entries; their `distance` is their pose
    /// error), not yet vetted. An arm-only stall search that finds no IK solution of the
    /// goal takes the nearest of them clear of collisions (`ik_partial_gain`): a goal the
    /// arm cannot reach 2 cm clear of its body — or can, but not as perceived, shifted
    /// by a calibration error at the edge of reach — still gets the arm nearer than the
    /// local minimum tracking stalled in, and tracking finishes from there.
    partials: Vec<Candidate>,
    short: usize,
    /// The largest error (m + 0.2 × rad) of a start kept in `partials`: the share
    /// `ik_partial_gain` of the arm's error when the search began (0: none kept).
    partial_error: f64,
    /// Scratch: a configuration on a candidate's path.
    point: Vec<f64>,
    /// A look-ahead search: whether the configuration its tracking start ended in (where
    /// Cartesian tracking would take the arm: the goal, or pinned short of it at joint
    /// limits) was refused by `accept`.
    tracking_blocked: bool,
    /// Whether the search is a look-ahead one (see [`Self::begin`]).
    look_ahead: bool,
    /// The generator as a look-ahead search found it (restored by [`Self::forget`]).
    rng_before: ChaCha8Rng,
}

impl Search {
    /// An idle search with its buffers for `dof` joints.
    pub(super) fn new(ik: IkSolver, whole_body: Option<WholeBodyIk>, rng: ChaCha8Rng) -> Self {
        let dof = ik.solution().len();
        let candidate = Candidate {
            distance: 0.0,
            start: 0,
            arm: vec![0.0; dof],
            base: None,
        };
        Self {
            ik,
            whole_body,
            rng_before: rng.clone(),
            rng,
            stage: Stage::Idle,
            goal: Isometry3::identity(),
            q: vec![0.0; dof],
            partials: vec![candidate.clone(); IK_STARTS],
            candidates: vec![candidate; IK_STARTS],
            found: 0,
            short: 0,
            partial_error: 0.0,
            point: vec![0.0; dof],
            tracking_blocked: false,
            look_ahead: false,
        }
    }

    /// Whether a search is running.
    pub(super) fn running(&self) -> bool {
        self.stage != Stage::Idle
    }

    /// Begins a search for `goal` (base frame) from positions `q`, dropping any running
    /// one. A `look_ahead` search runs its first arm start the way tracking moves
    /// ([`IkSolver::begin_tracking`]) and vets where it ends
    /// ([`Self::tracking_blocked`]). A search that finds no solution may take a start
    /// that ended with an error (m + 0.2 × rad) of at most `partial_error` (see
    /// `partials`; 0: none, as for look-ahead and whole-body searches).
    pub(super) fn begin(
        &mut self,
        goal: &Isometry3<f64>,
        q: &[f64],
        look_ahead: bool,
        partial_error: f64,
    ) {
        self.look_ahead = look_ahead;
        if look_ahead {
            self.rng_before.clone_from(&self.rng);
        }
        self.goal = *goal;
        self.q.copy_from_slice(q);
        self.found = 0;
        self.short = 0;
        self.partial_error = partial_error;
        self.tracking_blocked = false;
        self.stage = Stage::Starts {
            whole_body: false,
            index: 0,
            begun: false,
        };
    }

    /// Stops a running search (a look-ahead one as if it had not begun).
    pub(super) fn cancel(&mut self) {
        if self.stage != Stage::Idle {
            self.forget();
        }
        self.stage = Stage::Idle;
    }

    /// Leaves the random generator as the last look-ahead search found it: a look-ahead
    /// whose result is not used changes nothing the later searches draw.
    pub(super) fn forget(&mut self) {
        if self.look_ahead {
            self.rng.clone_from(&self.rng_before);
            self.look_ahead = false;
        }
    }

    /// Whether the current (or just finished) search is a look-ahead one, until
    /// [`Self::forget`] or the next [`Self::begin`].
    pub(super) fn is_look_ahead(&self) -> bool {
        self.look_ahead
    }

    /// The goal of the current (or last) search.
    pub(super) fn goal(&self) -> &Isometry3<f64> {
        &self.goal
    }

    /// Candidate `k` of a finished search: its arm positions and whole-body base
    /// displacement.
    pub(super) fn candidate(&self, k: usize) -> (&[f64], Option<[f64; 3]>) {
        let c = &self.candidates[k];
        (&c.arm, c.base)
    }

    /// Whether the last (look-ahead) search found where Cartesian tracking would take the
    /// arm from where it began — the goal, or pinned short of it at joint limits —
    /// refused (in collision): tracking would creep along a damper into a stall.
    pub(super) fn tracking_blocked(&self) -> bool {
        self.tracking_blocked
    }

    /// Does this tick's share of the search. Solutions near a `blocked` plan are
    /// skipped; `accept` vets solutions and the configurations on their paths.
    pub(super) fn advance(
        &mut self,
        blocked: &BlockedPlans,
        accept: &mut AcceptPlan<'_>,
    ) -> Progress {
        let mut spent = 0;
        while spent < TICK_BUDGET {
            match self.stage {
                Stage::Idle => return Progress::Idle,
                Stage::Starts {
                    whole_body, index, ..
                } if index == IK_STARTS => {
                    if self.found > 0 {
                        self.candidates[..self.found].sort_unstable_by(|a, b| {
                            a.distance
                                .total_cmp(&b.distance)
                                .then(a.start.cmp(&b.start))
                        });
                        self.stage = Stage::Paths {
                            candidate: 0,
                            point: 1,
                        };
                    } else if !whole_body && self.whole_body.is_some() {
                        self.stage = Stage::Starts {
                            whole_body: true,
                            index: 0,
                            begun: false,
                        };
                    } else if self.short > 0 {
                        self.partials[..self.short].sort_unstable_by(|a, b| {
                            a.distance
                                .total_cmp(&b.distance)
                                .then(a.start.cmp(&b.start))
                        });
                        self.stage = Stage::Partials { index: 0 };
                    } else {
                        return self.finish(None);
                    }
                }
                Stage::Partials { index } if index == self.short => return self.finish(None),
                Stage::Partials { index } => {
                    spent += CHECK_COST;
                    if accept(&self.partials[index].arm, None) {
                        let (c, p) = (&mut self.candidates[0], &self.partials[index]);
                        c.distance = max_abs_diff(&p.arm, &self.q);
                        c.start = p.start;
                        c.arm.copy_from_slice(&p.arm);
                        c.base = None;
                        self.found = 1;
                        self.stage = Stage::Paths {
                            candidate: 0,
                            point: 1,
                        };
                    } else {
                        self.stage = Stage::Partials { index: index + 1 };
                    }
                }
                Stage::Starts {
                    whole_body,
                    index,
                    begun,
                } => {
                    let (done, cost) = self.run_start(
                        whole_body,
                        index,
                        begun,
                        TICK_BUDGET - spent,
                        blocked,
                        accept,
                    );
                    spent += cost;
                    self.stage = Stage::Starts {
                        whole_body,
                        index: if done { index + 1 } else { index },
                        begun: !done,
                    };
                }
                Stage::Paths { candidate, .. } if candidate == self.found => {
                    // No clear path: the nearest accepted solution (the dampers hold the
                    // arm where its path is blocked, and the plan is dropped as blocked).
                    return self.finish(Some(0));
                }
                Stage::Paths { candidate, point } => {
                    let c = &self.candidates[candidate];
                    let span = c.base.map_or(0.0, |b| max_abs(&b));
                    let span = max_abs_diff(&self.q, &c.arm).max(span);
                    // At most PATH_POINTS configurations (coarser on very long paths),
                    // the ends excluded: the solution was vetted on its own.
                    let steps = ((span / PATH_STEP).ceil() as usize).clamp(1, PATH_POINTS + 1);
                    if point >= steps {
                        return self.finish(Some(candidate));
                    }
                    let s = point as f64 / steps as f64;
                    for ((p, a), b) in self.point.iter_mut().zip(&self.q).zip(&c.arm) {
                        *p = a + s * (b - a);
                    }
                    spent += CHECK_COST;
                    self.stage = if accept(&self.point, c.base.map(|b| b.map(|v| v * s))) {
                        Stage::Paths {
                            candidate,
                            point: point + 1,
                        }
                    } else {
                        Stage::Paths {
                            candidate: candidate + 1,
                            point: 1,
                        }
                    };
                }
            }
        }
        Progress::Running
    }

    /// Runs start `index` of a stage for at most `budget` iterations (beginning it unless
    /// `begun`), and when it ends keeps its solution if it converged, is not near a
    /// blocked plan and is accepted. Returns whether the start ended, and the work it
    /// cost this tick.
    fn run_start(
        &mut self,
        whole_body: bool,
        index: usize,
        begun: bool,
        budget: usize,
        blocked: &BlockedPlans,
        accept: &mut AcceptPlan<'_>,
    ) -> (bool, usize) {
        let seed: &[f64] = if index == 0 { &self.q } else { &[] };
        // A start that ended is unwrapped toward the search's configuration: continuous
        // joints then reach it the short way (IK solves them in [−π, π]).
        let (progress, mut cost, (arm, base)) = match (whole_body, self.whole_body.as_mut()) {
            (true, Some(wb)) => {
                if !begun {
                    wb.begin(seed, &mut self.rng);
                }
                let (progress, cost) = wb.resume(&self.goal, budget);
                if progress != IkProgress::Running {
                    wb.unwrap_solution_toward(&self.q);
                }
                let (arm, base) = wb.solution();
                (progress, cost, (arm, Some(base)))
            }
            _ if index == 0 && self.look_ahead => {
                if !begun {
                    self.ik.begin_tracking(seed, TRACKING_STEP, &mut self.rng);
                }
                let (progress, mut cost) = self.ik.resume(&self.goal, budget);
                if progress != IkProgress::Running {
                    self.ik.unwrap_solution_toward(&self.q);
                    // Where tracking would end up: at the goal, or pinned short of it
                    // at joint limits. Refused there, it would creep along a damper.
                    cost += CHECK_COST;
                    self.tracking_blocked = !accept(self.ik.solution(), None);
                }
                (progress, cost, (self.ik.solution(), None))
            }
            _ => {
                if !begun {
                    self.ik.begin(seed, &mut self.rng);
                }
                let (progress, cost) = self.ik.resume(&self.goal, budget);
                if progress != IkProgress::Running {
                    self.ik.unwrap_solution_toward(&self.q);
                }
                (progress, cost, (self.ik.solution(), None))
            }
        };
        match progress {
            IkProgress::Running => return (false, cost),
            IkProgress::Failed => {
                // Keep the starts that ended short of the goal within `partial_error`
                // (0 but for arm-only stall searches), vetted only if no start reaches it.
                let error = self.ik.last_error();
                if error <= self.partial_error && !blocked.contains(arm) {
                    let p = &mut self.partials[self.short];
                    p.distance = error;
                    p.start = index;
                    p.arm.copy_from_slice(arm);
                    self.short += 1;
                }
                return (true, cost);
            }
            IkProgress::Converged if blocked.contains(arm) => return (true, cost),
            IkProgress::Converged => {}
        }
        cost += CHECK_COST;
        if accept(arm, base) {
            let base_span = base.map_or(0.0, |b| max_abs(&b));
            let c = &mut self.candidates[self.found];
            c.distance = max_abs_diff(arm, &self.q).max(base_span);
            c.start = index;
            c.arm.copy_from_slice(arm);
            c.base = base;
            self.found += 1;
        }
        (true, cost)
    }

    fn finish(&mut self, chosen: Option<usize>) -> Progress {
        self.stage = Stage::Idle;
        Progress::Finished(chosen)
    }
}
