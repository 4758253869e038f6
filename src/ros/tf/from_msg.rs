//! Filling a [`TfBuffer`] from ROS messages (`tf2_msgs/TFMessage` on `/tf` and
//! `/tf_static`) and converting `geometry_msgs` poses/transforms to nalgebra.

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};

use super::buffer::check_normalized;
use super::{Stamp, TfBuffer, TfInsertError};
use crate::ros::msgs::{geometry_msgs, tf2_msgs};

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
