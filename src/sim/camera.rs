//! The head camera: its pose from the URDF (with a pan joint aimed at the goal,
//! within its limits), the field-of-view test and the occlusion tests of the line of
//! sight (arm capsules, the robot's collision primitives).

use nalgebra::{Isometry3, IsometryMatrix3, Point3, Translation3, UnitQuaternion, Vector3};

use crate::kinematics::{ChainWorkspace, compute_forward_kinematics, to_isometry};
use crate::model::{Chain, CollisionShape, PositionLimits};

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

    /// The camera with its pan joint limited to `[lower, upper]` (rad) instead of the
    /// URDF's limits (the URDF's still bound them: the narrower of the two holds).
    #[must_use]
    pub fn with_pan_limits(mut self, [lower, upper]: [f64; 2]) -> Self {
        if let Some(l) = self.pan_limits.as_mut() {
            l.lower = l.lower.max(lower);
            l.upper = l.upper.min(upper).max(l.lower);
        }
        self
    }

    /// The pan joint's limits (rad), `None` without a pan joint.
    pub fn pan_limits(&self) -> Option<PositionLimits> {
        self.pan_limits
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

    /// Sets the pan joint (if any) to `pan` (rad), within its limits: a head position
    /// controller following a command. A non-finite `pan` is ignored.
    pub fn set_pan(&mut self, pan: f64) {
        if let (Some(l), true) = (self.pan_limits, pan.is_finite()) {
            self.q[0] = l.clamp(pan);
        }
    }

    /// The pan angle (rad), 0 without a pan joint.
    pub fn pan(&self) -> f64 {
        self.q.first().copied().unwrap_or(0.0)
    }

    /// `base_T_camera` at the current pan.
    pub fn base_t_camera(&mut self) -> Isometry3<f64> {
        match compute_forward_kinematics(&self.chain, &mut self.ws, &self.q) {
            Ok(p) => to_isometry(p),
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

/// Whether the segment from `p0` to `p1` (base frame) meets the solid `shape` placed
/// at `base_t_shape` (its own frame as in [`CollisionShape`]): exact for boxes
/// (slab test), spheres and cylinders (the segment clipped to the cylinder's slab, then
/// its nearest approach to the axis); a plane is the half-space `z ≤ 0` of its frame.
pub fn segment_hits_shape(
    p0: &Vector3<f64>,
    p1: &Vector3<f64>,
    shape: &CollisionShape,
    base_t_shape: &IsometryMatrix3<f64>,
) -> bool {
    let a = base_t_shape
        .inverse_transform_point(&Point3::from(*p0))
        .coords;
    let b = base_t_shape
        .inverse_transform_point(&Point3::from(*p1))
        .coords;
    let d = b - a;
    match *shape {
        CollisionShape::Box { size } => {
            let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
            for k in 0..3 {
                let h = 0.5 * size[k];
                if d[k].abs() < 1e-15 {
                    if a[k].abs() > h {
                        return false;
                    }
                    continue;
                }
                let (u, v) = ((-h - a[k]) / d[k], (h - a[k]) / d[k]);
                t0 = t0.max(u.min(v));
                t1 = t1.min(u.max(v));
                if t0 > t1 {
                    return false;
                }
            }
            true
        }
        CollisionShape::Sphere { radius } => {
            let t = if d.norm_squared() > 1e-30 {
                (-a.dot(&d) / d.norm_squared()).clamp(0.0, 1.0)
            } else {
                0.0
            };
            (a + d * t).norm() <= radius
        }
        CollisionShape::Cylinder { radius, length } => {
            let h = 0.5 * length;
            let (t0, t1) = if d.z.abs() < 1e-15 {
                if a.z.abs() > h {
                    return false;
                }
                (0.0, 1.0)
            } else {
                let (u, v) = ((-h - a.z) / d.z, (h - a.z) / d.z);
                (u.min(v).max(0.0), u.max(v).min(1.0))
            };
            if t0 > t1 {
                return false;
            }
            let dd = d.x * d.x + d.y * d.y;
            let t = if dd > 1e-30 {
                (-(a.x * d.x + a.y * d.y) / dd).clamp(t0, t1)
            } else {
                t0
            };
            (a.x + t * d.x).hypot(a.y + t * d.y) <= radius
        }
        CollisionShape::Plane => a.z.min(b.z) <= 0.0,
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_meet_boxes_spheres_and_cylinders_exactly() {
        let at = |x, y, z| IsometryMatrix3::translation(x, y, z);
        let (a, b) = (Vector3::new(-1.0, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0));
        let cube = CollisionShape::Box {
            size: [0.2, 0.2, 0.2],
        };
        assert!(segment_hits_shape(&a, &b, &cube, &at(0.0, 0.09, 0.0)));
        assert!(!segment_hits_shape(&a, &b, &cube, &at(0.0, 0.11, 0.0)));
        // Turned 45° about x, the box's edge reaches 0.1·√2 from its centre.
        let turned = IsometryMatrix3::from_parts(
            nalgebra::Translation3::new(0.0, 0.13, 0.0),
            nalgebra::Rotation3::from_euler_angles(std::f64::consts::FRAC_PI_4, 0.0, 0.0),
        );
        assert!(segment_hits_shape(&a, &b, &cube, &turned));
        // Beyond the segment's end.
        assert!(!segment_hits_shape(&a, &b, &cube, &at(1.2, 0.0, 0.0)));
        let ball = CollisionShape::Sphere { radius: 0.1 };
        assert!(segment_hits_shape(&a, &b, &ball, &at(0.3, 0.0, 0.099)));
        assert!(!segment_hits_shape(&a, &b, &ball, &at(0.3, 0.0, 0.101)));
        // A cylinder along z: beside its side, over its cap, through it.
        let can = CollisionShape::Cylinder {
            radius: 0.1,
            length: 0.4,
        };
        assert!(segment_hits_shape(&a, &b, &can, &at(0.0, 0.099, 0.0)));
        assert!(!segment_hits_shape(&a, &b, &can, &at(0.0, 0.101, 0.0)));
        assert!(!segment_hits_shape(&a, &b, &can, &at(0.0, 0.0, 0.201)));
        assert!(segment_hits_shape(&a, &b, &can, &at(0.0, 0.0, 0.199)));
        let down = (
            Vector3::new(0.05, 0.05, 1.0),
            Vector3::new(0.05, 0.05, -1.0),
        );
        assert!(segment_hits_shape(
            &down.0,
            &down.1,
            &can,
            &at(0.0, 0.0, 0.0)
        ));
        assert!(!segment_hits_shape(
            &down.0,
            &down.1,
            &can,
            &at(0.2, 0.0, 0.0)
        ));
    }
}
