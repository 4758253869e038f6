//! [`InputTimeline`]: the node's inputs in a bag — `/joint_states`, `/tf`,
//! `/tf_static`, `~event_in` and the goal topic — merged in record-time order, for the
//! time-aligned replay — and [`InputTimeline::dense_span`], the part of it a replay
//! ticks through.
//!
//! **Outliers.** A message recorded far from the others — at `t = 0` under
//! `/use_sim_time` before `/clock` arrived, or after a clock jump — would make the
//! replay tick through the whole gap (~10¹⁰ ticks from 0 to an epoch time). The
//! record times are split wherever consecutive ones are more than `max_gap` apart;
//! the segment with the most inputs is the dense span, and the inputs outside it are
//! [`OutlierInput`]s: those before it are fed before its first tick (what a latched
//! message such as `/tf_static` recorded early is for), those after it are not
//! replayed. The replay reports both.

use std::time::Duration;

use serde::Serialize;

use super::error::BagError;
use super::reader::BagFile;
use crate::msgs::{geometry_msgs, sensor_msgs, std_msgs, tf2_msgs, visualization_msgs};
use crate::servo::Stamp;

/// One input message.
#[derive(Debug, Clone)]
pub enum Input {
    /// `/joint_states`.
    JointState(sensor_msgs::JointState),
    /// `/tf` (`false`) or `/tf_static` (`true`).
    Tf(tf2_msgs::TFMessage, bool),
    /// `~event_in` text.
    Event(String),
    /// A goal on the goal topic.
    GoalPose(geometry_msgs::PoseStamped),
    /// Scene obstacles on `~obstacles`.
    Obstacles(visualization_msgs::MarkerArray),
}

/// The topics a replay reads (absolute names).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InputTopics {
    /// `sensor_msgs/JointState`, default `/joint_states`.
    pub joint_states: String,
    /// `tf2_msgs/TFMessage`, default `/tf`.
    pub tf: String,
    /// `tf2_msgs/TFMessage`, default `/tf_static`.
    pub tf_static: String,
    /// `std_msgs/String`, default `/whole_body_servo/event_in`.
    pub event_in: String,
    /// `geometry_msgs/PoseStamped`, default `/whole_body_servo/goal_pose`.
    pub goal_pose: String,
    /// `visualization_msgs/MarkerArray`, default `/whole_body_servo/obstacles`.
    pub obstacles: String,
}

impl InputTopics {
    /// The node's topics for node name `node` (e.g. `/whole_body_servo`) and its
    /// `goal_pose_topic` setting (`~` = private).
    #[must_use]
    pub fn for_node(node: &str, goal_pose_topic: &str) -> Self {
        Self {
            joint_states: "/joint_states".into(),
            tf: "/tf".into(),
            tf_static: "/tf_static".into(),
            event_in: resolve(node, "~event_in"),
            goal_pose: resolve(node, goal_pose_topic),
            obstacles: resolve(node, "~obstacles"),
        }
    }
}

/// `~name` → `node/name`, `name` → `/name`.
#[must_use]
pub fn resolve(node: &str, topic: &str) -> String {
    let node = format!("/{}", node.trim_matches('/'));
    match topic.strip_prefix('~') {
        Some(private) => format!("{node}/{}", private.trim_start_matches('/')),
        None if topic.starts_with('/') => topic.to_owned(),
        None => format!("/{topic}"),
    }
}

impl Input {
    /// The topic of `topics` this input came from.
    #[must_use]
    pub fn topic<'a>(&self, topics: &'a InputTopics) -> &'a str {
        match self {
            Self::JointState(_) => &topics.joint_states,
            Self::Tf(_, false) => &topics.tf,
            Self::Tf(_, true) => &topics.tf_static,
            Self::Event(_) => &topics.event_in,
            Self::GoalPose(_) => &topics.goal_pose,
            Self::Obstacles(_) => &topics.obstacles,
        }
    }
}

/// The span of record times a time-aligned replay ticks through.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DenseSpan {
    /// First record time in the span.
    pub start: Stamp,
    /// Last record time in the span.
    pub end: Stamp,
    /// Index of its first input in [`InputTimeline::inputs`].
    pub first: usize,
    /// One past the index of its last input.
    pub last: usize,
}

/// An input recorded outside the [`DenseSpan`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OutlierInput {
    /// Its topic.
    pub topic: String,
    /// Its record time (bag clock; s in JSON).
    #[serde(serialize_with = "secs")]
    pub time: Stamp,
    /// `true`: recorded before the span, fed before its first tick; `false`: after
    /// it, not replayed.
    pub fed: bool,
}

fn secs<S: serde::Serializer>(t: &Stamp, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_f64(t.as_secs_f64())
}

/// The inputs in record-time order.
#[derive(Debug, Clone, Default)]
pub struct InputTimeline {
    /// `(record time, input)`, sorted by time (stable).
    pub inputs: Vec<(Stamp, Input)>,
    /// Whether `~event_in` had any message.
    pub has_events: bool,
}

impl InputTimeline {
    /// Decodes the input topics of `bag`.
    ///
    /// # Errors
    /// [`BagError::MissingTopics`] without `/joint_states` or without any tf message;
    /// [`BagError::WrongType`] / [`BagError::Decode`] for a bad topic.
    pub fn from_bag(bag: &BagFile, topics: &InputTopics) -> Result<Self, BagError> {
        let mut missing = Vec::new();
        if !bag.has_topic(&topics.joint_states) {
            missing.push(topics.joint_states.clone());
        }
        if !bag.has_topic(&topics.tf) && !bag.has_topic(&topics.tf_static) {
            missing.push(format!("{} or {}", topics.tf, topics.tf_static));
        }
        if !missing.is_empty() {
            return Err(BagError::MissingTopics {
                path: bag.path().to_path_buf(),
                reason: format!(
                    "no messages on {}: a replay needs the joint states and the tf tree",
                    missing.join(" and ")
                ),
                found: bag.topics_text(),
            });
        }
        let mut inputs = Vec::new();
        for (t, m) in bag.decode_topic::<sensor_msgs::JointState>(&topics.joint_states)? {
            inputs.push((t, Input::JointState(m)));
        }
        for (topic, is_static) in [(&topics.tf, false), (&topics.tf_static, true)] {
            for (t, m) in bag.decode_topic::<tf2_msgs::TFMessage>(topic)? {
                inputs.push((t, Input::Tf(m, is_static)));
            }
        }
        let events = bag.decode_topic::<std_msgs::String>(&topics.event_in)?;
        let has_events = !events.is_empty();
        for (t, m) in events {
            inputs.push((t, Input::Event(m.data)));
        }
        for (t, m) in bag.decode_topic::<geometry_msgs::PoseStamped>(&topics.goal_pose)? {
            inputs.push((t, Input::GoalPose(m)));
        }
        for (t, m) in bag.decode_topic::<visualization_msgs::MarkerArray>(&topics.obstacles)? {
            inputs.push((t, Input::Obstacles(m)));
        }
        inputs.sort_by_key(|(t, _)| *t);
        Ok(Self { inputs, has_events })
    }

    /// First and last record time.
    #[must_use]
    pub fn span(&self) -> Option<(Stamp, Stamp)> {
        Some((self.inputs.first()?.0, self.inputs.last()?.0))
    }

    /// The longest run of inputs whose consecutive record times are at most `max_gap`
    /// apart (the first such run on a tie); `None` without inputs.
    #[must_use]
    pub fn dense_span(&self, max_gap: Duration) -> Option<DenseSpan> {
        let times: Vec<Stamp> = self.inputs.iter().map(|(t, _)| *t).collect();
        dense_run(&times, max_gap)
    }

    /// The inputs outside `span`, in record-time order.
    #[must_use]
    pub fn outliers(&self, span: &DenseSpan, topics: &InputTopics) -> Vec<OutlierInput> {
        let outlier = |fed: bool| {
            move |(time, input): &(Stamp, Input)| OutlierInput {
                topic: input.topic(topics).to_owned(),
                time: *time,
                fed,
            }
        };
        let before = self.inputs[..span.first].iter().map(outlier(true));
        let after = self.inputs[span.last..].iter().map(outlier(false));
        before.chain(after).collect()
    }
}

/// [`InputTimeline::dense_span`] of sorted `times`.
fn dense_run(times: &[Stamp], max_gap: Duration) -> Option<DenseSpan> {
    let mut best: Option<(usize, usize)> = None;
    let mut first = 0;
    for i in 1..=times.len() {
        let split = i == times.len()
            || times[i]
                .checked_since(times[i - 1])
                .is_none_or(|gap| gap > max_gap);
        if split {
            if best.is_none_or(|(a, b)| i - first > b - a) {
                best = Some((first, i));
            }
            first = i;
        }
    }
    let (first, last) = best.filter(|(a, b)| b > a)?;
    Some(DenseSpan {
        start: times[first],
        end: times[last - 1],
        first,
        last,
    })
}

#[cfg(test)]
mod tests {
    use std::time::Duration;

    use super::{DenseSpan, dense_run, resolve};
    use crate::servo::Stamp;

    fn at(secs: &[f64]) -> Vec<Stamp> {
        secs.iter()
            .map(|s| Stamp::from_secs_f64(*s).unwrap())
            .collect()
    }

    #[test]
    fn the_dense_span_leaves_out_records_far_from_the_others() {
        let gap = Duration::from_secs(10);
        let t = at(&[0.0, 1.7e9, 1.7e9 + 0.1, 1.7e9 + 0.2, 1.7e9 + 25.0]);
        let span = dense_run(&t, gap).unwrap();
        assert_eq!((span.first, span.last), (1, 4));
        assert_eq!((span.start, span.end), (t[1], t[3]));
        // No outliers: everything; one record; none.
        let t = at(&[5.0, 6.0, 15.5]);
        let all = DenseSpan {
            start: t[0],
            end: t[2],
            first: 0,
            last: 3,
        };
        assert_eq!(dense_run(&t, gap), Some(all));
        assert_eq!(
            dense_run(&t[..1], gap).map(|s| (s.first, s.last)),
            Some((0, 1))
        );
        assert_eq!(dense_run(&[], gap), None);
        // A tie goes to the first run.
        let t = at(&[1.0, 2.0, 100.0, 101.0]);
        assert_eq!(dense_run(&t, gap).map(|s| s.first), Some(0));
    }

    #[test]
    fn private_and_global_names() {
        assert_eq!(resolve("/wbs", "~event_in"), "/wbs/event_in");
        assert_eq!(resolve("wbs", "goal"), "/goal");
        assert_eq!(resolve("/wbs/", "/x"), "/x");
    }
}
