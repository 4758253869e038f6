//! The head camera: its pose from the URDF (its head joints, named, aimed at the goal
//! within their limits; the other joints on its chain where the robot has them), the
//! field-of-view test and the occlusion tests of the line of sight (arm capsules, the
//! robot's collision shapes).

use nalgebra::{Isometry3, IsometryMatrix3, Point3, Translation3, UnitQuaternion, Vector3};

use super::error::SimError;
use crate::kinematics::{
    ChainWorkspace, compute_forward_kinematics, compute_joint_frames, to_isometry,
};
use crate::model::{Chain, CollisionShape, PositionLimits};
use crate::servo::gaze::{Gaze, MAX_HEAD_JOINTS};

/// The head camera on its chain from the base (`base → optical frame`, REP 103 optical
/// axes: z forward), placed from the whole tree: the head joints named at construction
/// are aimed (or commanded); every other movable joint on the way (a torso lift, in the
/// controlled chain or not) is where the robot has it ([`Self::set_joint_position`]).
/// Without head joints the camera is fixed to its chain.
#[derive(Debug, Clone)]
pub struct Camera {
    chain: Chain,
    ws: ChainWorkspace,
    /// Chain index of each head joint, in the order named.
    head: Vec<usize>,
    /// The first head joint's limits (rad), narrowed by [`Self::with_pan_limits`].
    pan_limits: Option<PositionLimits>,
    /// The other head joints' limits.
    limits: Vec<PositionLimits>,
    /// Every chain joint's position (rad or m).
    q: Vec<f64>,
    /// Aims heads the closed form does not cover (two or more joints, or a single one
    /// whose axis is not its frame's z).
    aimer: Option<Gaze>,
}

impl Camera {
    /// The camera at the tip of `chain` whose `head_joints` (movable joints of `chain`,
    /// the first the pan joint) aim it; none: a fixed camera.
    ///
    /// # Errors
    /// [`SimError::HeadJoint`] for a name that is not a movable joint of `chain`, or
    /// more than [`MAX_HEAD_JOINTS`].
    pub fn new(chain: Chain, head_joints: &[String]) -> Result<Self, SimError> {
        let not_on_chain = |joint: &str| SimError::HeadJoint {
            joint: joint.to_owned(),
            camera: chain.tip().to_owned(),
            found: chain.joint_names().collect::<Vec<_>>().join(", "),
        };
        if head_joints.len() > MAX_HEAD_JOINTS {
            return Err(not_on_chain(&head_joints[MAX_HEAD_JOINTS]));
        }
        let head = head_joints
            .iter()
            .map(|j| chain.joint_index(j).ok_or_else(|| not_on_chain(j)))
            .collect::<Result<Vec<_>, _>>()?;
        let limit = |i: usize| {
            chain.joints()[i]
                .position_limits()
                .unwrap_or(PositionLimits {
                    lower: -std::f64::consts::PI,
                    upper: std::f64::consts::PI,
                })
        };
        let closed_form = head.len() == 1 && {
            let a = chain.joints()[head[0]].axis();
            a.x == 0.0 && a.y == 0.0
        };
        let aimer = if head.is_empty() || closed_form {
            None
        } else {
            Some(
                Gaze::from_chain(chain.clone(), head_joints)
                    .map_err(|_| not_on_chain(&head_joints[0]))?,
            )
        };
        Ok(Self {
            ws: ChainWorkspace::new(&chain),
            q: vec![0.0; chain.dof()],
            pan_limits: head.first().map(|&i| limit(i)),
            limits: head.iter().map(|&i| limit(i)).collect(),
            head,
            aimer,
            chain,
        })
    }

    /// The camera with its pan joint (the first head joint) limited to `[lower, upper]`
    /// (rad) instead of the URDF's limits (the URDF's still bound them: the narrower of
    /// the two holds).
    #[must_use]
    pub fn with_pan_limits(mut self, [lower, upper]: [f64; 2]) -> Self {
        if let Some(l) = self.pan_limits.as_mut() {
            l.lower = l.lower.max(lower);
            l.upper = l.upper.min(upper).max(l.lower);
        }
        self
    }

    /// The pan joint's limits (rad), `None` without head joints.
    pub fn pan_limits(&self) -> Option<PositionLimits> {
        self.pan_limits
    }

    /// The chain `base → camera`.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The head joints' names and positions (rad or m), in the order named.
    pub fn head_joint_states(&self) -> impl Iterator<Item = (&str, f64)> + '_ {
        self.head
            .iter()
            .map(|&i| (self.chain.joints()[i].name(), self.q[i]))
    }

    /// Sets a movable joint of the chain that is not a head joint (e.g. a torso lift) to
    /// where the robot has it (rad or m); `false` (nothing changed) for a head joint, a
    /// joint not on the chain or a non-finite value.
    pub fn set_joint_position(&mut self, joint: &str, q: f64) -> bool {
        match self.chain.joint_index(joint) {
            Some(i) if !self.head.contains(&i) && q.is_finite() => {
                self.q[i] = q;
                true
            }
            _ => false,
        }
    }

    /// Turns the head joints toward `target` (base frame), within their limits: a single
    /// joint turning about its frame's z by the target's bearing in that frame, more
    /// joints by minimising the pointing error ([`Gaze`]'s aim).
    pub fn aim_at(&mut self, target: &Vector3<f64>) {
        let Some(&pan) = self.head.first() else {
            return;
        };
        if let Some(aimer) = self.aimer.as_mut() {
            let (chain, q) = (&self.chain, &self.q);
            let aim = aimer.aim(target, |name| chain.joint_index(name).map(|i| q[i]));
            for (k, (&i, &a)) in self.head.iter().zip(aim).enumerate() {
                let l = if k == 0 {
                    self.pan_limits
                } else {
                    Some(self.limits[k])
                };
                self.q[i] = l.map_or(a, |l| l.clamp(a));
            }
            return;
        }
        let Some(l) = self.pan_limits else { return };
        // The joint's frame with the joints before it where they are.
        let origin = if pan == 0 {
            *self.chain.joints()[0].placement()
        } else {
            match compute_joint_frames(&self.chain, &mut self.ws, &self.q) {
                Ok((_, frames)) => frames[pan],
                Err(_) => return,
            }
        };
        let d = origin.rotation.inverse() * (target - origin.translation.vector);
        let sign = self.chain.joints()[pan].axis().z.signum();
        if d.x.hypot(d.y) > 1e-6 {
            self.q[pan] = l.clamp(sign * d.y.atan2(d.x));
        }
    }

    /// Sets the head joints to `command` (rad or m, the order named; the node's gaze),
    /// each within its limits: a head position controller following a command. Extra
    /// values and non-finite ones are ignored.
    pub fn set_head(&mut self, command: &[f64]) {
        for (k, (&i, &c)) in self.head.iter().zip(command).enumerate() {
            let l = if k == 0 {
                self.pan_limits
            } else {
                Some(self.limits[k])
            };
            if c.is_finite() {
                self.q[i] = l.map_or(c, |l| l.clamp(c));
            }
        }
    }

    /// Sets the pan joint (the first head joint) to `pan` (rad), within its limits. A
    /// non-finite `pan` is ignored.
    pub fn set_pan(&mut self, pan: f64) {
        self.set_head(&[pan]);
    }

    /// The pan angle (rad), 0 without head joints.
    pub fn pan(&self) -> f64 {
        self.head.first().map_or(0.0, |&i| self.q[i])
    }

    /// `base_T_camera` at the current joint positions.
    pub fn base_t_camera(&mut self) -> Isometry3<f64> {
        match compute_forward_kinematics(&self.chain, &mut self.ws, &self.q) {
            Ok(p) => to_isometry(p),
            Err(_) => Isometry3::identity(),
        }
    }
}

/// Where a camera's chain joints other than its head joints come from: the robot's
/// chain (`q`) or its passive joints (a torso lift outside the chain), by name.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CameraJoints {
    /// `(joint, chain index, passive index)`.
    joints: Vec<(String, Option<usize>, Option<usize>)>,
}

impl CameraJoints {
    /// The non-head joints of `camera`'s chain, found in `chain` (the robot's) or among
    /// `passive` (the names of its joints outside the chain); a joint in neither is at 0.
    #[must_use]
    pub fn new(camera: &Camera, chain: &Chain, passive: &[String]) -> Self {
        let joints = camera
            .chain()
            .joints()
            .iter()
            .enumerate()
            .filter(|(i, _)| !camera.head.contains(i))
            .map(|(_, j)| {
                let name = j.name();
                (
                    name.to_owned(),
                    chain.joint_index(name),
                    passive.iter().position(|p| p == name),
                )
            })
            .collect();
        Self { joints }
    }

    /// Sets each of them on `camera` from the robot's chain positions `q` and passive
    /// positions `passive` (rad or m).
    pub fn apply(&self, camera: &mut Camera, q: &[f64], passive: &[f64]) {
        for (name, in_chain, in_passive) in &self.joints {
            let value = match (in_chain, in_passive) {
                (Some(k), _) => q.get(*k).copied(),
                (None, Some(i)) => passive.get(*i).copied(),
                (None, None) => None,
            };
            camera.set_joint_position(name, value.unwrap_or(0.0));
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
/// its nearest approach to the axis); a plane is the half-space `z ≤ 0` of its frame;
/// meshes by parry's ray casts (a hull as a solid, an exact mesh's triangles or, when it
/// is closed, its inside).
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
        CollisionShape::ConvexMesh(ref m) => ray_hits(m.parry(), &a, &d),
        CollisionShape::ExactMesh(ref m) => {
            ray_hits(m.parry(), &a, &d) || {
                // A segment wholly inside a closed mesh crosses no triangle.
                m.contains_local_point(&Point3::from(a))
            }
        }
    }
}

/// Whether the segment `a + t·d`, `t ∈ [0, 1]` (the shape's frame) meets the solid `shape`.
fn ray_hits(shape: &dyn parry3d_f64::query::RayCast, a: &Vector3<f64>, d: &Vector3<f64>) -> bool {
    use parry3d_f64::math::Vector;
    let ray = parry3d_f64::query::Ray::new(Vector::new(a.x, a.y, a.z), Vector::new(d.x, d.y, d.z));
    shape.intersects_local_ray(&ray, 1.0)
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
