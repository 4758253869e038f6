//! What `setup` and `check` print about a robot: the controlled chain's joints with
//! their types and limits, the decision variables, the base, the collision bodies by
//! kind, and the head joints and cameras found in the URDF tree.

use std::collections::BTreeMap;
use std::fmt;

use crate::model::{BaseKind, Chain, CollisionModel, JointKind, RobotModel};

/// One joint of the controlled chain, as the summary lists it.
#[derive(Debug, Clone, PartialEq)]
pub struct JointSummary {
    /// URDF name.
    pub name: String,
    /// Revolute, continuous or prismatic.
    pub kind: JointKind,
    /// Position limits `[lower, upper]` (rad or m); `None` for a continuous joint.
    pub limits: Option<[f64; 2]>,
    /// URDF velocity limit (rad/s or m/s), if it gives one.
    pub velocity: Option<f64>,
}

impl JointSummary {
    /// The position unit of the joint's kind (`rad` or `m`).
    #[must_use]
    pub fn unit(&self) -> &'static str {
        unit_of(self.kind)
    }
}

/// The position unit of a joint kind: `m` for prismatic joints, `rad` otherwise.
#[must_use]
pub fn unit_of(kind: JointKind) -> &'static str {
    match kind {
        JointKind::Prismatic => "m",
        JointKind::Revolute | JointKind::Continuous => "rad",
    }
}

/// A robot as the controller sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotSummary {
    /// The URDF's `<robot name>`.
    pub robot: String,
    /// Chain root (the base frame).
    pub root: String,
    /// Chain tip (the end effector).
    pub tip: String,
    /// The chain's movable joints, root first.
    pub joints: Vec<JointSummary>,
    /// The base kind.
    pub base: BaseKind,
    /// The decision variables of one tick, in order (`v = [q̇…, base…]`).
    pub decision_variables: Vec<String>,
    /// Collision bodies by kind (`box`, `cylinder`, `sphere`, …).
    pub bodies_by_kind: BTreeMap<String, usize>,
    /// Self-collision pairs the controller checks.
    pub self_pairs: usize,
    /// Movable joints outside the chain (their links are posed from `/joint_states`).
    pub passive_joints: Vec<String>,
    /// Joints that aim a camera (movable, outside the chain, on the way from the root
    /// to a camera frame).
    pub head_joints: Vec<String>,
    /// Camera optical frames found (links named `*optical_frame`), best first.
    pub camera_frames: Vec<String>,
    /// What the collision model skipped or assumed.
    pub warnings: Vec<String>,
}

/// The names of the base's decision variables for `base` (`base_x` m/s, `base_y`
/// m/s, `base_theta` rad/s).
#[must_use]
pub fn base_variables(base: BaseKind) -> &'static [&'static str] {
    match base {
        BaseKind::None => &[],
        BaseKind::Omnidirectional => &["base_x", "base_y", "base_theta"],
        BaseKind::Differential => &["base_x", "base_theta"],
    }
}

impl RobotSummary {
    /// The summary of `chain` (from `model`) on a `base`, with its collision geometry.
    #[must_use]
    pub fn new(
        model: &RobotModel,
        chain: &Chain,
        base: BaseKind,
        collision: Option<&CollisionModel>,
    ) -> Self {
        let joints: Vec<JointSummary> = chain
            .joints()
            .iter()
            .map(|j| JointSummary {
                name: j.name().to_owned(),
                kind: j.kind(),
                limits: j.position_limits().map(|l| [l.lower, l.upper]),
                velocity: j.velocity_limit(),
            })
            .collect();
        let mut decision_variables: Vec<String> = joints.iter().map(|j| j.name.clone()).collect();
        decision_variables.extend(base_variables(base).iter().map(|s| (*s).to_owned()));
        let mut bodies_by_kind = BTreeMap::new();
        let (mut self_pairs, mut warnings) = (0, Vec::new());
        if let Some(c) = collision {
            let n = c.summary().counts;
            for (kind, count) in [
                ("box", n.boxes),
                ("cylinder", n.cylinders),
                ("sphere", n.spheres),
                ("mesh hull", n.mesh_hulls),
                ("decomposition part", n.decomposition_parts),
                ("exact mesh", n.exact_meshes),
            ] {
                if count > 0 {
                    bodies_by_kind.insert(kind.to_owned(), count);
                }
            }
            self_pairs = c.self_collision_pairs().len();
            warnings = c.warnings().to_vec();
            for link in &c.summary().skipped_links {
                warnings.push(format!(
                    "link '{link}': its mesh was skipped (collision_skip_missing_meshes)"
                ));
            }
        }
        let in_chain = |name: &str| chain.joint_index(name).is_some();
        let passive_joints = model
            .movable_joint_names()
            .filter(|j| !in_chain(j))
            .map(str::to_owned)
            .collect();
        let camera_frames = camera_frames(model);
        let head_joints = camera_frames
            .first()
            .map(|camera| head_joints(model, chain, camera))
            .unwrap_or_default();
        Self {
            robot: model.name().to_owned(),
            root: chain.root().to_owned(),
            tip: chain.tip().to_owned(),
            joints,
            base,
            decision_variables,
            bodies_by_kind,
            self_pairs,
            passive_joints,
            head_joints,
            camera_frames,
            warnings,
        }
    }
}

/// Links named like REP 103 camera optical frames (`*optical_frame`), colour cameras
/// first (`rgb` in the name), then by name.
#[must_use]
pub fn camera_frames(model: &RobotModel) -> Vec<String> {
    let mut frames: Vec<String> = model
        .link_names()
        .iter()
        .filter(|l| l.ends_with("optical_frame"))
        .cloned()
        .collect();
    frames.sort_by_key(|f| (!f.contains("rgb"), f.contains("depth"), f.clone()));
    frames
}

/// The rotational joints outside `chain` on the way from the chain's root to `camera`:
/// the joints that aim it (a pan, a tilt). Prismatic joints on the way (a torso lift)
/// are not head joints.
#[must_use]
pub fn head_joints(model: &RobotModel, chain: &Chain, camera: &str) -> Vec<String> {
    let Ok(path) = model.chain(chain.root(), camera) else {
        return Vec::new();
    };
    path.joints()
        .iter()
        .filter(|j| j.kind() != JointKind::Prismatic && chain.joint_index(j.name()).is_none())
        .map(|j| j.name().to_owned())
        .collect()
}

/// A guess of the base kind from the URDF's wheels: two continuous joints named like
/// wheels make a differential drive, more an omnidirectional base (mecanum), none a
/// fixed base. Only a guess (a skid-steer base has four wheels and drives like a
/// differential one): `setup` marks it for review.
#[must_use]
pub fn guess_base(model: &RobotModel) -> BaseKind {
    let wheels = model
        .movable_joints()
        .filter(|(name, kind)| *kind == JointKind::Continuous && name.contains("wheel"))
        .count();
    match wheels {
        0 | 1 => BaseKind::None,
        2 => BaseKind::Differential,
        _ => BaseKind::Omnidirectional,
    }
}

impl fmt::Display for RobotSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "robot {}: chain {} -> {}",
            self.robot, self.root, self.tip
        )?;
        writeln!(f, "chain joints ({}):", self.joints.len())?;
        for j in &self.joints {
            let limits = match j.limits {
                Some([lo, hi]) => format!("[{lo:.4}, {hi:.4}] {}", j.unit()),
                None => "unlimited (wraps)".to_owned(),
            };
            let velocity = j.velocity.map_or("no velocity limit".to_owned(), |v| {
                format!("{v} {}/s", j.unit())
            });
            writeln!(
                f,
                "  {:<28} {:<10} {limits}, {velocity}",
                j.name,
                j.kind.as_str()
            )?;
        }
        writeln!(f, "base: {}", self.base.as_str())?;
        writeln!(
            f,
            "decision variables ({}): {}",
            self.decision_variables.len(),
            self.decision_variables.join(", ")
        )?;
        if self.bodies_by_kind.is_empty() {
            writeln!(f, "collision bodies: none")?;
        } else {
            let kinds: Vec<String> = self
                .bodies_by_kind
                .iter()
                .map(|(k, n)| format!("{n} {k}"))
                .collect();
            writeln!(
                f,
                "collision bodies: {} ({}), {} self-collision pairs checked",
                self.bodies_by_kind.values().sum::<usize>(),
                kinds.join(", "),
                self.self_pairs
            )?;
        }
        writeln!(
            f,
            "joints outside the chain ({}): {}",
            self.passive_joints.len(),
            list_or_none(&self.passive_joints)
        )?;
        writeln!(f, "camera frames: {}", list_or_none(&self.camera_frames))?;
        writeln!(f, "head joints: {}", list_or_none(&self.head_joints))?;
        for w in &self.warnings {
            writeln!(f, "warning: {w}")?;
        }
        Ok(())
    }
}

fn list_or_none(items: &[String]) -> String {
    if items.is_empty() {
        "none".to_owned()
    } else {
        items.join(", ")
    }
}
