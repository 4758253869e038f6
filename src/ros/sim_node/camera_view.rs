//! [`CameraView`]: the sim node's head camera — its pose from the URDF chain
//! `base → camera frame` ([`crate::sim::camera::Camera`], the pan joint aimed at the
//! object), and what it can see: the offline simulator's field-of-view and arm
//! line-of-sight tests plus a range limit, with an optional camera-mount error.

use nalgebra::{Isometry3, Point3, Vector3};

use crate::model::Chain;
use crate::sim::camera::{Camera, in_field_of_view, line_of_sight_blocked};

/// What limits the camera's view (all off: it sees everything).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewLimits {
    /// Full horizontal and vertical field of view (rad); `None`: unlimited.
    pub field_of_view: Option<[f64; 2]>,
    /// Largest camera-to-marker distance (m); `f64::INFINITY`: unlimited.
    pub max_range: f64,
    /// Capsule radius of the arm links blocking the line of sight (m); 0: no occlusion.
    pub occlusion_radius: f64,
}

impl Default for ViewLimits {
    fn default() -> Self {
        Self {
            field_of_view: None,
            max_range: f64::INFINITY,
            occlusion_radius: 0.0,
        }
    }
}

/// The head camera on its chain from the base frame.
#[derive(Debug, Clone)]
pub struct CameraView {
    camera: Camera,
    joint_names: Vec<String>,
    limits: ViewLimits,
    mount_error: Isometry3<f64>,
}

impl CameraView {
    /// The camera at the tip of `chain` (`base → optical frame`, REP 103: z forward, x
    /// right, y down). `mount_error` is `camera_model_T_camera_true`: where the real
    /// camera is in the frame the URDF (and so tf) gives it.
    #[must_use]
    pub fn new(chain: Chain, limits: ViewLimits, mount_error: Isometry3<f64>) -> Self {
        Self {
            joint_names: chain.joint_names().map(str::to_owned).collect(),
            camera: Camera::new(chain),
            limits,
            mount_error,
        }
    }

    /// Turns the pan joint (if the chain has exactly one movable joint) toward
    /// `base_p_target` (base frame, m), within its limits.
    pub fn aim_at(&mut self, base_p_target: &Vector3<f64>) {
        self.camera.aim_at(base_p_target);
    }

    /// The movable joints of the camera chain and their positions (rad): the pan
    /// joint's angle, any other joint at 0. Published on `/joint_states` so that
    /// robot_state_publisher's `base → camera` agrees with the images.
    pub fn joint_states(&self) -> impl Iterator<Item = (&str, f64)> {
        let pan = self.camera.pan();
        self.joint_names
            .iter()
            .enumerate()
            .map(move |(i, n)| (n.as_str(), if i == 0 { pan } else { 0.0 }))
    }

    /// `base_T_camera` of the model (what tf says), at the current pan.
    pub fn base_t_camera_model(&mut self) -> Isometry3<f64> {
        self.camera.base_t_camera()
    }

    /// `base_T_camera` of the real camera (model · mount error).
    pub fn base_t_camera_true(&mut self) -> Isometry3<f64> {
        self.camera.base_t_camera() * self.mount_error
    }

    /// Whether the real camera at `base_t_camera` sees the point `base_p_target` (base
    /// frame): in the field of view and range, and — with an occlusion radius — no
    /// segment of the polyline `arm` (base frame) crossing the line of sight, except
    /// within `clearance` m of the target (the marker's own support).
    #[must_use]
    pub fn sees(
        &self,
        base_t_camera: &Isometry3<f64>,
        base_p_target: &Vector3<f64>,
        arm: &[Vector3<f64>],
        clearance: f64,
    ) -> bool {
        let cam_p = base_t_camera.inverse_transform_point(&Point3::from(*base_p_target));
        if !in_field_of_view(&cam_p.coords, self.limits.field_of_view)
            || cam_p.coords.norm() > self.limits.max_range
        {
            return false;
        }
        if self.limits.occlusion_radius <= 0.0 {
            return true;
        }
        // Arm points within the clearance belong to the marker's support (the hand
        // for the end-effector marker): the polyline stops before the first of them.
        let kept = arm
            .iter()
            .position(|p| (p - base_p_target).norm() <= clearance)
            .unwrap_or(arm.len());
        !line_of_sight_blocked(
            &base_t_camera.translation.vector,
            base_p_target,
            &arm[..kept],
            self.limits.occlusion_radius,
            clearance,
        )
    }
}
