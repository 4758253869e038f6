//! `visualization_msgs/MarkerArray` ⇄ scene obstacles: what the node reads on
//! `~obstacles` (and the `sim` node publishes for its world).
//!
//! Read: `CUBE` (scale = full extents), `SPHERE` (radius = half the largest scale:
//! an ellipsoid is covered by its bounding sphere), `CYLINDER` (radius = half the
//! larger of `scale.x`/`scale.y`, length `scale.z`, axis along the marker's `z`), with
//! `ADD`/`MODIFY`, `DELETE` (by `ns` and `id`) and `DELETEALL`. The marker's pose is
//! taken as fixed in `header.frame_id` (empty: the base frame) and looked up in tf on
//! every tick, so `frame_locked` is implied; `lifetime` 0 is forever, anything else
//! counts from reception; `header.stamp` is not used. An all-zero quaternion is the
//! identity (RViz's convention: publishers often leave it unset); any other quaternion
//! must be normalised to 1e-3, as for `/tf`. Other marker types and actions are
//! rejected with an error naming the marker.

use std::time::Duration;

use nalgebra::{IsometryMatrix3, Quaternion, Translation3, UnitQuaternion, Vector3};

use crate::model::{CollisionShape, Obstacle};
use crate::msgs::{geometry_msgs, std_msgs, visualization_msgs};
use crate::servo::Stamp;
use crate::servo::obstacles::ObstacleUpdate;

/// The scene key of a marker: `ns/id` (`id` alone for an empty `ns`).
#[must_use]
pub fn marker_key(ns: &str, id: i32) -> String {
    if ns.is_empty() {
        id.to_string()
    } else {
        format!("{ns}/{id}")
    }
}

/// The updates of one `~obstacles` message, in order, and one error per marker that
/// was rejected (naming it and why); `base_frame` stands for an empty frame id.
#[must_use]
pub fn updates_from_markers(
    msg: &visualization_msgs::MarkerArray,
    base_frame: &str,
) -> (Vec<ObstacleUpdate>, Vec<String>) {
    let mut updates = Vec::with_capacity(msg.markers.len());
    let mut errors = Vec::new();
    for m in &msg.markers {
        match update_from_marker(m, base_frame) {
            Ok(u) => updates.push(u),
            Err(e) => errors.push(format!("marker '{}': {e}", marker_key(&m.ns, m.id))),
        }
    }
    (updates, errors)
}

fn update_from_marker(
    m: &visualization_msgs::Marker,
    base_frame: &str,
) -> Result<ObstacleUpdate, String> {
    let name = marker_key(&m.ns, m.id);
    let action = u8::try_from(m.action).ok();
    if action == Some(visualization_msgs::Marker::DELETEALL) {
        return Ok(ObstacleUpdate::DeleteAll);
    }
    if action == Some(visualization_msgs::Marker::DELETE) {
        return Ok(ObstacleUpdate::Delete { name });
    }
    if action != Some(visualization_msgs::Marker::ADD) {
        return Err(format!(
            "action {} is not ADD (0), DELETE (2) or DELETEALL (3)",
            m.action
        ));
    }
    let s = &m.scale;
    let scale = [s.x, s.y, s.z];
    if !scale.iter().all(|v| v.is_finite() && *v > 0.0) {
        return Err(format!(
            "scale [{}, {}, {}] must be positive and finite",
            s.x, s.y, s.z
        ));
    }
    let shape = match u8::try_from(m.type_).ok() {
        Some(visualization_msgs::Marker::CUBE) => CollisionShape::Box { size: scale },
        Some(visualization_msgs::Marker::SPHERE) => CollisionShape::Sphere {
            radius: 0.5 * s.x.max(s.y).max(s.z),
        },
        Some(visualization_msgs::Marker::CYLINDER) => CollisionShape::Cylinder {
            radius: 0.5 * s.x.max(s.y),
            length: s.z,
        },
        _ => {
            return Err(format!(
                "type {} is not CUBE (1), SPHERE (2) or CYLINDER (3)",
                m.type_
            ));
        }
    };
    let frame_t_obstacle = pose_from_msg(&m.pose)?;
    let frame = if m.header.frame_id.trim().is_empty() {
        base_frame.to_owned()
    } else {
        m.header.frame_id.trim().to_owned()
    };
    let lifetime = Duration::new(
        u64::try_from(m.lifetime.sec.max(0)).unwrap_or(0),
        u32::try_from(m.lifetime.nsec.max(0)).unwrap_or(0),
    );
    if m.lifetime.sec < 0 || m.lifetime.nsec < 0 {
        return Err(format!(
            "lifetime {}.{:09} s is negative",
            m.lifetime.sec, m.lifetime.nsec
        ));
    }
    Ok(ObstacleUpdate::Add {
        name,
        frame,
        shape,
        frame_t_obstacle,
        lifetime: (!lifetime.is_zero()).then_some(lifetime),
    })
}

fn pose_from_msg(pose: &geometry_msgs::Pose) -> Result<IsometryMatrix3<f64>, String> {
    let p = &pose.position;
    let o = &pose.orientation;
    let t = Vector3::new(p.x, p.y, p.z);
    let q = Quaternion::new(o.w, o.x, o.y, o.z);
    if !(t.iter().all(|v| v.is_finite()) && q.coords.iter().all(|v| v.is_finite())) {
        return Err("pose contains a non-finite number".into());
    }
    let n2 = q.norm_squared();
    let rotation = if n2 == 0.0 {
        UnitQuaternion::identity()
    } else if (n2.sqrt() - 1.0).abs() <= 1e-3 {
        UnitQuaternion::new_normalize(q)
    } else {
        return Err(format!(
            "orientation quaternion has norm {:.6}, not 1",
            n2.sqrt()
        ));
    };
    Ok(IsometryMatrix3::from_parts(
        Translation3::from(t),
        rotation.to_rotation_matrix(),
    ))
}

/// The obstacles as RViz markers in `frame` (their poses are taken as given in it),
/// namespace `ns`, ids in order; a plane is drawn as a thin 4 m × 4 m slab under its
/// surface. With `lifetime` `None` the array starts with a `DELETEALL` (a complete
/// scene, as `~obstacles` expects); with `Some` each marker lasts that long instead
/// (to append to another array that is re-sent every tick).
#[must_use]
pub fn markers_from_obstacles(
    obstacles: &[Obstacle],
    frame: &str,
    ns: &str,
    stamp: Stamp,
    lifetime: Option<Duration>,
) -> visualization_msgs::MarkerArray {
    let header = std_msgs::Header {
        stamp: stamp.to_ros(),
        frame_id: frame.into(),
        ..Default::default()
    };
    let mut markers = Vec::with_capacity(obstacles.len() + 1);
    if lifetime.is_none() {
        markers.push(visualization_msgs::Marker {
            header: header.clone(),
            ns: ns.into(),
            action: i32::from(visualization_msgs::Marker::DELETEALL),
            ..Default::default()
        });
    }
    let lifetime = lifetime.map_or(rosrust::Duration::default(), |l| {
        rosrust::Duration::from_nanos(i64::try_from(l.as_nanos()).unwrap_or(i64::MAX))
    });
    for (id, o) in obstacles.iter().enumerate() {
        let (kind, scale, offset) = match *o.shape() {
            CollisionShape::Box { size } => (visualization_msgs::Marker::CUBE, size, 0.0),
            CollisionShape::Sphere { radius } => {
                (visualization_msgs::Marker::SPHERE, [2.0 * radius; 3], 0.0)
            }
            CollisionShape::Cylinder { radius, length } => (
                visualization_msgs::Marker::CYLINDER,
                [2.0 * radius, 2.0 * radius, length],
                0.0,
            ),
            CollisionShape::Plane => (visualization_msgs::Marker::CUBE, [4.0, 4.0, 0.01], -0.005),
            // `Obstacle::new` refuses meshes.
            CollisionShape::ConvexMesh(_) | CollisionShape::ExactMesh(_) => continue,
        };
        let pose = o.pose() * Translation3::new(0.0, 0.0, offset);
        let q = UnitQuaternion::from_rotation_matrix(&pose.rotation);
        let v = pose.translation.vector;
        markers.push(visualization_msgs::Marker {
            header: header.clone(),
            ns: ns.into(),
            id: i32::try_from(id).unwrap_or(i32::MAX),
            type_: i32::from(kind),
            action: i32::from(visualization_msgs::Marker::ADD),
            pose: geometry_msgs::Pose {
                position: geometry_msgs::Point {
                    x: v.x,
                    y: v.y,
                    z: v.z,
                },
                orientation: geometry_msgs::Quaternion {
                    x: q.i,
                    y: q.j,
                    z: q.k,
                    w: q.w,
                },
            },
            scale: geometry_msgs::Vector3 {
                x: scale[0],
                y: scale[1],
                z: scale[2],
            },
            color: std_msgs::ColorRGBA {
                r: 0.6,
                g: 0.45,
                b: 0.3,
                a: 0.8,
            },
            text: o.name().into(),
            lifetime,
            ..Default::default()
        });
    }
    visualization_msgs::MarkerArray { markers }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube(id: i32, frame: &str) -> visualization_msgs::Marker {
        visualization_msgs::Marker {
            header: std_msgs::Header {
                frame_id: frame.into(),
                ..Default::default()
            },
            ns: "table".into(),
            id,
            type_: i32::from(visualization_msgs::Marker::CUBE),
            action: 0,
            scale: geometry_msgs::Vector3 {
                x: 0.8,
                y: 1.2,
                z: 0.04,
            },
            ..Default::default()
        }
    }

    #[test]
    fn cube_sphere_cylinder_and_deletes_are_read() {
        let mut sphere = cube(1, "");
        sphere.type_ = 2;
        sphere.scale.x = 0.3;
        let mut cylinder = cube(2, "odom");
        cylinder.type_ = 3;
        let mut delete = cube(0, "odom");
        delete.action = 2;
        let mut all = cube(0, "");
        all.action = 3;
        let msg = visualization_msgs::MarkerArray {
            markers: vec![cube(0, "/odom"), sphere, cylinder, delete, all],
        };
        let (updates, errors) = updates_from_markers(&msg, "base_link");
        assert!(errors.is_empty(), "{errors:?}");
        match &updates[0] {
            ObstacleUpdate::Add {
                name, frame, shape, ..
            } => {
                assert_eq!(name, "table/0");
                assert_eq!(frame, "/odom");
                assert_eq!(
                    *shape,
                    CollisionShape::Box {
                        size: [0.8, 1.2, 0.04]
                    }
                );
            }
            other => panic!("{other:?}"),
        }
        match &updates[1] {
            ObstacleUpdate::Add { frame, shape, .. } => {
                assert_eq!(frame, "base_link");
                assert_eq!(*shape, CollisionShape::Sphere { radius: 0.6 });
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            updates[2],
            ObstacleUpdate::Add {
                shape: CollisionShape::Cylinder { radius, length },
                ..
            } if (radius - 0.6).abs() < 1e-12 && (length - 0.04).abs() < 1e-12
        ));
        assert_eq!(
            updates[3],
            ObstacleUpdate::Delete {
                name: "table/0".into()
            }
        );
        assert_eq!(updates[4], ObstacleUpdate::DeleteAll);
    }

    #[test]
    fn bad_markers_are_named_and_rejected() {
        let mut nan = cube(3, "odom");
        nan.pose.position.x = f64::NAN;
        let mut flat = cube(4, "odom");
        flat.scale.z = 0.0;
        let mut arrow = cube(5, "odom");
        arrow.type_ = 0;
        let mut skewed = cube(6, "odom");
        skewed.pose.orientation.w = 2.0;
        let mut action = cube(7, "odom");
        action.action = 1;
        let msg = visualization_msgs::MarkerArray {
            markers: vec![nan, flat, arrow, skewed, action],
        };
        let (updates, errors) = updates_from_markers(&msg, "base_link");
        assert!(updates.is_empty());
        assert_eq!(errors.len(), 5);
        for (e, key) in errors
            .iter()
            .zip(["table/3", "table/4", "table/5", "table/6", "table/7"])
        {
            assert!(e.contains(key), "{e}");
        }
        assert!(errors[0].contains("non-finite"));
        assert!(errors[2].contains("type 0"));
        assert!(errors[3].contains("norm"));
    }

    #[test]
    fn obstacles_round_trip_through_markers() {
        let obstacle = Obstacle::new(
            "table",
            CollisionShape::Cylinder {
                radius: 0.2,
                length: 0.5,
            },
            IsometryMatrix3::from_parts(
                Translation3::new(1.0, 0.5, 0.25),
                nalgebra::Rotation3::from_euler_angles(0.0, 0.0, 0.7),
            ),
        )
        .unwrap();
        let msg = markers_from_obstacles(
            std::slice::from_ref(&obstacle),
            "odom",
            "scene",
            Stamp::ZERO,
            None,
        );
        let (updates, errors) = updates_from_markers(&msg, "base_link");
        assert!(errors.is_empty(), "{errors:?}");
        assert_eq!(updates[0], ObstacleUpdate::DeleteAll);
        match &updates[1] {
            ObstacleUpdate::Add {
                shape,
                frame_t_obstacle,
                ..
            } => {
                assert_eq!(shape, obstacle.shape());
                assert!(
                    (frame_t_obstacle.to_homogeneous() - obstacle.pose().to_homogeneous())
                        .abs()
                        .max()
                        < 1e-12
                );
            }
            other => panic!("{other:?}"),
        }
    }
}
