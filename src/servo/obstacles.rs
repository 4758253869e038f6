//! [`SceneObstacles`]: the node's scene — obstacles from the `static_obstacles`
//! parameter and from the `~obstacles` topic, each fixed in a tf frame of its own —
//! placed in the robot's base frame once per tick by a tf lookup, so a world-fixed
//! table moves in the base frame as the base drives (and the base's velocity enters
//! the damper rows through the whole-body Jacobians).
//!
//! Middleware-free: the ROS adapter turns `visualization_msgs/MarkerArray` messages
//! into [`ObstacleUpdate`]s (`ros::node::obstacle_markers`).

use std::time::Duration;

use nalgebra::{Isometry3, IsometryMatrix3};

use crate::model::{CollisionShape, ModelError, Obstacle, ObstacleSpec};
use crate::servo::Stamp;
use crate::servo::tf::TfBuffer;

/// Where an obstacle came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObstacleSource {
    /// The `static_obstacles` parameter: kept for the node's lifetime.
    Parameter,
    /// The `~obstacles` topic: until deleted or its lifetime ends.
    Topic,
}

/// One change to the scene, from one marker of an `~obstacles` message.
#[derive(Debug, Clone, PartialEq)]
pub enum ObstacleUpdate {
    /// Adds the obstacle `name`, or replaces the one of that name (`ADD`/`MODIFY`).
    Add {
        /// Unique key (`ns/id` for markers).
        name: String,
        /// The tf frame `frame_t_obstacle` is given in.
        frame: String,
        /// The primitive (validated).
        shape: CollisionShape,
        /// The obstacle's pose in `frame` (m).
        frame_t_obstacle: IsometryMatrix3<f64>,
        /// How long it lasts after it was received; `None` = until deleted.
        lifetime: Option<Duration>,
    },
    /// Deletes the topic obstacle `name` (`DELETE`); unknown names are ignored.
    Delete {
        /// Key as in [`ObstacleUpdate::Add`].
        name: String,
    },
    /// Deletes every topic obstacle (`DELETEALL`); the parameter's stay.
    DeleteAll,
}

#[derive(Debug, Clone)]
struct Entry {
    name: String,
    source: ObstacleSource,
    frame: String,
    shape: CollisionShape,
    frame_t_obstacle: IsometryMatrix3<f64>,
    expires: Option<Stamp>,
}

/// Why the scene could not be placed in the base frame this tick.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("obstacle '{name}' in frame '{frame}': {reason}")]
pub struct ObstaclePlacementError {
    /// The obstacle.
    pub name: String,
    /// Its tf frame.
    pub frame: String,
    /// The tf error or the stale transform's age.
    pub reason: String,
}

/// The scene obstacles with their frames; see the module docs.
#[derive(Debug, Clone)]
pub struct SceneObstacles {
    entries: Vec<Entry>,
    /// Incremented on every change of the set (not of poses): the controller's
    /// obstacle list is rebuilt only then.
    generation: u64,
    /// Largest age (s) of the newest transform between an obstacle's frame and the
    /// base frame before the obstacle counts as unplaceable.
    max_tf_age: Duration,
}

impl SceneObstacles {
    /// The parameter's obstacles (validated: errors name the obstacle and the
    /// field); `max_tf_age` as in the `obstacle_tf_timeout` parameter.
    ///
    /// # Errors
    /// A [`ModelError`] naming the obstacle (empty name or frame, bad size, non-finite
    /// pose) or a duplicated name.
    pub fn new(specs: &[ObstacleSpec], max_tf_age: Duration) -> Result<Self, ModelError> {
        let mut entries: Vec<Entry> = Vec::with_capacity(specs.len());
        for spec in specs {
            let (shape, frame_t_obstacle) = spec.resolve()?;
            if entries.iter().any(|e| e.name == spec.name) {
                return Err(ModelError::InvalidShape {
                    owner: format!("obstacle '{}'", spec.name),
                    field: "name",
                    reason: "is used twice in static_obstacles".into(),
                });
            }
            entries.push(Entry {
                name: spec.name.clone(),
                source: ObstacleSource::Parameter,
                frame: spec.frame.trim_start_matches('/').to_owned(),
                shape,
                frame_t_obstacle,
                expires: None,
            });
        }
        Ok(Self {
            entries,
            generation: 1,
            max_tf_age,
        })
    }

    /// Whether the scene is empty.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Number of obstacles (parameter and topic).
    #[must_use]
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Number of obstacles from the topic.
    #[must_use]
    pub fn topic_count(&self) -> usize {
        self.entries
            .iter()
            .filter(|e| e.source == ObstacleSource::Topic)
            .count()
    }

    /// Changes with every added, replaced or removed obstacle.
    #[must_use]
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// The obstacles' names, frames and sources (scene order).
    pub fn iter(&self) -> impl Iterator<Item = (&str, &str, ObstacleSource)> {
        self.entries
            .iter()
            .map(|e| (e.name.as_str(), e.frame.as_str(), e.source))
    }

    /// Applies one update received at `now`. A topic update never replaces or deletes
    /// a parameter obstacle of the same name: it is refused (`Err` names it).
    ///
    /// # Errors
    /// The name of a parameter obstacle the update tried to change.
    pub fn apply(&mut self, update: ObstacleUpdate, now: Stamp) -> Result<(), String> {
        match update {
            ObstacleUpdate::Add {
                name,
                frame,
                shape,
                frame_t_obstacle,
                lifetime,
            } => {
                let entry = Entry {
                    expires: lifetime.map(|l| now.saturating_add(l)),
                    frame: frame.trim_start_matches('/').to_owned(),
                    name,
                    source: ObstacleSource::Topic,
                    shape,
                    frame_t_obstacle,
                };
                match self.entries.iter_mut().find(|e| e.name == entry.name) {
                    Some(e) if e.source == ObstacleSource::Parameter => {
                        return Err(format!(
                            "'{}' is a static_obstacles name: the marker is ignored",
                            entry.name
                        ));
                    }
                    Some(e) => {
                        let same_set = e.shape == entry.shape && e.frame == entry.frame;
                        *e = entry;
                        if !same_set {
                            self.generation += 1;
                        }
                        // A moved obstacle keeps the controller's list: only its pose
                        // changes, placed each tick.
                    }
                    None => {
                        self.entries.push(entry);
                        self.generation += 1;
                    }
                }
            }
            ObstacleUpdate::Delete { name } => {
                let before = self.entries.len();
                self.entries
                    .retain(|e| e.source == ObstacleSource::Parameter || e.name != name);
                if self.entries.len() != before {
                    self.generation += 1;
                }
            }
            ObstacleUpdate::DeleteAll => {
                let before = self.entries.len();
                self.entries
                    .retain(|e| e.source == ObstacleSource::Parameter);
                if self.entries.len() != before {
                    self.generation += 1;
                }
            }
        }
        Ok(())
    }

    /// Removes the topic obstacles whose lifetime ended by `now`.
    pub fn expire(&mut self, now: Stamp) {
        let before = self.entries.len();
        self.entries
            .retain(|e| e.expires.is_none_or(|end| end > now));
        if self.entries.len() != before {
            self.generation += 1;
        }
    }

    /// Places every obstacle in `base_frame` at the latest transform in `tf`, into
    /// `out` (same order; `out` is rebuilt only when [`Self::generation`] differs from
    /// `*placed_generation`, otherwise only the poses change: no allocation).
    ///
    /// # Errors
    /// The first obstacle whose frame is unknown, not connected to the base frame, or
    /// whose newest transform is older than the scene's `max_tf_age` at `now`; `out` is
    /// left as it was then.
    pub fn place_into(
        &self,
        base_frame: &str,
        tf: &TfBuffer,
        now: Stamp,
        out: &mut Vec<Obstacle>,
        placed_generation: &mut u64,
    ) -> Result<(), ObstaclePlacementError> {
        let rebuild = *placed_generation != self.generation || out.len() != self.entries.len();
        if rebuild {
            out.clear();
        }
        for (k, e) in self.entries.iter().enumerate() {
            let fail = |reason: String| ObstaclePlacementError {
                name: e.name.clone(),
                frame: e.frame.clone(),
                reason,
            };
            let found = tf
                .lookup_stamped(base_frame, &e.frame, Stamp::ZERO)
                .map_err(|err| fail(err.to_string()))?;
            if !found.stamp.is_zero() {
                let age = now.checked_since(found.stamp).unwrap_or_default();
                if age > self.max_tf_age {
                    return Err(fail(format!(
                        "the newest transform to '{base_frame}' is {:.3} s old (obstacle_tf_timeout {:.3} s)",
                        age.as_secs_f64(),
                        self.max_tf_age.as_secs_f64()
                    )));
                }
            }
            let base_t_frame = to_matrix(&found.target_t_source);
            let pose = base_t_frame * e.frame_t_obstacle;
            if rebuild {
                let obstacle = Obstacle::new(e.name.clone(), e.shape.clone(), pose)
                    .map_err(|err| fail(err.to_string()))?;
                out.push(obstacle);
            } else {
                out[k].set_pose(pose).map_err(|err| fail(err.to_string()))?;
            }
        }
        *placed_generation = self.generation;
        Ok(())
    }
}

fn to_matrix(p: &Isometry3<f64>) -> IsometryMatrix3<f64> {
    IsometryMatrix3::from_parts(p.translation, p.rotation.to_rotation_matrix())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    fn table() -> ObstacleSpec {
        serde_norway::from_str(
            "{name: table, frame: odom, shape: box, size: [0.8, 1.2, 0.04], pose: {xyz: [1.0, 0, 0.4]}}",
        )
        .unwrap()
    }

    fn tf_with_base_at(x: f64, stamp: Stamp) -> TfBuffer {
        let mut tf = TfBuffer::default();
        tf.insert_dynamic(
            "odom",
            "base_link",
            stamp,
            &Isometry3::from_parts(Translation3::new(x, 0.0, 0.0), UnitQuaternion::identity()),
        )
        .unwrap();
        tf
    }

    #[test]
    fn world_fixed_obstacle_moves_in_the_base_frame_as_the_base_drives() {
        let scene = SceneObstacles::new(&[table()], Duration::from_millis(500)).unwrap();
        let (mut out, mut generation) = (Vec::new(), 0);
        let t = Stamp::from_sec_nsec(10, 0);
        scene
            .place_into(
                "base_link",
                &tf_with_base_at(0.0, t),
                t,
                &mut out,
                &mut generation,
            )
            .unwrap();
        assert!((out[0].pose().translation.x - 1.0).abs() < 1e-12);
        scene
            .place_into(
                "base_link",
                &tf_with_base_at(0.3, t),
                t,
                &mut out,
                &mut generation,
            )
            .unwrap();
        assert!((out[0].pose().translation.x - 0.7).abs() < 1e-12);
        assert_eq!(generation, scene.generation());
    }

    #[test]
    fn stale_or_unknown_frames_are_named() {
        let scene = SceneObstacles::new(&[table()], Duration::from_millis(500)).unwrap();
        let (mut out, mut generation) = (Vec::new(), 0);
        let t = Stamp::from_sec_nsec(10, 0);
        let later = Stamp::from_sec_nsec(11, 0);
        let err = scene
            .place_into(
                "base_link",
                &tf_with_base_at(0.0, t),
                later,
                &mut out,
                &mut generation,
            )
            .unwrap_err();
        assert_eq!(err.name, "table");
        assert!(err.reason.contains("old"), "{err}");
        let err = scene
            .place_into(
                "base_link",
                &TfBuffer::default(),
                t,
                &mut out,
                &mut generation,
            )
            .unwrap_err();
        assert!(err.to_string().contains("odom"), "{err}");
    }

    #[test]
    fn topic_updates_add_replace_delete_and_expire_but_keep_parameters() {
        let mut scene = SceneObstacles::new(&[table()], Duration::from_millis(500)).unwrap();
        let t = Stamp::from_sec_nsec(10, 0);
        let add = |name: &str, lifetime| ObstacleUpdate::Add {
            name: name.into(),
            frame: "/base_link".into(),
            shape: CollisionShape::Sphere { radius: 0.1 },
            frame_t_obstacle: IsometryMatrix3::identity(),
            lifetime,
        };
        scene.apply(add("box/1", None), t).unwrap();
        scene
            .apply(add("box/2", Some(Duration::from_secs(1))), t)
            .unwrap();
        assert_eq!(scene.len(), 3);
        let g = scene.generation();
        scene.apply(add("box/1", None), t).unwrap();
        assert_eq!(scene.generation(), g, "a re-sent marker keeps the set");
        assert!(scene.apply(add("table", None), t).is_err());
        scene.expire(Stamp::from_sec_nsec(11, 0));
        assert_eq!(scene.len(), 2);
        scene
            .apply(
                ObstacleUpdate::Delete {
                    name: "table".into(),
                },
                t,
            )
            .unwrap();
        assert_eq!(scene.len(), 2, "DELETE never removes a parameter obstacle");
        scene.apply(ObstacleUpdate::DeleteAll, t).unwrap();
        assert_eq!(scene.len(), 1);
        assert_eq!(scene.topic_count(), 0);
    }

    #[test]
    fn duplicate_parameter_names_are_refused() {
        let err = SceneObstacles::new(&[table(), table()], Duration::ZERO).unwrap_err();
        assert!(err.to_string().contains("table"), "{err}");
    }
}
