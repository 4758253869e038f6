//! [`NodeInputs`]: what the simulated robot publishes to the node in a trial — joint
//! states and the tf tree (odometry, head camera, marker detections) — kept in the
//! same [`JointStateCache`] and [`TfBuffer`] the ROS node fills from its topics, so a
//! trial's [`crate::servo::NodeCore`] looks its inputs up exactly as the node does.
//!
//! ```text
//!   odom ──▶ base_link ──▶ head_camera ──▶ goal_marker   (detections, image stamp)
//!                 │                    └─▶ ee_marker     (end-effector marker)
//!                 └─▶ goal_marker  (without perception faults: the exact goal)
//! ```
//!
//! Simulated time `t` (s from the trial's start) maps to stamps `EPOCH + t`: stamp 0
//! means "static" to tf.

use nalgebra::Isometry3;

use crate::servo::Stamp;
use crate::servo::joint_state_cache::JointStateCache;
use crate::servo::tf::TfBuffer;

/// The odometry frame (fixed in the world): the trial's `odom`.
pub const FIXED_FRAME: &str = "odom";
/// The head camera's optical frame (as the robot believes it: with the calibration
/// error of its mount).
pub const CAMERA_FRAME: &str = "head_camera";
/// The goal marker's frame.
pub const GOAL_FRAME: &str = "goal_marker";
/// The end-effector marker's frame (the marker sits at the end effector).
pub const EE_MARKER_FRAME: &str = "ee_marker";

/// Simulated time 0 as a stamp (s): any time well away from 0.
const EPOCH_SECS: u64 = 1_000;
/// How long tf keeps samples (s): longer than any detection latency.
const TF_CACHE_SECS: u64 = 10;

/// The stamp of simulated time `t` (s ≥ 0; rounded to the nanosecond).
#[must_use]
pub fn stamp_at(t: f64) -> Stamp {
    let nanos = (t.max(0.0) * 1e9).round();
    // Saturates (as `as` does) far beyond any trial length.
    Stamp::from_nanos(EPOCH_SECS * 1_000_000_000 + nanos as u64)
}

/// Joint states and tf as the simulated robot publishes them.
#[derive(Debug)]
pub struct NodeInputs {
    base_frame: String,
    joint_names: Vec<String>,
    joints: JointStateCache,
    tf: TfBuffer,
    /// Insertions refused (e.g. a non-finite pose): the node then sees the data as
    /// missing, as a dropped message.
    refused: usize,
}

impl NodeInputs {
    /// Inputs for a robot with `joint_names` (chain order) whose base frame is
    /// `base_frame`.
    #[must_use]
    pub fn new(base_frame: &str, joint_names: Vec<String>) -> Self {
        Self {
            base_frame: base_frame.to_owned(),
            joint_names,
            joints: JointStateCache::new(),
            tf: TfBuffer::new(
                std::time::Duration::from_secs(TF_CACHE_SECS),
                std::time::Duration::ZERO,
            ),
            refused: 0,
        }
    }

    /// The joint-state cache (for [`crate::servo::NodeCore::tick`]).
    #[must_use]
    pub fn joints(&self) -> &JointStateCache {
        &self.joints
    }

    /// The tf buffer (for [`crate::servo::NodeCore::tick`]).
    #[must_use]
    pub fn tf(&self) -> &TfBuffer {
        &self.tf
    }

    /// How many publications tf or the joint cache refused.
    #[must_use]
    pub fn refused(&self) -> usize {
        self.refused
    }

    /// `/joint_states` at `t`: measured positions (rad, chain order).
    pub fn publish_joints(&mut self, t: f64, q: &[f64]) {
        if self
            .joints
            .update(&self.joint_names, q, &[], stamp_at(t))
            .is_err()
        {
            self.refused += 1;
        }
    }

    /// `/joint_states` at `t` of joints outside the chain (the head's): `names` at `q`
    /// (rad), as a second publisher would send them.
    pub fn publish_other_joints(&mut self, t: f64, names: &[String], q: &[f64]) {
        if self.joints.update(names, q, &[], stamp_at(t)).is_err() {
            self.refused += 1;
        }
    }

    /// Inserts into tf, counting a refusal. A function of the fields, not of `self`, so
    /// that the base frame's name can be passed without copying it every tick.
    fn insert(
        tf: &mut TfBuffer,
        refused: &mut usize,
        (parent, child): (&str, &str),
        t: f64,
        pose: &Isometry3<f64>,
    ) {
        if tf.insert_dynamic(parent, child, stamp_at(t), pose).is_err() {
            *refused += 1;
        }
    }

    /// Odometry at `t`: `odom_T_base`.
    pub fn publish_odometry(&mut self, t: f64, odom_t_base: &Isometry3<f64>) {
        let frames = (FIXED_FRAME, self.base_frame.as_str());
        Self::insert(&mut self.tf, &mut self.refused, frames, t, odom_t_base);
    }

    /// The head camera at `t` (robot_state_publisher on the head joints):
    /// `base_T_camera` as the robot believes it.
    pub fn publish_camera(&mut self, t: f64, base_t_camera: &Isometry3<f64>) {
        let frames = (self.base_frame.as_str(), CAMERA_FRAME);
        Self::insert(&mut self.tf, &mut self.refused, frames, t, base_t_camera);
    }

    /// The exact goal at `t` (no perception): `base_T_goal`.
    pub fn publish_exact_goal(&mut self, t: f64, base_t_goal: &Isometry3<f64>) {
        let frames = (self.base_frame.as_str(), GOAL_FRAME);
        Self::insert(&mut self.tf, &mut self.refused, frames, t, base_t_goal);
    }

    /// A detection of `marker_frame` in an image taken at `stamp` (s):
    /// `camera_T_marker` as measured.
    pub fn publish_detection(
        &mut self,
        marker_frame: &str,
        stamp: f64,
        camera_t_marker: &Isometry3<f64>,
    ) {
        Self::insert(
            &mut self.tf,
            &mut self.refused,
            (CAMERA_FRAME, marker_frame),
            stamp,
            camera_t_marker,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    #[test]
    fn a_detection_is_seen_through_odometry_at_its_image_time() {
        let mut inputs = NodeInputs::new("base_link", vec!["j".to_owned()]);
        let cam = Isometry3::from_parts(
            Translation3::new(0.1, 0.0, 1.2),
            UnitQuaternion::from_euler_angles(0.0, 0.3, 0.0),
        );
        let marker = Isometry3::translation(0.0, 0.0, 0.8);
        for (i, t) in [0.0, 0.01, 0.02].into_iter().enumerate() {
            let odom_t_base = Isometry3::translation(0.1 * i as f64, 0.0, 0.0);
            inputs.publish_odometry(t, &odom_t_base);
            inputs.publish_camera(t, &cam);
            inputs.publish_joints(t, &[0.5]);
        }
        inputs.publish_detection(GOAL_FRAME, 0.01, &marker);
        let found = inputs
            .tf()
            .lookup_stamped(FIXED_FRAME, GOAL_FRAME, Stamp::ZERO)
            .unwrap();
        assert_eq!(found.stamp, stamp_at(0.01));
        let expected = Isometry3::translation(0.1, 0.0, 0.0) * cam * marker;
        assert!(
            (found.target_t_source.translation.vector - expected.translation.vector).norm() < 1e-12
        );
        assert_eq!(
            inputs.joints().get("j").map(|s| s.stamp),
            Some(stamp_at(0.02))
        );
        assert_eq!(inputs.refused(), 0);
        inputs.publish_camera(0.03, &Isometry3::translation(f64::NAN, 0.0, 0.0));
        assert_eq!(inputs.refused(), 1);
        assert!(!stamp_at(0.0).is_zero());
    }
}
