//! [`JointStateCache`]: the latest position (and velocity) of every joint, merged by
//! name from partial `sensor_msgs/JointState` messages of several publishers (arm
//! driver, head, gripper, …), each joint stamped with the message it came in.
//!
//! Positions are in radians (revolute) or metres (prismatic), velocities per second.

use std::collections::HashMap;
use std::time::Duration;

use super::Stamp;

/// Why joint positions could not be taken from the cache, or a message was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum JointStateError {
    /// No message has named this joint yet.
    #[error("no joint_states received for joint '{joint}'")]
    Missing {
        /// The joint.
        joint: String,
    },
    /// The joint's newest position is older than allowed.
    #[error(
        "joint '{joint}' is stale: last position {age_secs:.3} s old (max {max_age_secs:.3} s)"
    )]
    Stale {
        /// The joint.
        joint: String,
        /// Age of its newest position (s).
        age_secs: f64,
        /// The allowed age (s).
        max_age_secs: f64,
    },
    /// The joint's newest position is NaN or infinite.
    #[error("joint '{joint}' has a non-finite position ({value})")]
    NotFinite {
        /// The joint.
        joint: String,
        /// The position as received.
        value: f64,
    },
    /// A message whose `position` / `velocity` array is neither empty nor as long as
    /// `name` (the message is ignored as a whole).
    #[error("joint_states message with {names} names has {len} entries in '{field}'")]
    LengthMismatch {
        /// `"position"` or `"velocity"`.
        field: &'static str,
        /// Length of that array.
        len: usize,
        /// Length of `name`.
        names: usize,
    },
    /// A message naming a joint twice, or with an empty name (ignored as a whole).
    #[error("joint_states message names joint '{joint}' twice or with an empty name")]
    BadName {
        /// The duplicated (or empty) name.
        joint: String,
    },
}

/// One joint's newest state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointSample {
    /// Position (rad or m), as received (may be NaN: reported by the getters).
    pub position: f64,
    /// Velocity (rad/s or m/s), if the message carried one.
    pub velocity: Option<f64>,
    /// When the position was measured (the message's `header.stamp`, or its receive
    /// time when the stamp is zero).
    pub stamp: Stamp,
}

/// The newest state of each joint, by name.
#[derive(Debug, Clone, Default)]
pub struct JointStateCache {
    joints: HashMap<String, JointSample>,
}

impl JointStateCache {
    /// An empty cache.
    #[must_use]
    pub fn new() -> JointStateCache {
        JointStateCache::default()
    }

    /// Forgets every joint (e.g. when time went backwards: the stamps are from a
    /// future that will not come).
    pub fn clear(&mut self) {
        self.joints.clear();
    }

    /// Merges one message: each named joint's position (and velocity, if the array is
    /// not empty) replaces the stored one, stamped `stamp`. Joints not named keep their
    /// state. A message with an empty `position` array carries no positions and changes
    /// nothing (e.g. effort-only).
    ///
    /// # Errors
    /// [`JointStateError::LengthMismatch`], [`JointStateError::BadName`]; the cache is
    /// then unchanged.
    pub fn update(
        &mut self,
        names: &[String],
        positions: &[f64],
        velocities: &[f64],
        stamp: Stamp,
    ) -> Result<(), JointStateError> {
        for (field, len) in [
            ("position", positions.len()),
            ("velocity", velocities.len()),
        ] {
            if len != 0 && len != names.len() {
                return Err(JointStateError::LengthMismatch {
                    field,
                    len,
                    names: names.len(),
                });
            }
        }
        for (i, name) in names.iter().enumerate() {
            if name.is_empty() || names[..i].contains(name) {
                return Err(JointStateError::BadName {
                    joint: name.clone(),
                });
            }
        }
        if positions.is_empty() {
            return Ok(());
        }
        for (i, name) in names.iter().enumerate() {
            let sample = JointSample {
                position: positions[i],
                velocity: velocities.get(i).copied(),
                stamp,
            };
            match self.joints.get_mut(name) {
                Some(stored) => *stored = sample,
                None => {
                    self.joints.insert(name.clone(), sample);
                }
            }
        }
        Ok(())
    }

    /// The newest state of `joint`, if any.
    #[must_use]
    pub fn get(&self, joint: &str) -> Option<&JointSample> {
        self.joints.get(joint)
    }

    /// Number of joints seen.
    #[must_use]
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// Whether no joint has been seen.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// The positions of `joint_names`, in that order (e.g. `Chain::joint_names()`),
    /// each at most `max_age` old at `now`. A stamp later than `now` (clock skew between
    /// machines) counts as age 0.
    ///
    /// # Errors
    /// The first joint (in `joint_names` order) that is missing, stale or not finite.
    pub fn positions_for<S: AsRef<str>>(
        &self,
        joint_names: &[S],
        now: Stamp,
        max_age: Duration,
    ) -> Result<Vec<f64>, JointStateError> {
        let mut positions = vec![0.0; joint_names.len()];
        self.positions_into(joint_names, now, max_age, &mut positions)?;
        Ok(positions)
    }

    /// As [`Self::positions_for`], writing into `positions` (no allocation on success;
    /// `positions` must be as long as `joint_names`, else only the common prefix is
    /// written and checked).
    ///
    /// # Errors
    /// As [`Self::positions_for`]; `positions` is then partly written.
    pub fn positions_into<S: AsRef<str>>(
        &self,
        joint_names: &[S],
        now: Stamp,
        max_age: Duration,
        positions: &mut [f64],
    ) -> Result<(), JointStateError> {
        for (name, out) in joint_names.iter().zip(positions.iter_mut()) {
            let name = name.as_ref();
            let sample = self
                .joints
                .get(name)
                .ok_or_else(|| JointStateError::Missing {
                    joint: name.to_owned(),
                })?;
            let age = now.checked_since(sample.stamp).unwrap_or(Duration::ZERO);
            if age > max_age {
                return Err(JointStateError::Stale {
                    joint: name.to_owned(),
                    age_secs: age.as_secs_f64(),
                    max_age_secs: max_age.as_secs_f64(),
                });
            }
            if !sample.position.is_finite() {
                return Err(JointStateError::NotFinite {
                    joint: name.to_owned(),
                    value: sample.position,
                });
            }
            *out = sample.position;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(list: &[&str]) -> Vec<String> {
        list.iter().map(|s| (*s).to_owned()).collect()
    }

    fn at(secs: f64) -> Stamp {
        Stamp::from_secs_f64(secs).unwrap()
    }

    const MAX_AGE: Duration = Duration::from_millis(500);

    #[test]
    fn partial_messages_from_several_publishers_merge_by_name() {
        let mut cache = JointStateCache::new();
        cache
            .update(&names(&["joint2", "joint0"]), &[0.2, 0.0], &[], at(10.0))
            .unwrap();
        cache
            .update(
                &names(&["head_pan", "joint1"]),
                &[0.5, 0.1],
                &[1.0, 2.0],
                at(10.1),
            )
            .unwrap();
        // Newer value for one joint only.
        cache
            .update(&names(&["joint0"]), &[0.05], &[], at(10.2))
            .unwrap();
        let q = cache
            .positions_for(&["joint0", "joint1", "joint2"], at(10.3), MAX_AGE)
            .unwrap();
        assert_eq!(q, vec![0.05, 0.1, 0.2]);
        assert_eq!(cache.get("joint1").unwrap().velocity, Some(2.0));
        assert_eq!(cache.get("joint0").unwrap().velocity, None);
        assert_eq!(cache.get("joint0").unwrap().stamp, at(10.2));
        assert_eq!(cache.len(), 4);
    }

    #[test]
    fn missing_stale_and_nan_joints_are_named() {
        let mut cache = JointStateCache::new();
        cache
            .update(&names(&["a", "b"]), &[1.0, f64::NAN], &[], at(10.0))
            .unwrap();
        cache.update(&names(&["c"]), &[3.0], &[], at(12.0)).unwrap();
        let missing = cache
            .positions_for(&["c", "x"], at(12.0), MAX_AGE)
            .unwrap_err();
        assert_eq!(missing, JointStateError::Missing { joint: "x".into() });
        assert!(missing.to_string().contains("'x'"));
        let stale = cache
            .positions_for(&["c", "a"], at(12.0), MAX_AGE)
            .unwrap_err();
        assert!(
            matches!(&stale, JointStateError::Stale { joint, age_secs, .. }
            if joint == "a" && (*age_secs - 2.0).abs() < 1e-9),
            "{stale}"
        );
        assert!(stale.to_string().contains("2.000 s old"), "{stale}");
        let nan = cache.positions_for(&["b"], at(10.0), MAX_AGE).unwrap_err();
        assert!(matches!(nan, JointStateError::NotFinite { ref joint, .. } if joint == "b"));
        // A NaN in a joint the chain does not use does not matter.
        assert_eq!(
            cache.positions_for(&["a"], at(10.4), MAX_AGE).unwrap(),
            vec![1.0]
        );
    }

    #[test]
    fn stamps_ahead_of_now_count_as_fresh() {
        let mut cache = JointStateCache::new();
        cache
            .update(&names(&["a"]), &[1.0], &[], at(10.05))
            .unwrap();
        assert_eq!(
            cache.positions_for(&["a"], at(10.0), MAX_AGE).unwrap(),
            vec![1.0]
        );
    }

    #[test]
    fn malformed_messages_are_rejected_whole() {
        let mut cache = JointStateCache::new();
        let error = cache
            .update(&names(&["a", "b"]), &[1.0], &[], at(1.0))
            .unwrap_err();
        assert!(error.to_string().contains("'position'"), "{error}");
        let error = cache
            .update(&names(&["a", "b"]), &[1.0, 2.0], &[0.0], at(1.0))
            .unwrap_err();
        assert!(matches!(
            error,
            JointStateError::LengthMismatch {
                field: "velocity",
                ..
            }
        ));
        let error = cache
            .update(&names(&["a", "a"]), &[1.0, 2.0], &[], at(1.0))
            .unwrap_err();
        assert_eq!(error, JointStateError::BadName { joint: "a".into() });
        assert!(cache.is_empty());
        // Effort-only: no positions, nothing stored, no error.
        cache.update(&names(&["a"]), &[], &[], at(1.0)).unwrap();
        assert!(cache.is_empty());
    }
}
