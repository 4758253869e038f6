//! [`InputTimeline`]: the node's inputs in a bag — `/joint_states`, `/tf`,
//! `/tf_static`, `~event_in` and the goal topic — merged in record-time order, for the
//! time-aligned replay.

use super::error::BagError;
use super::reader::BagFile;
use crate::ros::Stamp;
use crate::ros::msgs::{geometry_msgs, sensor_msgs, std_msgs, tf2_msgs};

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
        inputs.sort_by_key(|(t, _)| *t);
        Ok(Self { inputs, has_events })
    }

    /// First and last record time.
    #[must_use]
    pub fn span(&self) -> Option<(Stamp, Stamp)> {
        Some((self.inputs.first()?.0, self.inputs.last()?.0))
    }
}

#[cfg(test)]
mod tests {
    use super::resolve;

    #[test]
    fn private_and_global_names() {
        assert_eq!(resolve("/wbs", "~event_in"), "/wbs/event_in");
        assert_eq!(resolve("wbs", "goal"), "/goal");
        assert_eq!(resolve("/wbs/", "/x"), "/x");
    }
}
