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

use nalgebra::Isometry3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::{ControlParams, PostureMode};
use crate::kinematics::{IkSettings, IkSolver};
use crate::model::Chain;

/// Starts of one planning attempt (the first from the current configuration).
const IK_STARTS: usize = 12;
/// Iterations per start.
const IK_ITERATIONS: usize = 100;
/// An improvement of the pose error smaller than this does not count as progress
/// (m; orientation counted as 0.2 m per rad).
const PROGRESS: f64 = 2e-3;
/// The plan is done when every joint is this close to it (rad or m).
const ARRIVED: f64 = 0.05;

/// Plans and holds the posture target between ticks.
#[derive(Debug, Clone)]
pub(crate) struct PosturePlanner {
    ik: IkSolver,
    rng: ChaCha8Rng,
    /// The IK target, when one is held.
    target: Option<Vec<f64>>,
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
        Self {
            ik: IkSolver::new(chain, settings),
            // Fixed seed: the same inputs give the same commands (bag replay relies on it).
            rng: ChaCha8Rng::seed_from_u64(0x0057_0a11),
            target: None,
            planned_for: None,
            best: f64::INFINITY,
            stalled_ticks: 0,
        }
    }

    /// Whether an IK plan is held (it reaches the goal with the base where it is).
    pub(crate) fn has_plan(&self) -> bool {
        self.target.is_some()
    }

    /// The posture target and weight for this tick at positions `q`, with the
    /// goal (base frame) and the current pose error norms (m, rad).
    pub(crate) fn update<'a>(
        &'a mut self,
        params: &'a ControlParams,
        q: &[f64],
        goal: &Isometry3<f64>,
        (position_error, orientation_error): (f64, f64),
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
            self.target = None;
            self.planned_for = None;
            self.best = f64::INFINITY;
        }
        if let Some(t) = &self.target {
            let arrived = t.iter().zip(q).all(|(a, b)| (a - b).abs() < ARRIVED);
            if arrived {
                self.target = None;
                self.best = f64::INFINITY;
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
            self.target = self.nearest_solution(goal, q);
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

    /// The IK solution nearest to `q` (max-norm) over all starts that converge.
    fn nearest_solution(&mut self, goal: &Isometry3<f64>, q: &[f64]) -> Option<Vec<f64>> {
        let mut best: Option<(f64, Vec<f64>)> = None;
        for start in 0..IK_STARTS {
            let seed = if start == 0 { q } else { &[] };
            if let Some(sol) = self.ik.solve_once(goal, seed, &mut self.rng) {
                let d = sol
                    .iter()
                    .zip(q)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                if best.as_ref().is_none_or(|(bd, _)| d < *bd) {
                    best = Some((d, sol));
                }
            }
        }
        best.map(|(_, s)| s)
    }
}
