//! The head camera: its pose from the URDF (with a pan joint aimed at the goal),
//! the field-of-view test and the arm-occlusion test of the line of sight.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use crate::kinematics::{ChainWorkspace, compute_forward_kinematics};
use crate::model::{Chain, PositionLimits};

/// A camera on a chain from the base: with one movable joint (a pan joint) it is
/// aimed at a point; with none it is fixed.
#[derive(Debug, Clone)]
pub struct Camera {
    chain: Chain,
    ws: ChainWorkspace,
    pan_limits: Option<PositionLimits>,
    q: Vec<f64>,
}

impl Camera {
    /// The camera at the tip of `chain` (`base_link → optical frame`, REP 103 optical axes: z forward).
    pub fn new(chain: Chain) -> Self {
        let pan_limits = (chain.dof() == 1).then(|| {
            chain.joints()[0]
                .position_limits()
                .unwrap_or(PositionLimits {
                    lower: -std::f64::consts::PI,
                    upper: std::f64::consts::PI,
                })
        });
        Self {
            ws: ChainWorkspace::new(&chain),
            q: vec![0.0; chain.dof()],
            chain,
            pan_limits,
        }
    }

    /// Turns the pan joint (if any) toward `target` (base frame), within its limits.
    pub fn aim_at(&mut self, target: &Vector3<f64>) {
        if let Some(l) = self.pan_limits {
            let origin = self.chain.joints()[0].placement().translation.vector;
            let d = target - origin;
            if d.x.hypot(d.y) > 1e-6 {
                self.q[0] = l.clamp(d.y.atan2(d.x));
            }
        }
    }

    /// The pan angle (rad), 0 without a pan joint.
    pub fn pan(&self) -> f64 {
        self.q.first().copied().unwrap_or(0.0)
    }

    /// `base_T_camera` at the current pan.
    pub fn base_t_camera(&mut self) -> Isometry3<f64> {
        match compute_forward_kinematics(&self.chain, &mut self.ws, &self.q) {
            Ok(p) => Isometry3::from_parts(
                p.translation,
                UnitQuaternion::from_rotation_matrix(&p.rotation),
            ),
            Err(_) => Isometry3::identity(),
        }
    }
}

/// Whether `p` (camera optical frame: z forward, x right, y down) lies in a
/// field of view of full angles `[horizontal, vertical]` (rad).
pub fn in_field_of_view(camera_p: &Vector3<f64>, fov: Option<[f64; 2]>) -> bool {
    let Some([h, v]) = fov else { return true };
    camera_p.z > 0.0
        && camera_p.x.atan2(camera_p.z).abs() <= 0.5 * h
        && camera_p.y.atan2(camera_p.z).abs() <= 0.5 * v
}

/// Whether a capsule of `radius` around the polyline `arm` crosses the segment
/// from `eye` to `target` (all in one frame), ignoring the last `clearance`
/// metres before the target (the object's own surface).
pub fn line_of_sight_blocked(
    eye: &Vector3<f64>,
    target: &Vector3<f64>,
    arm: &[Vector3<f64>],
    radius: f64,
    clearance: f64,
) -> bool {
    let sight = target - eye;
    let len = sight.norm();
    if len <= clearance {
        return false;
    }
    let end = eye + sight * ((len - clearance) / len);
    arm.windows(2)
        .any(|w| segment_distance(eye, &end, &w[0], &w[1]) < radius)
}

/// Shortest distance between segments `[p0, p1]` and `[q0, q1]`.
pub fn segment_distance(
    p0: &Vector3<f64>,
    p1: &Vector3<f64>,
    q0: &Vector3<f64>,
    q1: &Vector3<f64>,
) -> f64 {
    // Closest points of two segments (Ericson, Real-Time Collision Detection, §5.1.9).
    let d1 = p1 - p0;
    let d2 = q1 - q0;
    let r = p0 - q0;
    let (a, e, f) = (d1.dot(&d1), d2.dot(&d2), d2.dot(&r));
    let (s, t) = if a <= 1e-15 && e <= 1e-15 {
        (0.0, 0.0)
    } else if a <= 1e-15 {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e <= 1e-15 {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s = if denom > 1e-15 {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    let cp = Point3::from(p0 + d1 * s);
    let cq = Point3::from(q0 + d2 * t);
    (cp - cq).norm()
}

/// A pose from a translation and a quaternion (helper for the simulator's frames).
pub fn pose(t: Vector3<f64>, r: UnitQuaternion<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::from(t), r)
}
