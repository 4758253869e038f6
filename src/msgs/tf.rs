//! Filling a [`TfBuffer`] from ROS messages (`tf2_msgs/TFMessage` on `/tf` and
//! `/tf_static`) and converting `geometry_msgs` poses/transforms to nalgebra.

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};

use crate::msgs::{geometry_msgs, tf2_msgs};
use crate::servo::Stamp;
use crate::servo::tf::{TfBuffer, TfInsertError, check_normalized};

/// `geometry_msgs/Transform` → `Isometry3`, rejecting NaN and a quaternion that is not
/// normalised (tf2's test); `parent`/`child` only name the transform in the error.
///
/// # Errors
/// [`TfInsertError::NonFinite`], [`TfInsertError::DenormalizedQuaternion`].
pub fn isometry_from_transform_msg(
    transform: &geometry_msgs::Transform,
    parent: &str,
    child: &str,
) -> Result<Isometry3<f64>, TfInsertError> {
    let t = &transform.translation;
    let r = &transform.rotation;
    isometry_from_parts(
        Vector3::new(t.x, t.y, t.z),
        Quaternion::new(r.w, r.x, r.y, r.z),
        parent,
        child,
    )
}

/// `geometry_msgs/Pose` → `Isometry3` (the pose of the described frame in the header's
/// frame), with the same checks as [`isometry_from_transform_msg`].
///
/// # Errors
/// [`TfInsertError::NonFinite`], [`TfInsertError::DenormalizedQuaternion`].
pub fn isometry_from_pose_msg(
    pose: &geometry_msgs::Pose,
    frame: &str,
    what: &str,
) -> Result<Isometry3<f64>, TfInsertError> {
    let p = &pose.position;
    let r = &pose.orientation;
    isometry_from_parts(
        Vector3::new(p.x, p.y, p.z),
        Quaternion::new(r.w, r.x, r.y, r.z),
        frame,
        what,
    )
}

fn isometry_from_parts(
    translation: Vector3<f64>,
    rotation: Quaternion<f64>,
    parent: &str,
    child: &str,
) -> Result<Isometry3<f64>, TfInsertError> {
    if !(translation.iter().all(|v| v.is_finite()) && rotation.coords.iter().all(|v| v.is_finite()))
    {
        return Err(TfInsertError::NonFinite {
            parent: parent.to_owned(),
            child: child.to_owned(),
        });
    }
    check_normalized(parent, child, rotation.norm_squared())?;
    Ok(Isometry3::from_parts(
        Translation3::from(translation),
        UnitQuaternion::new_normalize(rotation),
    ))
}

/// `Isometry3` → `geometry_msgs/Transform`.
#[must_use]
pub fn transform_msg_from_isometry(isometry: &Isometry3<f64>) -> geometry_msgs::Transform {
    let t = &isometry.translation.vector;
    let q = isometry.rotation.quaternion();
    geometry_msgs::Transform {
        translation: geometry_msgs::Vector3 {
            x: t.x,
            y: t.y,
            z: t.z,
        },
        rotation: geometry_msgs::Quaternion {
            x: q.i,
            y: q.j,
            z: q.k,
            w: q.w,
        },
    }
}

impl TfBuffer {
    /// Stores one `geometry_msgs/TransformStamped` (`header.frame_id` = parent,
    /// `child_frame_id` = child), as static or dynamic.
    ///
    /// # Errors
    /// As [`TfBuffer::insert_dynamic`].
    pub fn insert_transform_msg(
        &mut self,
        transform: &geometry_msgs::TransformStamped,
        is_static: bool,
    ) -> Result<(), TfInsertError> {
        let parent = &transform.header.frame_id;
        let child = &transform.child_frame_id;
        let parent_t_child = isometry_from_transform_msg(&transform.transform, parent, child)?;
        if is_static {
            self.insert_static(parent, child, &parent_t_child)
        } else {
            let stamp = Stamp::from_ros(transform.header.stamp);
            self.insert_dynamic(parent, child, stamp, &parent_t_child)
        }
    }

    /// Stores every transform of a `tf2_msgs/TFMessage` (from `/tf`, or from
    /// `/tf_static` with `is_static`); each is independent, as in tf2. Returns the
    /// errors of those that were rejected (for the caller to log), in message order.
    pub fn insert_tf_message(
        &mut self,
        message: &tf2_msgs::TFMessage,
        is_static: bool,
    ) -> Vec<TfInsertError> {
        message
            .transforms
            .iter()
            .filter_map(|t| self.insert_transform_msg(t, is_static).err())
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msgs::std_msgs;

    fn stamped(
        parent: &str,
        child: &str,
        secs: u32,
        x: f64,
        w: f64,
    ) -> geometry_msgs::TransformStamped {
        geometry_msgs::TransformStamped {
            header: std_msgs::Header {
                stamp: rosrust::Time { sec: secs, nsec: 0 },
                frame_id: parent.into(),
                ..Default::default()
            },
            child_frame_id: child.into(),
            transform: geometry_msgs::Transform {
                translation: geometry_msgs::Vector3 { x, y: 0.0, z: 0.0 },
                rotation: geometry_msgs::Quaternion {
                    x: 0.0,
                    y: 0.0,
                    z: 0.0,
                    w,
                },
            },
        }
    }

    #[test]
    fn tf_messages_fill_the_buffer_and_report_bad_transforms() {
        let mut tf = TfBuffer::default();
        let message = tf2_msgs::TFMessage {
            transforms: vec![
                stamped("odom", "base_link", 1, 1.0, 1.0),
                stamped("odom", "broken", 1, f64::NAN, 1.0),
                stamped("odom", "squashed", 1, 0.0, 0.5),
                stamped("odom", "base_link", 2, 2.0, 1.0),
            ],
        };
        let errors = tf.insert_tf_message(&message, false);
        assert_eq!(errors.len(), 2, "{errors:?}");
        assert!(
            matches!(errors[0], TfInsertError::NonFinite { ref child, .. } if child == "broken")
        );
        assert!(
            matches!(errors[1], TfInsertError::DenormalizedQuaternion { norm, .. } if norm == 0.5)
        );
        let mid = tf
            .lookup("odom", "base_link", Stamp::from_nanos(1_500_000_000))
            .unwrap();
        assert!((mid.translation.x - 1.5).abs() < 1e-12);
        assert!(!tf.has_frame("broken"));
        // Static: the stamp does not matter.
        let statics = tf2_msgs::TFMessage {
            transforms: vec![stamped("base_link", "camera", 0, 0.3, 1.0)],
        };
        assert!(tf.insert_tf_message(&statics, true).is_empty());
        let far = tf
            .lookup("base_link", "camera", Stamp::from_nanos(99_000_000_000))
            .unwrap();
        assert!((far.translation.x - 0.3).abs() < 1e-12);
    }

    #[test]
    fn isometries_round_trip_through_transform_msgs() {
        let iso = Isometry3::new(Vector3::new(0.1, -0.2, 0.3), Vector3::new(0.4, 0.5, -0.6));
        let msg = transform_msg_from_isometry(&iso);
        let back = isometry_from_transform_msg(&msg, "a", "b").unwrap();
        assert!((back.translation.vector - iso.translation.vector).norm() < 1e-15);
        assert!(back.rotation.angle_to(&iso.rotation) < 1e-12);
        let pose = geometry_msgs::Pose {
            position: geometry_msgs::Point {
                x: 1.0,
                y: 2.0,
                z: 3.0,
            },
            orientation: geometry_msgs::Quaternion {
                x: 0.0,
                y: 0.0,
                z: 0.0,
                w: 0.0,
            },
        };
        let error = isometry_from_pose_msg(&pose, "camera", "goal").unwrap_err();
        assert!(error.to_string().contains("camera -> goal"), "{error}");
    }
}
