//! The real-robot faults the simulator can add, each a parameter (all off by default):
//! marker noise, detection rate and jitter, latency, occlusion, limited field of
//! view, encoder noise and backlash, and calibration error.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::RngExt;
use rand_distr::{Distribution, Normal};

/// How the object marker can be hidden from the camera.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Occlusion {
    /// Always visible (in the field of view).
    None,
    /// Hidden while a link of the arm (a capsule of `link_radius` m around the
    /// segments between joint origins and the tip) crosses the line of sight
    /// from the camera to the marker — what the paper saw on the real robot.
    ArmBetween {
        /// Capsule radius of the arm links (m).
        link_radius: f64,
    },
    /// Random drop-outs: visible and hidden spells with exponential durations.
    Dropout {
        /// Mean visible spell (s).
        mean_visible: f64,
        /// Mean hidden spell (s).
        mean_hidden: f64,
    },
}

/// Perception faults of the marker detector (both the object marker and the end-effector marker).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PerceptionFaults {
    /// σ of the marker position noise per axis, camera frame (m).
    pub position_noise: f64,
    /// σ of the marker orientation noise per axis (rad).
    pub orientation_noise: f64,
    /// Detections per second (Hz); 0 means an exact detection at every control tick.
    pub detection_rate: f64,
    /// Detection period jitter as a fraction: the period is uniform in `(1 ± jitter)/rate`.
    pub rate_jitter: f64,
    /// Time from image to detection (s).
    pub latency: f64,
    /// Occlusion model of the object marker.
    pub occlusion: Occlusion,
    /// Full horizontal and vertical field of view of the camera (rad); `None`: unlimited.
    pub field_of_view: Option<[f64; 2]>,
}

impl Default for PerceptionFaults {
    fn default() -> Self {
        Self {
            position_noise: 0.0,
            orientation_noise: 0.0,
            detection_rate: 0.0,
            rate_jitter: 0.0,
            latency: 0.0,
            occlusion: Occlusion::None,
            field_of_view: None,
        }
    }
}

/// What limits the head camera's view beyond [`PerceptionFaults`]: range, pan limits
/// and the robot's own parts hiding the goal marker (the real-robot-like model, see
/// [`super::real_like`]). The default limits nothing.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CameraView {
    /// Largest camera-to-marker distance at which the marker is detected (m);
    /// `f64::INFINITY`: unlimited.
    pub max_range: f64,
    /// Pan joint limits `[lower, upper]` (rad) narrower than the URDF's; `None`: the URDF's.
    pub pan_limits: Option<[f64; 2]>,
    /// URDF links whose collision primitives (on the true robot) hide a marker behind
    /// them; empty: none (or the capsule model of [`Occlusion::ArmBetween`]).
    pub occluding_links: Vec<String>,
    /// Taken off every side of those primitives (m): collision geometry is an envelope
    /// around the part the camera sees.
    pub occluder_margin: f64,
    /// The last metres of the line of sight before a marker that are not tested (the
    /// surface it lies on), m.
    pub marker_clearance: f64,
    /// Whether the arm (not the hand carrying it) can hide the end-effector marker.
    pub occlude_ee_marker: bool,
}

impl Default for CameraView {
    fn default() -> Self {
        Self {
            max_range: f64::INFINITY,
            pan_limits: None,
            occluding_links: Vec::new(),
            occluder_margin: 0.0,
            marker_clearance: 0.0,
            occlude_ee_marker: false,
        }
    }
}

/// Actuation and sensing faults of the arm joints.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointFaults {
    /// σ of the encoder noise (rad).
    pub encoder_noise: f64,
    /// Backlash dead band (rad): the output lags the motor by up to half of it.
    pub backlash: f64,
}

/// Magnitudes of the calibration error between the controller's model and the true robot.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationFaults {
    /// σ of each joint's zero offset (rad).
    pub joint_offset: f64,
    /// σ of the camera-mount position error per axis (m).
    pub camera_position: f64,
    /// σ of the camera-mount orientation error per axis (rad).
    pub camera_orientation: f64,
}

/// One draw of the calibration error for a trial.
#[derive(Debug, Clone, PartialEq)]
pub struct CalibrationError {
    /// Joint zero offsets (rad): the true joint is at `q_model + offset`.
    pub joint_offsets: Vec<f64>,
    /// `camera_believed_T_camera_true`: the error of the camera mount.
    pub camera_offset: Isometry3<f64>,
}

impl CalibrationFaults {
    /// Draws offsets for `dof` joints and the camera.
    pub fn draw(&self, dof: usize, rng: &mut impl RngExt) -> CalibrationError {
        let mut n = |sigma: f64| gaussian(rng, sigma);
        let joint_offsets = (0..dof).map(|_| n(self.joint_offset)).collect();
        let t = Vector3::new(
            n(self.camera_position),
            n(self.camera_position),
            n(self.camera_position),
        );
        let r = Vector3::new(
            n(self.camera_orientation),
            n(self.camera_orientation),
            n(self.camera_orientation),
        );
        CalibrationError {
            joint_offsets,
            camera_offset: Isometry3::from_parts(
                Translation3::from(t),
                UnitQuaternion::from_scaled_axis(r),
            ),
        }
    }
}

/// A zero-mean normal sample of standard deviation `sigma` (0 for `sigma <= 0`).
pub fn gaussian(rng: &mut impl RngExt, sigma: f64) -> f64 {
    match Normal::new(0.0, sigma) {
        Ok(d) if sigma > 0.0 => d.sample(rng),
        _ => 0.0,
    }
}

/// `pose` perturbed by Gaussian noise in its own frame (m, rad).
pub fn noisy_pose(
    pose: &Isometry3<f64>,
    position_sigma: f64,
    orientation_sigma: f64,
    rng: &mut impl RngExt,
) -> Isometry3<f64> {
    if position_sigma <= 0.0 && orientation_sigma <= 0.0 {
        return *pose;
    }
    let mut n = |s| gaussian(rng, s);
    let dt = Vector3::new(n(position_sigma), n(position_sigma), n(position_sigma));
    let dr = Vector3::new(
        n(orientation_sigma),
        n(orientation_sigma),
        n(orientation_sigma),
    );
    pose * Isometry3::from_parts(Translation3::from(dt), UnitQuaternion::from_scaled_axis(dr))
}
