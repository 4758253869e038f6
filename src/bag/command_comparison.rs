//! [`CommandSeries`] and [`Comparison`]: the commands a bag recorded on one topic
//! (`geometry_msgs/Twist` base command, a per-joint `std_msgs/Float64`
//! `/<joint>_velocity_controller/command`, or a `std_msgs/Float64MultiArray` group
//! command), lined up with the replayed ticks by nearest-preceding time: each recorded
//! message is compared with the last replayed tick that published a command at or
//! before its record time.

use serde::Serialize;

use super::error::BagError;
use super::reader::BagFile;
use crate::msgs::{geometry_msgs, std_msgs};
use crate::servo::Stamp;

/// Which part of the command a topic carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CommandPart {
    /// `[ẋ, ẏ, θ̇]` of the base (Twist: linear.x, linear.y, angular.z).
    Base,
    /// One arm joint (chain index).
    Joint(usize),
    /// All arm joints (chain order).
    Arm,
}

/// A recorded command topic.
#[derive(Debug, Clone)]
pub struct CommandSeries {
    /// The topic.
    pub topic: String,
    /// What it carries.
    pub part: CommandPart,
    /// `(record time, values)`.
    pub messages: Vec<(Stamp, Vec<f64>)>,
}

impl CommandSeries {
    /// Reads `topic` from `bag`, by its connection's type; `joint_names` (chain order)
    /// map `/<joint>_velocity_controller/command` to a joint.
    ///
    /// # Errors
    /// [`BagError::MissingTopics`] when the topic has no message, [`BagError::Config`]
    /// for a type that is no command, decode errors.
    pub fn from_bag(bag: &BagFile, topic: &str, joint_names: &[String]) -> Result<Self, BagError> {
        let kind = bag
            .connections()
            .values()
            .find(|c| c.topic == topic)
            .map(|c| c.kind.clone());
        let Some(kind) = kind.filter(|_| bag.has_topic(topic)) else {
            return Err(BagError::MissingTopics {
                path: bag.path().to_path_buf(),
                reason: format!("no messages on the compare topic {topic}"),
                found: bag.topics_text(),
            });
        };
        let (part, messages) = match kind.as_str() {
            "geometry_msgs/Twist" => (
                CommandPart::Base,
                bag.decode_topic::<geometry_msgs::Twist>(topic)?
                    .into_iter()
                    .map(|(t, m)| (t, vec![m.linear.x, m.linear.y, m.angular.z]))
                    .collect(),
            ),
            "std_msgs/Float64" => {
                let joint = topic
                    .trim_start_matches('/')
                    .strip_suffix("_velocity_controller/command")
                    .and_then(|j| joint_names.iter().position(|n| n == j))
                    .ok_or_else(|| {
                        BagError::Config(format!(
                            "--compare-topic {topic}: a Float64 command topic must be \
                             /<joint>_velocity_controller/command of a chain joint ({})",
                            joint_names.join(", ")
                        ))
                    })?;
                (
                    CommandPart::Joint(joint),
                    bag.decode_topic::<std_msgs::Float64>(topic)?
                        .into_iter()
                        .map(|(t, m)| (t, vec![m.data]))
                        .collect(),
                )
            }
            "std_msgs/Float64MultiArray" => (
                CommandPart::Arm,
                bag.decode_topic::<std_msgs::Float64MultiArray>(topic)?
                    .into_iter()
                    .map(|(t, m)| (t, m.data))
                    .collect(),
            ),
            other => {
                return Err(BagError::Config(format!(
                    "--compare-topic {topic}: type {other} is not a command \
                     (geometry_msgs/Twist, std_msgs/Float64, std_msgs/Float64MultiArray)"
                )));
            }
        };
        Ok(Self {
            topic: topic.to_owned(),
            part,
            messages,
        })
    }

    /// The values of this topic's part in a replayed command.
    #[must_use]
    pub fn select(&self, joint_velocities: &[f64], base_velocity: &[f64; 3]) -> Vec<f64> {
        match self.part {
            CommandPart::Base => base_velocity.to_vec(),
            CommandPart::Joint(i) => vec![joint_velocities.get(i).copied().unwrap_or(f64::NAN)],
            CommandPart::Arm => joint_velocities.to_vec(),
        }
    }
}

/// Replayed vs recorded commands on one topic.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    /// The topic.
    pub topic: String,
    /// Recorded messages compared.
    pub matched: usize,
    /// Recorded messages with no replayed command at or before them.
    pub unmatched: usize,
    /// Largest absolute difference of one component (rad/s, m/s).
    pub max_abs_diff: f64,
    /// Root mean square of all component differences.
    pub rms_diff: f64,
}

/// A replayed command: tick time, joint velocities, base velocity.
pub type ReplayedCommand<'a> = (Stamp, &'a [f64], &'a [f64; 3]);

/// Compares `series` with `replayed` (commands published by the replay, in time
/// order) by nearest-preceding alignment.
#[must_use]
pub fn compare(series: &CommandSeries, replayed: &[ReplayedCommand<'_>]) -> Comparison {
    let (mut matched, mut unmatched, mut max, mut sum_sq) = (0, 0, 0.0_f64, 0.0);
    let mut count = 0_u32;
    let mut k = 0;
    for (time, recorded) in &series.messages {
        while k < replayed.len() && replayed[k].0 <= *time {
            k += 1;
        }
        let Some((_, joints, base)) = k.checked_sub(1).map(|i| replayed[i]) else {
            unmatched += 1;
            continue;
        };
        let ours = series.select(joints, base);
        matched += 1;
        for (i, r) in recorded.iter().enumerate() {
            let d = (ours.get(i).copied().unwrap_or(f64::NAN) - r).abs();
            let d = if d.is_nan() { f64::INFINITY } else { d };
            max = max.max(d);
            sum_sq += d * d;
            count += 1;
        }
    }
    Comparison {
        topic: series.topic.clone(),
        matched,
        unmatched,
        max_abs_diff: max,
        rms_diff: if count == 0 {
            0.0
        } else {
            (sum_sq / f64::from(count)).sqrt()
        },
    }
}
