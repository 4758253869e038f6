//! [`GoalTracker`]: the goal pose in the base frame at each tick, from the tf goal
//! frame (plus offset) or a `~goal_pose` message, and the hold of the last goal while
//! it is not seen (the paper's proposed fix for marker occlusion).
//!
//! When the fixed frame (`~fixed_frame`, odometry) is in the tf tree, the goal is
//! looked up as tf2's "time travel": `base_T_goal = base_T_fixed(latest) ·
//! fixed_T_goal(latest common time of the marker path)`, so a goal seen a moment ago
//! stays put in the world while the base moves. Without it, `base_T_goal` is looked up
//! directly (exact while the base stands still).
//!
//! With `~goal_filter` other than `latest`, the anchored goal is the estimate of a
//! [`GoalFilter`] fed with each new detection (see [`super::goal_filter`]).

use nalgebra::Isometry3;

use crate::servo::Stamp;
use crate::servo::goal_filter::{GoalFilter, GoalFilterSettings};
use crate::servo::tf::TfBuffer;

/// A goal received on `~goal_pose`: `frame_T_goal`, stamped.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseGoal {
    /// `header.frame_id` (empty: the base frame).
    pub frame: String,
    /// The goal pose in that frame.
    pub frame_t_goal: Isometry3<f64>,
    /// `header.stamp` (or the receive time when zero).
    pub stamp: Stamp,
}

/// Where this tick's goal came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GoalSource {
    /// The tf goal frame, seen within the hold timeout.
    Tf,
    /// A `~goal_pose` message.
    Topic,
    /// The last goal, kept because the lookup failed (within the hold timeout).
    Held,
}

impl GoalSource {
    /// snake_case name (diagnostics).
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Tf => "tf",
            Self::Topic => "topic",
            Self::Held => "held",
        }
    }
}

/// The goal for one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResolvedGoal {
    /// Goal pose in the base frame (m, unit quaternion).
    pub base_t_goal: Isometry3<f64>,
    /// When the goal was observed (tf stamp of the marker path; ZERO for static data).
    pub stamp: Stamp,
    /// Source.
    pub source: GoalSource,
    /// The goal filter's spread per axis of the anchor frame (m); zeros without one.
    pub spread: [f64; 3],
}

/// Why there is no goal this tick.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum GoalUnavailable {
    /// Not seen yet, within the hold timeout from the start of the run: wait.
    Waiting(String),
    /// Not seen for longer than the hold timeout: the run fails.
    Lost(String),
}

#[derive(Debug, Clone, Copy)]
enum Anchor {
    /// `fixed_T_goal`.
    Fixed(Isometry3<f64>),
    /// `base_T_goal`.
    Base(Isometry3<f64>),
}

/// Goal look-up and hold; one per node.
#[derive(Debug, Clone)]
pub struct GoalTracker {
    base_frame: String,
    goal_frame: String,
    goal_offset: Isometry3<f64>,
    fixed_frame: String,
    hold: f64,
    last: Option<(Anchor, Stamp)>,
    filter: GoalFilter,
}

fn age_secs(now: Stamp, stamp: Stamp) -> f64 {
    now.checked_since(stamp).unwrap_or_default().as_secs_f64()
}

impl GoalTracker {
    /// A tracker of `goal_frame · goal_offset` in `base_frame`, holding the last goal
    /// for `hold` seconds (carried through `fixed_frame` when it exists).
    #[must_use]
    pub fn new(
        base_frame: &str,
        goal_frame: &str,
        goal_offset: Isometry3<f64>,
        fixed_frame: &str,
        hold: f64,
    ) -> Self {
        Self {
            base_frame: base_frame.to_owned(),
            goal_frame: goal_frame.to_owned(),
            goal_offset,
            fixed_frame: fixed_frame.to_owned(),
            hold,
            last: None,
            filter: GoalFilter::new(GoalFilterSettings::default()),
        }
    }

    /// Estimates the goal from its detections with `settings` (default: the latest).
    #[must_use]
    pub fn with_filter(mut self, settings: GoalFilterSettings) -> Self {
        self.filter = GoalFilter::new(settings);
        self
    }

    /// The goal filter (its spread, velocity and rejections).
    #[must_use]
    pub fn filter(&self) -> &GoalFilter {
        &self.filter
    }

    /// Forgets the held goal and the estimate (a new run must see its goal).
    pub fn reset(&mut self) {
        self.last = None;
        self.filter.reset();
    }

    /// The filtered anchor for a detection `anchor` seen at `seen`, and `base_T_goal`
    /// for it (`base_t_goal` is the unfiltered one); unchanged with the latest.
    fn filtered(
        &mut self,
        anchor: Anchor,
        base_t_goal: Isometry3<f64>,
        seen: Stamp,
        now: Stamp,
    ) -> (Anchor, Isometry3<f64>) {
        if self.filter.is_latest() {
            return (anchor, base_t_goal);
        }
        let (Anchor::Fixed(measured) | Anchor::Base(measured)) = anchor;
        self.filter.update(&measured, seen);
        let Some(estimate) = self.filter.estimate_at(now) else {
            return (anchor, base_t_goal);
        };
        match anchor {
            // base_T_fixed = base_T_goal · (fixed_T_goal)⁻¹
            Anchor::Fixed(t) => (
                Anchor::Fixed(estimate),
                base_t_goal * t.inverse() * estimate,
            ),
            Anchor::Base(_) => (Anchor::Base(estimate), estimate),
        }
    }

    fn base_t_fixed(&self, tf: &TfBuffer) -> Option<Isometry3<f64>> {
        if self.fixed_frame.is_empty() || !tf.has_frame(&self.fixed_frame) {
            return None;
        }
        tf.lookup(&self.base_frame, &self.fixed_frame, Stamp::ZERO)
            .ok()
    }

    /// `frame_T_target` for a target in `frame`, anchored in the fixed frame when it
    /// exists, with the stamp of the lookup.
    fn look_up(
        &self,
        tf: &TfBuffer,
        target: &str,
    ) -> Result<(Anchor, Isometry3<f64>, Stamp), String> {
        if let Some(base_t_fixed) = self.base_t_fixed(tf) {
            if let Ok(found) = tf.lookup_stamped(&self.fixed_frame, target, Stamp::ZERO) {
                let fixed_t = found.target_t_source;
                return Ok((Anchor::Fixed(fixed_t), base_t_fixed * fixed_t, found.stamp));
            }
        }
        tf.lookup_stamped(&self.base_frame, target, Stamp::ZERO)
            .map(|found| {
                (
                    Anchor::Base(found.target_t_source),
                    found.target_t_source,
                    found.stamp,
                )
            })
            .map_err(|e| e.to_string())
    }

    /// The goal at `now`: from `pose_goal` when given, else the tf goal frame. The hold
    /// timer of a goal never seen runs from `run_started`.
    ///
    /// # Errors
    /// [`GoalUnavailable`]: wait (zero command) or lost (fail).
    pub fn resolve(
        &mut self,
        tf: &TfBuffer,
        now: Stamp,
        run_started: Stamp,
        pose_goal: Option<&PoseGoal>,
    ) -> Result<ResolvedGoal, GoalUnavailable> {
        let looked_up = match pose_goal {
            Some(goal) => {
                let frame = if goal.frame.is_empty() {
                    self.base_frame.as_str()
                } else {
                    goal.frame.as_str()
                };
                self.look_up(tf, frame)
                    .map(|(anchor, base_t_frame, _)| {
                        let anchor = match anchor {
                            Anchor::Fixed(t) => Anchor::Fixed(t * goal.frame_t_goal),
                            Anchor::Base(t) => Anchor::Base(t * goal.frame_t_goal),
                        };
                        // A commanded pose does not age: it holds until replaced.
                        (
                            anchor,
                            base_t_frame * goal.frame_t_goal,
                            now,
                            GoalSource::Topic,
                        )
                    })
                    .map_err(|e| format!("goal_pose in frame '{frame}': {e}"))
            }
            None => self
                .look_up(tf, &self.goal_frame)
                .map_err(|e| format!("goal frame '{}': {e}", self.goal_frame))
                .and_then(|(anchor, base_t_marker, stamp)| {
                    let anchor = match anchor {
                        Anchor::Fixed(t) => Anchor::Fixed(t * self.goal_offset),
                        Anchor::Base(t) => Anchor::Base(t * self.goal_offset),
                    };
                    // Static data (stamp 0) is always current.
                    let seen = if stamp.is_zero() { now } else { stamp };
                    let age = age_secs(now, seen);
                    if age > self.hold {
                        Err(format!(
                            "goal frame '{}' last seen {age:.3} s ago",
                            self.goal_frame
                        ))
                    } else {
                        Ok((
                            anchor,
                            base_t_marker * self.goal_offset,
                            seen,
                            GoalSource::Tf,
                        ))
                    }
                }),
        };
        match looked_up {
            Ok((anchor, base_t_goal, seen, source)) => {
                let (anchor, base_t_goal) = if source == GoalSource::Tf {
                    self.filtered(anchor, base_t_goal, seen, now)
                } else {
                    (anchor, base_t_goal)
                };
                self.last = Some((anchor, seen));
                Ok(ResolvedGoal {
                    base_t_goal,
                    stamp: seen,
                    source,
                    spread: if source == GoalSource::Tf {
                        self.filter.spread()
                    } else {
                        [0.0; 3]
                    },
                })
            }
            Err(reason) => self.held(tf, now, run_started, reason),
        }
    }

    fn held(
        &self,
        tf: &TfBuffer,
        now: Stamp,
        run_started: Stamp,
        reason: String,
    ) -> Result<ResolvedGoal, GoalUnavailable> {
        let hold = self.hold;
        match self.last {
            Some((anchor, seen)) if age_secs(now, seen) <= hold => {
                let base_t_goal = match anchor {
                    Anchor::Base(t) => t,
                    Anchor::Fixed(t) => match self.base_t_fixed(tf) {
                        Some(base_t_fixed) => base_t_fixed * t,
                        None => {
                            return Err(GoalUnavailable::Waiting(format!(
                                "{reason}; held goal: no transform {} <- {}",
                                self.base_frame, self.fixed_frame
                            )));
                        }
                    },
                };
                Ok(ResolvedGoal {
                    base_t_goal,
                    stamp: seen,
                    source: GoalSource::Held,
                    spread: self.filter.spread(),
                })
            }
            Some((_, seen)) => Err(GoalUnavailable::Lost(format!(
                "lost goal: {reason}; not seen for {:.3} s (goal_hold_timeout {hold} s)",
                age_secs(now, seen)
            ))),
            None if age_secs(now, run_started) <= hold => Err(GoalUnavailable::Waiting(format!(
                "waiting for the goal: {reason}"
            ))),
            None => Err(GoalUnavailable::Lost(format!(
                "lost goal: {reason}; never seen within goal_hold_timeout {hold} s of the start"
            ))),
        }
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Translation3, UnitQuaternion, Vector3};

    use super::*;

    fn at(secs: f64) -> Stamp {
        Stamp::from_secs_f64(secs).unwrap()
    }

    fn xyz(x: f64, y: f64, z: f64) -> Isometry3<f64> {
        Isometry3::from_parts(Translation3::new(x, y, z), UnitQuaternion::identity())
    }

    #[test]
    fn held_goal_stays_in_the_world_while_the_base_moves() {
        let mut tf = TfBuffer::default();
        tf.insert_dynamic("odom", "base_link", at(10.0), &xyz(0.0, 0.0, 0.0))
            .unwrap();
        tf.insert_dynamic("odom", "ar_marker_0", at(10.0), &xyz(1.0, 0.5, 0.7))
            .unwrap();
        let offset = xyz(0.0, 0.0, 0.1);
        let mut g = GoalTracker::new("base_link", "ar_marker_0", offset, "odom", 1.0);
        let first = g.resolve(&tf, at(10.0), at(9.0), None).unwrap();
        assert_eq!(first.source, GoalSource::Tf);
        assert!(
            (first.base_t_goal.translation.vector - Vector3::new(1.0, 0.5, 0.8)).norm() < 1e-12
        );
        // The base moves 0.3 m forward; the marker is not seen again.
        tf.insert_dynamic("odom", "base_link", at(10.5), &xyz(0.3, 0.0, 0.0))
            .unwrap();
        let held = g.resolve(&tf, at(10.5), at(9.0), None).unwrap();
        assert_eq!(held.stamp, at(10.0));
        assert!((held.base_t_goal.translation.vector - Vector3::new(0.7, 0.5, 0.8)).norm() < 1e-12);
        // Past the hold timeout it is lost.
        let lost = g.resolve(&tf, at(11.01), at(9.0), None).unwrap_err();
        assert!(
            matches!(&lost, GoalUnavailable::Lost(r) if r.contains("ar_marker_0")),
            "{lost:?}"
        );
    }

    #[test]
    fn unknown_goal_waits_then_is_lost() {
        let tf = TfBuffer::default();
        let mut g = GoalTracker::new(
            "base_link",
            "ar_marker_0",
            Isometry3::identity(),
            "odom",
            0.5,
        );
        let wait = g.resolve(&tf, at(1.4), at(1.0), None).unwrap_err();
        assert!(
            matches!(&wait, GoalUnavailable::Waiting(r) if r.contains("does not exist")),
            "{wait:?}"
        );
        let lost = g.resolve(&tf, at(1.6), at(1.0), None).unwrap_err();
        assert!(matches!(lost, GoalUnavailable::Lost(_)));
    }

    #[test]
    fn lookup_failure_within_hold_keeps_the_last_goal_without_a_fixed_frame() {
        let mut tf = TfBuffer::default();
        tf.insert_static("base_link", "camera", &xyz(0.0, 0.0, 1.0))
            .unwrap();
        tf.insert_static("camera", "ar_marker_0", &xyz(0.5, 0.0, 0.0))
            .unwrap();
        let mut g = GoalTracker::new(
            "base_link",
            "ar_marker_0",
            Isometry3::identity(),
            "odom",
            1.0,
        );
        let fresh = g.resolve(&tf, at(5.0), at(5.0), None).unwrap();
        assert_eq!(fresh.stamp, at(5.0), "static data counts as seen now");
        tf.clear();
        let held = g.resolve(&tf, at(5.5), at(5.0), None).unwrap();
        assert_eq!(held.source, GoalSource::Held);
        assert!((held.base_t_goal.translation.vector - Vector3::new(0.5, 0.0, 1.0)).norm() < 1e-12);
    }

    #[test]
    fn pose_goals_are_expressed_in_the_base_frame() {
        let mut tf = TfBuffer::default();
        tf.insert_dynamic("odom", "base_link", at(3.0), &xyz(1.0, 0.0, 0.0))
            .unwrap();
        let mut g = GoalTracker::new(
            "base_link",
            "ar_marker_0",
            Isometry3::identity(),
            "odom",
            1.0,
        );
        let pose = PoseGoal {
            frame: "odom".into(),
            frame_t_goal: xyz(1.5, 0.2, 0.6),
            stamp: at(1.0),
        };
        let goal = g.resolve(&tf, at(3.0), at(3.0), Some(&pose)).unwrap();
        assert_eq!(goal.source, GoalSource::Topic);
        assert!((goal.base_t_goal.translation.vector - Vector3::new(0.5, 0.2, 0.6)).norm() < 1e-12);
        let in_base = PoseGoal {
            frame: String::new(),
            ..pose
        };
        let goal = g.resolve(&tf, at(3.0), at(3.0), Some(&in_base)).unwrap();
        assert!((goal.base_t_goal.translation.vector - Vector3::new(1.5, 0.2, 0.6)).norm() < 1e-12);
    }

    #[test]
    fn a_filtered_goal_stays_put_in_the_world_through_noisy_detections() {
        use crate::servo::goal_filter::{GoalFilterKind, GoalFilterSettings};
        use rand::SeedableRng;
        use rand_distr::{Distribution, Normal};
        // The base drives at 0.2 m/s; the object stands at (1.0, 0.5, 0.7) in odom and
        // is detected at 15 Hz with 5 mm noise per axis.
        let run = |kind| {
            let mut g = GoalTracker::new(
                "base_link",
                "ar_marker_0",
                Isometry3::identity(),
                "odom",
                1.0,
            )
            .with_filter(GoalFilterSettings {
                kind,
                ..GoalFilterSettings::default()
            });
            let noise = Normal::new(0.0, 0.005).unwrap();
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
            let mut tf = TfBuffer::default();
            let mut sq = Vec::new();
            for k in 0..100 {
                let t = 10.0 + f64::from(k) / 15.0;
                let x = 0.2 * (t - 10.0);
                tf.insert_dynamic("odom", "base_link", at(t), &xyz(x, 0.0, 0.0))
                    .unwrap();
                let n = Vector3::from_fn(|_, _| noise.sample(&mut rng));
                let seen = xyz(1.0 - x + n.x, 0.5 + n.y, 0.7 + n.z);
                tf.insert_dynamic("base_link", "ar_marker_0", at(t), &seen)
                    .unwrap();
                let goal = g.resolve(&tf, at(t), at(10.0), None).unwrap();
                assert_eq!(goal.source, GoalSource::Tf);
                if t >= 12.0 {
                    let truth = Vector3::new(1.0 - x, 0.5, 0.7);
                    sq.push((goal.base_t_goal.translation.vector - truth).norm_squared());
                }
            }
            let spread = g.filter().spread();
            ((sq.iter().sum::<f64>() / sq.len() as f64).sqrt(), spread)
        };
        let (latest, none) = run(GoalFilterKind::Latest);
        let (averaged, spread) = run(GoalFilterKind::Average);
        assert_eq!(none, [0.0; 3]);
        assert!(latest > 0.006, "{latest}");
        assert!(
            averaged < 0.4 * latest,
            "averaged {averaged} m vs latest {latest} m"
        );
        assert!(
            spread.iter().all(|s| (0.003..0.007).contains(s)),
            "{spread:?}"
        );
    }
}
