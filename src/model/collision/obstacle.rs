//! Scene obstacles: validated primitives posed in the robot's base frame, and the
//! YAML form of the `static_obstacles` parameter.

use nalgebra::IsometryMatrix3;
use serde::Deserialize;

use super::shape::{CollisionShape, ShapeKind};
use super::spec::{PoseSpec, shape_and_pose};
use crate::model::error::ModelError;

/// A scene obstacle: a primitive (not a mesh) with its pose `base_T_obstacle` in the robot's
/// base frame (the chain root, REP 103; metres).
///
/// Obstacles are taken as fixed in the world: when the base drives, the caller
/// updates the pose ([`Obstacle::set_pose`]) and the damper rows account for the
/// base's motion. Construction checks the shape, so every `Obstacle` is usable.
#[derive(Debug, PartialEq)]
pub struct Obstacle {
    name: String,
    shape: CollisionShape,
    pose: IsometryMatrix3<f64>,
}

// By hand rather than derived: the derived `clone_from` clones the name into a new
// `String`, while this one reuses the name's buffer, so refreshing a copy of the
// scene (the planner's moved obstacles) allocates nothing.
impl Clone for Obstacle {
    fn clone(&self) -> Self {
        Self {
            name: self.name.clone(),
            shape: self.shape.clone(),
            pose: self.pose,
        }
    }

    fn clone_from(&mut self, source: &Self) {
        self.name.clone_from(&source.name);
        self.shape.clone_from(&source.shape);
        self.pose = source.pose;
    }
}

impl Obstacle {
    /// An obstacle named `name` of `shape` at `base_T_obstacle`. Errors naming the
    /// obstacle when the name is empty, a size is not positive and finite, or the
    /// pose holds a non-finite number.
    pub fn new(
        name: impl Into<String>,
        shape: CollisionShape,
        base_t_obstacle: IsometryMatrix3<f64>,
    ) -> Result<Self, ModelError> {
        let name = name.into();
        let invalid = |field, reason| ModelError::InvalidShape {
            owner: format!("obstacle '{name}'"),
            field,
            reason,
        };
        if name.trim().is_empty() {
            return Err(invalid("name", "is empty".into()));
        }
        if shape.is_mesh() {
            return Err(invalid(
                "shape",
                "a mesh cannot be an obstacle (use box, cylinder, sphere or plane)".into(),
            ));
        }
        shape.check().map_err(|r| invalid("size", r))?;
        check_pose(&base_t_obstacle).map_err(|r| invalid("pose", r))?;
        Ok(Self {
            name,
            shape,
            pose: base_t_obstacle,
        })
    }

    /// The obstacle's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Its primitive.
    pub fn shape(&self) -> &CollisionShape {
        &self.shape
    }

    /// `base_T_obstacle`: its pose in the base frame (m).
    pub fn pose(&self) -> &IsometryMatrix3<f64> {
        &self.pose
    }

    /// Moves it to `base_T_obstacle` (e.g. each tick, as the base drives); a
    /// non-finite pose is refused and the old one kept.
    pub fn set_pose(&mut self, base_t_obstacle: IsometryMatrix3<f64>) -> Result<(), ModelError> {
        check_pose(&base_t_obstacle).map_err(|reason| ModelError::InvalidShape {
            owner: format!("obstacle '{}'", self.name),
            field: "pose",
            reason,
        })?;
        self.pose = base_t_obstacle;
        Ok(())
    }
}

fn check_pose(pose: &IsometryMatrix3<f64>) -> Result<(), String> {
    let finite = pose.translation.vector.iter().all(|v| v.is_finite())
        && pose.rotation.matrix().iter().all(|v| v.is_finite());
    if finite {
        Ok(())
    } else {
        Err("contains a non-finite number".into())
    }
}

/// One entry of the `static_obstacles` parameter (YAML):
///
/// ```yaml
/// static_obstacles:
///   - {name: table, frame: base_link, shape: box, size: [0.8, 1.2, 0.04], pose: {xyz: [0.9, 0, 0.72]}}
///   - {name: floor, frame: base_link, shape: plane, size: [], pose: {xyz: [0, 0, 0]}}
/// ```
///
/// `size` is `[x, y, z]` full box extents, `[radius, length]` for a cylinder (axis
/// along the obstacle's `z`), `[radius]` for a sphere, `[]` for a plane (a
/// half-space whose free side is the `+z` of `pose`); metres. `pose` is
/// `frame_T_obstacle` in the tf frame `frame`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSpec {
    /// A name, unique within the scene (for diagnostics and markers).
    pub name: String,
    /// The tf frame `pose` is given in (e.g. `base_link`, `map`, `odom`).
    pub frame: String,
    /// `box`, `cylinder`, `sphere` or `plane`.
    pub shape: ShapeKind,
    /// See the type's documentation (m).
    #[serde(default)]
    pub size: Vec<f64>,
    /// `frame_T_obstacle`.
    #[serde(default)]
    pub pose: PoseSpec,
}

impl ObstacleSpec {
    /// Checks every field; errors name the obstacle and the field.
    pub fn validate(&self) -> Result<(), ModelError> {
        self.resolve().map(|_| ())
    }

    /// The obstacle in the base frame, given `base_T_frame` (the pose of
    /// [`ObstacleSpec::frame`] in the base frame; the identity when `frame` is the
    /// base frame itself).
    pub fn to_obstacle(&self, base_t_frame: &IsometryMatrix3<f64>) -> Result<Obstacle, ModelError> {
        let (shape, frame_t_obstacle) = self.resolve()?;
        Obstacle::new(self.name.clone(), shape, base_t_frame * frame_t_obstacle)
    }

    /// The validated primitive and `frame_T_obstacle` (its pose in
    /// [`ObstacleSpec::frame`]); errors name the obstacle and the field.
    pub fn resolve(&self) -> Result<(CollisionShape, IsometryMatrix3<f64>), ModelError> {
        let invalid = |field, reason: String| ModelError::InvalidShape {
            owner: format!("obstacle '{}'", self.name),
            field,
            reason,
        };
        if self.name.trim().is_empty() {
            return Err(invalid("name", "is empty".into()));
        }
        if self.frame.trim().is_empty() {
            return Err(invalid("frame", "is empty".into()));
        }
        shape_and_pose(self.shape, &self.size, &self.pose, "pose", invalid)
    }
}
