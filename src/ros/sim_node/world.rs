//! [`SimWorld`]: the kinematic robot ([`SimRobot`]) driven by velocity commands as
//! MBot's Gazebo controllers take them (per-joint velocities, base twist, each
//! zeroed when older than the command timeout), and the object marker seen through
//! optional perception faults. Plain Rust on simulated seconds since start.

use nalgebra::{Isometry3, Translation3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::model::{BaseKind, Chain};
use crate::sim::faults::{PerceptionFaults, noisy_pose};
use crate::sim::marker_tracker::MarkerTracker;
use crate::sim::{BasePose, SimRobot};

/// The simulated world.
#[derive(Debug, Clone)]
pub struct SimWorld {
    robot: SimRobot,
    joint_commands: Vec<(f64, f64)>,
    base_command: ([f64; 3], f64),
    command_timeout: f64,
    object: Isometry3<f64>,
    object_velocity: Vector3<f64>,
    tracker: Option<MarkerTracker>,
    faults: Option<PerceptionFaults>,
    rng: ChaCha8Rng,
    last_published: Option<f64>,
}

/// A marker detection to publish: image time (s since start) and `odom_T_marker`.
pub type MarkerSighting = (f64, Isometry3<f64>);

impl SimWorld {
    /// A robot with `chain`'s joints at `start` (clamped), base at the odom origin, the
    /// object at `odom_t_object` moving at `object_velocity` (`object`; m/s, odom); `faults`
    /// (`None`: the marker is published exactly at every step); commands older than
    /// `command_timeout` s count as zero.
    #[must_use]
    pub fn new(
        chain: &Chain,
        base_kind: BaseKind,
        start: &[f64],
        (odom_t_object, object_velocity): (Isometry3<f64>, Vector3<f64>),
        faults: Option<PerceptionFaults>,
        command_timeout: f64,
        seed: u64,
    ) -> Self {
        Self {
            robot: SimRobot::new(chain.position_limits(), base_kind, start, 0.0),
            joint_commands: vec![(0.0, f64::NEG_INFINITY); chain.dof()],
            base_command: ([0.0; 3], f64::NEG_INFINITY),
            command_timeout,
            object: odom_t_object,
            object_velocity,
            tracker: faults.map(MarkerTracker::new),
            faults,
            rng: ChaCha8Rng::seed_from_u64(seed),
            last_published: None,
        }
    }

    /// A velocity command (rad/s) for joint `index` received at `t`; non-finite → 0.
    pub fn command_joint(&mut self, index: usize, velocity: f64, t: f64) {
        if let Some(slot) = self.joint_commands.get_mut(index) {
            *slot = (if velocity.is_finite() { velocity } else { 0.0 }, t);
        }
    }

    /// A base twist `[ẋ, ẏ, θ̇]` (base frame) received at `t`.
    pub fn command_base(&mut self, twist: [f64; 3], t: f64) {
        self.base_command = (twist.map(|v| if v.is_finite() { v } else { 0.0 }), t);
    }

    /// Moves the object to `odom_t_object` (at rest unless a velocity is set again).
    pub fn set_object(&mut self, odom_t_object: Isometry3<f64>, velocity: Vector3<f64>) {
        self.object = odom_t_object;
        self.object_velocity = velocity;
    }

    /// Integrates `dt` seconds ending at time `t` with the commands in force.
    pub fn step(&mut self, t: f64, dt: f64) {
        let fresh = |stamp: f64| t - stamp <= self.command_timeout;
        let joints: Vec<f64> = self
            .joint_commands
            .iter()
            .map(|&(v, s)| if fresh(s) { v } else { 0.0 })
            .collect();
        let base = if fresh(self.base_command.1) {
            self.base_command.0
        } else {
            [0.0; 3]
        };
        self.robot.apply(&joints, base, dt);
        let v = self.object_velocity * dt;
        self.object.translation = Translation3::from(self.object.translation.vector + v);
    }

    /// Joint positions (rad, chain order).
    #[must_use]
    pub fn joint_positions(&self) -> &[f64] {
        self.robot.joint_positions()
    }

    /// The base pose in odom.
    #[must_use]
    pub fn base(&self) -> BasePose {
        self.robot.base()
    }

    /// The true object pose in odom.
    #[must_use]
    pub fn object(&self) -> Isometry3<f64> {
        self.object
    }

    /// The newest marker detection not yet returned (image time, measured
    /// `odom_T_marker`): every step without faults; with faults at the detection rate,
    /// with noise, latency and random drop-outs.
    pub fn marker_sighting(&mut self, t: f64) -> Option<MarkerSighting> {
        let (Some(tracker), Some(faults)) = (&mut self.tracker, self.faults) else {
            return Some((t, self.object));
        };
        if tracker.due(t, &mut self.rng) && tracker.dropout_allows(t, &mut self.rng) {
            let measured = noisy_pose(
                &self.object,
                faults.position_noise,
                faults.orientation_noise,
                &mut self.rng,
            );
            tracker.record(t, measured);
        }
        let latest = tracker.latest(t).copied()?;
        if self.last_published == Some(latest.stamp) {
            return None;
        }
        self.last_published = Some(latest.stamp);
        Some((latest.stamp, latest.odom_t_marker))
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::UnitQuaternion;

    use super::*;
    use crate::model::RobotConfig;
    use crate::sim::faults::Occlusion;

    fn chain() -> Chain {
        let cfg = RobotConfig::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml"))
            .unwrap();
        cfg.load_chain().unwrap().1
    }

    #[test]
    fn commands_move_the_robot_until_they_time_out() {
        let chain = chain();
        let object =
            Isometry3::from_parts(Translation3::new(1.0, 0.0, 0.7), UnitQuaternion::identity());
        let mut w = SimWorld::new(
            &chain,
            BaseKind::Omnidirectional,
            &[0.0; 7],
            (object, Vector3::new(0.1, 0.0, 0.0)),
            None,
            0.25,
            1,
        );
        w.command_joint(0, 0.5, 0.0);
        w.command_base([0.2, 0.0, 0.0], 0.0);
        w.step(0.1, 0.1);
        assert!((w.joint_positions()[0] - 0.05).abs() < 1e-12);
        assert!((w.base().x - 0.02).abs() < 1e-12);
        // 0.3 s after the last command: stale, no motion.
        w.step(0.3, 0.1);
        assert!((w.joint_positions()[0] - 0.05).abs() < 1e-12);
        assert!((w.object().translation.x - 1.02).abs() < 1e-12);
        assert_eq!(w.marker_sighting(0.3).map(|s| s.0), Some(0.3));
    }

    #[test]
    fn faulty_marker_comes_at_its_rate_with_latency() {
        let chain = chain();
        let faults = PerceptionFaults {
            detection_rate: 10.0,
            latency: 0.05,
            position_noise: 0.001,
            occlusion: Occlusion::None,
            ..PerceptionFaults::default()
        };
        let mut w = SimWorld::new(
            &chain,
            BaseKind::Omnidirectional,
            &[0.0; 7],
            (Isometry3::identity(), Vector3::zeros()),
            Some(faults),
            0.25,
            7,
        );
        let mut seen = Vec::new();
        for k in 0..100 {
            let t = f64::from(k) * 0.01;
            if let Some((stamp, pose)) = w.marker_sighting(t) {
                assert!(t - stamp >= 0.05 - 1e-9, "latency");
                assert!(pose.translation.vector.norm() < 0.01);
                seen.push(stamp);
            }
        }
        assert!((9..=11).contains(&seen.len()), "{seen:?}");
    }
}
