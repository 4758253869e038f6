//! URDF text → [`RobotModel`] → [`Chain`].
//!
//! Parsing is `urdf-rs`; one extra pass with `roxmltree` checks what `urdf-rs`
//! silently defaults: whether a revolute/prismatic joint has a `<limit>` element
//! at all (urdfdom rejects such joints, and so do we), and infinite limits
//! (`lower="-inf"`, which urdf-rs reads: write `continuous` instead). Only the `<joint>`
//! elements directly under `<robot>` count: the `<joint>` references inside
//! `<transmission>` are not kinematic joints.

use std::collections::{HashMap, HashSet};
use std::path::Path;

use nalgebra::{IsometryMatrix3, Rotation3, Translation3, Unit, Vector3};

use super::chain::Chain;
use super::error::ModelError;
use super::joint::{Joint, JointKind, PositionLimits};

/// How far an axis's norm may be from 1 and still be normalised silently
/// (axes written with four decimals, such as `0.7071 0.7071 0`, are accepted).
const AXIS_NORM_TOLERANCE: f64 = 1e-3;

/// The kinematic tree of a URDF robot: links and the joints connecting them.
#[derive(Debug, Clone)]
pub struct RobotModel {
    name: String,
    links: Vec<String>,
    joints: Vec<urdf_rs::Joint>,
    /// Joint index by child link name.
    parent_joint: HashMap<String, usize>,
    /// Names of revolute/prismatic joints that have a `<limit>` element.
    limited: HashSet<String>,
    /// Each link's `<collision>` elements, in the order of `links`.
    collisions: Vec<Vec<urdf_rs::Collision>>,
    /// The URDF file's folder (relative mesh paths start there); `None` for text
    /// without a file.
    source_dir: Option<std::path::PathBuf>,
}

impl RobotModel {
    /// Reads and parses a URDF file.
    pub fn from_urdf_file(path: impl AsRef<Path>) -> Result<Self, ModelError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ModelError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let mut model = Self::from_urdf_str(&text)?;
        model.source_dir = Some(
            path.parent()
                .map_or_else(|| Path::new(".").to_path_buf(), Path::to_path_buf),
        );
        Ok(model)
    }

    /// Parses a URDF document held in a string (e.g. ROS's `/robot_description`).
    pub fn from_urdf_str(text: &str) -> Result<Self, ModelError> {
        let doc =
            roxmltree::Document::parse(text).map_err(|e| ModelError::Malformed(e.to_string()))?;
        let root = doc.root_element();
        if root.tag_name().name() != "robot" {
            return Err(ModelError::Malformed(format!(
                "the root element is <{}>, expected <robot>",
                root.tag_name().name()
            )));
        }
        let limited: HashSet<String> = root
            .children()
            .filter(|n| n.has_tag_name("joint"))
            .filter(|n| n.children().any(|c| c.has_tag_name("limit")))
            .filter_map(|n| n.attribute("name").map(str::to_owned))
            .collect();

        let robot =
            urdf_rs::read_from_string(text).map_err(|e| ModelError::Malformed(e.to_string()))?;
        let links: Vec<String> = robot.links.iter().map(|l| l.name.clone()).collect();
        let collisions = robot.links.iter().map(|l| l.collision.clone()).collect();
        let link_set: HashSet<&str> = links.iter().map(String::as_str).collect();
        let mut parent_joint = HashMap::new();
        for (i, j) in robot.joints.iter().enumerate() {
            for link in [&j.parent.link, &j.child.link] {
                if !link_set.contains(link.as_str()) {
                    return Err(ModelError::DanglingJoint {
                        joint: j.name.clone(),
                        link: link.clone(),
                    });
                }
            }
            if let Some(&first) = parent_joint.get(&j.child.link) {
                let first: &urdf_rs::Joint = &robot.joints[first];
                return Err(ModelError::TwoParents {
                    link: j.child.link.clone(),
                    first: first.name.clone(),
                    second: j.name.clone(),
                });
            }
            parent_joint.insert(j.child.link.clone(), i);
        }
        Ok(Self {
            name: robot.name,
            links,
            joints: robot.joints,
            parent_joint,
            limited,
            collisions,
            source_dir: None,
        })
    }

    /// The folder relative `<mesh filename>` paths are taken from: the URDF file's
    /// ([`Self::from_urdf_file`]); `None` for text without a file (e.g.
    /// `/robot_description`), whose relative mesh paths start at the current directory.
    pub fn source_dir(&self) -> Option<&Path> {
        self.source_dir.as_deref()
    }

    /// Sets the folder relative mesh paths are taken from (see [`Self::source_dir`]).
    pub fn set_source_dir(&mut self, dir: Option<std::path::PathBuf>) {
        self.source_dir = dir;
    }

    /// The link name closest to `name` (fewest edits, at most half its length), for
    /// "did you mean" hints; `None` when none is close.
    pub fn closest_link(&self, name: &str) -> Option<&str> {
        super::closest_name::closest_name(name, self.links.iter().map(String::as_str))
    }

    /// The movable joint names (revolute, continuous, prismatic), in document order.
    pub fn movable_joint_names(&self) -> impl Iterator<Item = &str> + '_ {
        self.joints
            .iter()
            .filter(|j| {
                matches!(
                    j.joint_type,
                    urdf_rs::JointType::Revolute
                        | urdf_rs::JointType::Continuous
                        | urdf_rs::JointType::Prismatic
                )
            })
            .map(|j| j.name.as_str())
    }

    /// The URDF joint `index` (into [`Self::urdf_joints`]) as a movable [`Joint`] with
    /// validated axis and limits (placement: its `<origin>`); `None` for fixed, floating
    /// and planar joints.
    pub(super) fn movable_joint_at(&self, index: usize) -> Result<Option<Joint>, ModelError> {
        let uj = &self.joints[index];
        let kind = match uj.joint_type {
            urdf_rs::JointType::Revolute => JointKind::Revolute,
            urdf_rs::JointType::Continuous => JointKind::Continuous,
            urdf_rs::JointType::Prismatic => JointKind::Prismatic,
            _ => return Ok(None),
        };
        self.movable_joint(uj, kind, origin_of(uj)?).map(Some)
    }

    /// The `<robot name>`.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// All link names, in document order.
    pub fn link_names(&self) -> &[String] {
        &self.links
    }

    /// Whether the model has a link of that name.
    pub fn has_link(&self, link: &str) -> bool {
        self.links.iter().any(|l| l == link)
    }

    /// The root link: the one link that is no joint's child.
    ///
    /// # Errors
    /// [`ModelError::Malformed`] when there is no such link or more than one (the
    /// model is not one tree).
    pub fn root_link(&self) -> Result<&str, ModelError> {
        let roots: Vec<&str> = self
            .links
            .iter()
            .filter(|l| !self.parent_joint.contains_key(*l))
            .map(String::as_str)
            .collect();
        match roots.as_slice() {
            [root] => Ok(root),
            [] => Err(ModelError::Malformed(
                "every link has a parent joint: no root link".into(),
            )),
            many => Err(ModelError::Malformed(format!(
                "the links form {} trees (roots: {}); name the chain root",
                many.len(),
                many.join(", ")
            ))),
        }
    }

    /// `(name, kind)` of every revolute, continuous and prismatic joint, in document
    /// order (fixed joints and the types a chain cannot hold are left out).
    pub fn movable_joints(&self) -> impl Iterator<Item = (&str, JointKind)> + '_ {
        self.joints.iter().filter_map(|j| {
            let kind = match j.joint_type {
                urdf_rs::JointType::Revolute => JointKind::Revolute,
                urdf_rs::JointType::Continuous => JointKind::Continuous,
                urdf_rs::JointType::Prismatic => JointKind::Prismatic,
                _ => return None,
            };
            Some((j.name.as_str(), kind))
        })
    }

    /// `(parent, child)` link names of every joint, in document order.
    pub fn joint_links(&self) -> impl Iterator<Item = (&str, &str)> + '_ {
        self.joints
            .iter()
            .map(|j| (j.parent.link.as_str(), j.child.link.as_str()))
    }

    /// Position limits of any revolute/prismatic joint by name (rad or m).
    pub fn joint_position_limits(&self, joint: &str) -> Option<PositionLimits> {
        let j = self.joints.iter().find(|j| j.name == joint)?;
        matches!(
            j.joint_type,
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Prismatic
        )
        .then_some(PositionLimits {
            lower: j.limit.lower,
            upper: j.limit.upper,
        })
    }

    /// The URDF joints, in document order (for the collision model's tree walk).
    pub(super) fn urdf_joints(&self) -> &[urdf_rs::Joint] {
        &self.joints
    }

    /// The `<collision>` elements of link `index` (an index into [`Self::link_names`]).
    pub(super) fn link_collisions(&self, index: usize) -> &[urdf_rs::Collision] {
        self.collisions.get(index).map_or(&[], Vec::as_slice)
    }

    fn check_link(&self, link: &str, setting: &'static str) -> Result<(), ModelError> {
        if self.has_link(link) {
            return Ok(());
        }
        let names = || self.links.iter().map(String::as_str);
        Err(ModelError::UnknownLink {
            link: link.to_owned(),
            setting,
            hint: super::closest_name::did_you_mean(link, names()),
            count: self.links.len(),
            available: super::closest_name::name_list(names()),
        })
    }

    /// The serial chain from `root` down to `tip`.
    ///
    /// `root` need not be the URDF's root link; `tip` must be below it. Errors name the
    /// links as the `chain root` and `chain tip`; [`Self::chain_named`] names the
    /// settings they came from instead.
    pub fn chain(&self, root: &str, tip: &str) -> Result<Chain, ModelError> {
        self.chain_named(root, tip, ["chain root", "chain tip"])
    }

    /// [`Self::chain`], with errors naming the settings `[root, tip]` came from (e.g.
    /// `["base_frame", "ee_frame"]`): an unknown link is reported with that name, the
    /// closest link and every link of the model.
    pub fn chain_named(
        &self,
        root: &str,
        tip: &str,
        [root_setting, tip_setting]: [&'static str; 2],
    ) -> Result<Chain, ModelError> {
        self.check_link(root, root_setting)?;
        self.check_link(tip, tip_setting)?;
        // Walk up from the tip to the root.
        let mut path = Vec::new();
        let mut link = tip;
        while link != root {
            match self.parent_joint.get(link) {
                Some(&j) => {
                    path.push(j);
                    link = &self.joints[j].parent.link;
                }
                None => {
                    let mut above = vec![tip];
                    above.extend(path.iter().map(|&j| self.joints[j].parent.link.as_str()));
                    return Err(ModelError::TipNotBelowRoot {
                        root: root.to_owned(),
                        tip: tip.to_owned(),
                        root_setting,
                        tip_setting,
                        path: above.join(" → "),
                    });
                }
            }
            if path.len() > self.joints.len() {
                return Err(ModelError::Malformed(format!(
                    "the joints above link '{tip}' form a cycle"
                )));
            }
        }
        path.reverse();

        let mut joints = Vec::new();
        let mut pending = IsometryMatrix3::identity();
        for &j in &path {
            let uj = &self.joints[j];
            let origin = origin_of(uj)?;
            pending *= origin;
            let kind = match uj.joint_type {
                urdf_rs::JointType::Fixed => continue,
                urdf_rs::JointType::Revolute => JointKind::Revolute,
                urdf_rs::JointType::Continuous => JointKind::Continuous,
                urdf_rs::JointType::Prismatic => JointKind::Prismatic,
                ref other => {
                    return Err(ModelError::UnsupportedJoint {
                        joint: uj.name.clone(),
                        kind: format!("{other:?}").to_lowercase(),
                    });
                }
            };
            joints.push(self.movable_joint(uj, kind, pending)?);
            pending = IsometryMatrix3::identity();
        }
        Ok(Chain::new(
            root.to_owned(),
            tip.to_owned(),
            joints,
            pending,
            path.len(),
        ))
    }

    fn movable_joint(
        &self,
        uj: &urdf_rs::Joint,
        kind: JointKind,
        placement: IsometryMatrix3<f64>,
    ) -> Result<Joint, ModelError> {
        let axis = unit_axis(&uj.name, uj.axis.xyz.0)?;
        let invalid = |reason: String| ModelError::InvalidLimit {
            joint: uj.name.clone(),
            reason,
        };
        let position_limits = match kind {
            JointKind::Continuous => None,
            JointKind::Revolute | JointKind::Prismatic => {
                if !self.limited.contains(&uj.name) {
                    return Err(ModelError::MissingLimit {
                        joint: uj.name.clone(),
                        kind: kind.as_str(),
                    });
                }
                let (lower, upper) = (uj.limit.lower, uj.limit.upper);
                if lower.is_nan() || upper.is_nan() {
                    return Err(invalid("lower or upper is NaN".into()));
                }
                // urdf-rs reads `-inf`/`inf`. Refused: the limit rows, repulsion
                // bands, clamping and random configurations all need a finite
                // range, and a revolute joint without limits is `continuous`.
                if lower.is_infinite() || upper.is_infinite() {
                    let hint = match kind {
                        JointKind::Revolute => {
                            "; a revolute joint without limits is type=\"continuous\""
                        }
                        _ => "",
                    };
                    return Err(invalid(format!(
                        "lower {lower} and upper {upper} must be finite numbers{hint}"
                    )));
                }
                if lower > upper {
                    return Err(invalid(format!("lower {lower} is above upper {upper}")));
                }
                Some(PositionLimits { lower, upper })
            }
        };
        let velocity = uj.limit.velocity;
        if velocity.is_nan() || velocity < 0.0 {
            return Err(invalid(format!(
                "velocity {velocity} must be a non-negative number"
            )));
        }
        let effort = uj.limit.effort;
        Ok(Joint {
            name: uj.name.clone(),
            kind,
            axis,
            placement,
            position_limits,
            velocity_limit: (velocity > 0.0 && velocity.is_finite()).then_some(velocity),
            effort_limit: (effort > 0.0 && effort.is_finite()).then_some(effort),
        })
    }
}

pub(super) fn origin_of(j: &urdf_rs::Joint) -> Result<IsometryMatrix3<f64>, ModelError> {
    isometry_from_xyz_rpy(j.origin.xyz.0, j.origin.rpy.0).ok_or_else(|| {
        ModelError::NonFiniteOrigin {
            joint: j.name.clone(),
        }
    })
}

/// The transform of a URDF `<origin xyz rpy>` (m, rad); `None` if a number is not finite.
pub(super) fn isometry_from_xyz_rpy(
    [x, y, z]: [f64; 3],
    [roll, pitch, yaw]: [f64; 3],
) -> Option<IsometryMatrix3<f64>> {
    [x, y, z, roll, pitch, yaw]
        .iter()
        .all(|v| v.is_finite())
        .then(|| {
            IsometryMatrix3::from_parts(
                Translation3::new(x, y, z),
                // URDF rpy: fixed-axis roll about x, then pitch about y, then yaw about z.
                Rotation3::from_euler_angles(roll, pitch, yaw),
            )
        })
}

fn unit_axis(joint: &str, [x, y, z]: [f64; 3]) -> Result<Unit<Vector3<f64>>, ModelError> {
    let err = |reason| ModelError::InvalidAxis {
        joint: joint.to_owned(),
        x,
        y,
        z,
        reason,
    };
    let v = Vector3::new(x, y, z);
    if !v.iter().all(|c| c.is_finite()) {
        return Err(err("has a non-finite component"));
    }
    let norm = v.norm();
    if norm < 1e-9 {
        return Err(err("is zero"));
    }
    if (norm - 1.0).abs() > AXIS_NORM_TOLERANCE {
        return Err(err("is not a unit vector (write the normalised axis)"));
    }
    Ok(Unit::new_normalize(v))
}
