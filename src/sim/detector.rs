//! [`Detector`]: the head camera's marker detector — one model for the experiment
//! trials ([`super::run_trial`]) and the `sim` node's world.
//!
//! Each step the pan joint is aimed at where the goal marker was last reported (as the
//! robot believes it: through the model's camera frame), or at the true goal before the
//! first report (the operator points the head at the object). When the detector is due
//! (rate and jitter, [`MarkerTracker::due`]) and no drop-out hides the goal marker, a
//! marker is seen when its origin is in the field of view and range of the *true*
//! camera and, with an occlusion radius, no arm link crosses the line of sight except
//! within `occlusion_clearance` of the marker (its own support: the hand at the object,
//! the hand carrying the end-effector marker). The measurement is `camera_T_marker` of
//! the true camera with noise, reported in the *model's* camera frame (what
//! robot_state_publisher gives tf), after the latency: a camera-mount error shifts
//! what tf makes of it.
//!
//! Frames: `base` the robot's base frame, the camera frame REP 103 optical (z forward,
//! x right, y down); poses in metres and radians; times in seconds of simulated time.

use nalgebra::{Isometry3, Point3, Vector3};
use rand::RngExt;

use super::camera::{Camera, in_field_of_view, line_of_sight_blocked};
use super::faults::{Occlusion, PerceptionFaults, noisy_pose};
use super::marker_tracker::MarkerTracker;
use crate::model::Chain;

/// What the detector model needs beyond the camera chain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetectorConfig {
    /// Noise (camera frame), rate, jitter, latency and field of view of both markers;
    /// `occlusion: Dropout` gives the goal marker random drop-outs, `ArmBetween` is
    /// read as [`Self::occlusion_radius`] (the larger of the two counts).
    pub faults: PerceptionFaults,
    /// Largest camera-to-marker distance (m); `f64::INFINITY`: unlimited.
    pub max_range: f64,
    /// Capsule radius of the arm links hiding a marker behind them (m); 0: none.
    pub occlusion_radius: f64,
    /// Arm parts within this distance of a marker do not hide it, and the last metres
    /// of the line of sight this long are not tested (m).
    pub occlusion_clearance: f64,
    /// Whether the arm can hide the end-effector marker (beyond the clearance); `false`:
    /// the marker faces the camera whenever it is in view.
    pub occlude_ee_marker: bool,
}

impl DetectorConfig {
    /// A detector with `faults` and nothing else limiting it (range unlimited, the
    /// arm occlusion from `faults.occlusion`, no clearance, the end-effector marker
    /// never hidden by the arm).
    #[must_use]
    pub fn from_faults(faults: PerceptionFaults) -> Self {
        Self {
            faults,
            max_range: f64::INFINITY,
            occlusion_radius: 0.0,
            occlusion_clearance: 0.0,
            occlude_ee_marker: false,
        }
    }

    fn arm_radius(&self) -> f64 {
        match self.faults.occlusion {
            Occlusion::ArmBetween { link_radius } => link_radius.max(self.occlusion_radius),
            _ => self.occlusion_radius,
        }
    }
}

/// A marker report: image time (s) and `camera_T_marker` (the model's camera frame).
pub type Sighting = (f64, Isometry3<f64>);

/// What reached the robot at one step: each marker's newest report not yet returned.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sightings {
    /// The goal (object) marker.
    pub goal: Option<Sighting>,
    /// The end-effector marker.
    pub ee_marker: Option<Sighting>,
}

/// The truth at one camera step, in the base frame (m, rad).
#[derive(Debug, Clone, Copy)]
pub struct Scene<'a> {
    /// `odom_T_base`.
    pub odom_t_base: &'a Isometry3<f64>,
    /// `base_T_goal_marker`.
    pub base_t_goal: &'a Isometry3<f64>,
    /// `base_T_ee_marker`; `None`: no end-effector marker.
    pub base_t_ee_marker: Option<&'a Isometry3<f64>>,
    /// The arm as a polyline (joint origins and the tip) for the occlusion test.
    pub arm: &'a [Vector3<f64>],
}

/// The head camera's marker detector.
#[derive(Debug, Clone)]
pub struct Detector {
    camera: Camera,
    /// `camera_model_T_camera_true`: the mount error.
    mount_error: Isometry3<f64>,
    config: DetectorConfig,
    /// Goal reports: `(odom_p_marker as believed, camera_T_marker)`.
    goal: MarkerTracker<(Vector3<f64>, Isometry3<f64>)>,
    ee: MarkerTracker,
    goal_returned: Option<f64>,
    ee_returned: Option<f64>,
}

impl Detector {
    /// A detector on the camera at the tip of `camera_chain` (`base → optical frame` of
    /// the model; with one movable joint it is a pan joint), whose true camera sits at
    /// `mount_error` (`camera_model_T_camera_true`) in the model's camera frame.
    #[must_use]
    pub fn new(camera_chain: Chain, mount_error: Isometry3<f64>, config: DetectorConfig) -> Self {
        Self {
            camera: Camera::new(camera_chain),
            mount_error,
            goal: MarkerTracker::new(config.faults),
            ee: MarkerTracker::new(PerceptionFaults {
                occlusion: Occlusion::None,
                ..config.faults
            }),
            config,
            goal_returned: None,
            ee_returned: None,
        }
    }

    /// The pan angle (rad; 0 without a pan joint).
    #[must_use]
    pub fn pan(&self) -> f64 {
        self.camera.pan()
    }

    /// `base_T_camera` of the model (what tf says) at the current pan.
    pub fn base_t_camera_model(&mut self) -> Isometry3<f64> {
        self.camera.base_t_camera()
    }

    /// One camera step at `t`: aims the head, takes an image when due and returns the
    /// reports that reached the robot by `t` and were not returned before.
    pub fn perceive(&mut self, t: f64, scene: &Scene<'_>, rng: &mut impl RngExt) -> Sightings {
        let aim = self
            .goal
            .latest(t)
            .map(|d| {
                scene
                    .odom_t_base
                    .inverse_transform_point(&Point3::from(d.pose.0))
                    .coords
            })
            .unwrap_or(scene.base_t_goal.translation.vector);
        self.camera.aim_at(&aim);
        let base_t_model = self.camera.base_t_camera();
        let base_t_true = base_t_model * self.mount_error;
        let p = self.config.faults;

        let goal_p = scene.base_t_goal.translation.vector;
        if self.goal.due(t, rng)
            && self.goal.dropout_allows(t, rng)
            && self.sees(&base_t_true, &goal_p, scene.arm, true)
        {
            let measured = noisy_pose(
                &(base_t_true.inverse() * scene.base_t_goal),
                p.position_noise,
                p.orientation_noise,
                rng,
            );
            let odom_p = (scene.odom_t_base * base_t_model * measured)
                .translation
                .vector;
            self.goal.record(t, (odom_p, measured));
        }
        let goal = match self.goal.latest(t) {
            Some(d) if self.goal_returned != Some(d.stamp) => {
                self.goal_returned = Some(d.stamp);
                Some((d.stamp, d.pose.1))
            }
            _ => None,
        };

        let ee_marker = scene.base_t_ee_marker.and_then(|base_t_marker| {
            let marker_p = base_t_marker.translation.vector;
            let occlude = self.config.occlude_ee_marker;
            if self.ee.due(t, rng) && self.sees(&base_t_true, &marker_p, scene.arm, occlude) {
                let measured = noisy_pose(
                    &(base_t_true.inverse() * base_t_marker),
                    p.position_noise,
                    p.orientation_noise,
                    rng,
                );
                self.ee.record(t, measured);
            }
            match self.ee.latest(t) {
                Some(d) if self.ee_returned != Some(d.stamp) => {
                    self.ee_returned = Some(d.stamp);
                    Some((d.stamp, d.pose))
                }
                _ => None,
            }
        });
        Sightings { goal, ee_marker }
    }

    /// Whether the camera at `base_t_camera` sees the point `base_p_target`: in the
    /// field of view and range and, when `occlude`, not behind an arm link.
    fn sees(
        &self,
        base_t_camera: &Isometry3<f64>,
        base_p_target: &Vector3<f64>,
        arm: &[Vector3<f64>],
        occlude: bool,
    ) -> bool {
        let cam_p = base_t_camera.inverse_transform_point(&Point3::from(*base_p_target));
        if !in_field_of_view(&cam_p.coords, self.config.faults.field_of_view)
            || cam_p.coords.norm() > self.config.max_range
        {
            return false;
        }
        let radius = self.config.arm_radius();
        if !occlude || radius <= 0.0 {
            return true;
        }
        let clearance = self.config.occlusion_clearance;
        // Arm points within the clearance belong to the marker's support: the polyline
        // stops before the first of them.
        let kept = arm
            .iter()
            .position(|p| (p - base_p_target).norm() <= clearance)
            .unwrap_or(arm.len());
        !line_of_sight_blocked(
            &base_t_camera.translation.vector,
            base_p_target,
            &arm[..kept],
            radius,
            clearance,
        )
    }
}
