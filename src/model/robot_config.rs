//! Robot config files (`robots/*.yaml`): which URDF, which chain, which base,
//! and named arm configurations such as MBot's `candle` and `pregrasp`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::base::BaseKind;
use super::chain::Chain;
use super::closest_name;
use super::collision::{CollisionModel, CollisionOptions, CollisionReplacement, MeshMode};
use super::error::ModelError;
use super::urdf::RobotModel;

/// A robot config file, as written.
///
/// ```yaml
/// robot: mbot
/// urdf: mbot.urdf                      # relative to this file, or package://PKG/path
/// base_link: base_link                 # chain root: the frame goals are given in
/// tip_link: left_arm_virtual_endeffector
/// base: omnidirectional                # none | omnidirectional | differential
/// configurations:
///   candle: {left_arm_joint0: 1.05, ...}   # radians / metres, every chain joint
///                                        # (and optionally passive joints: head, fingers)
/// collision_replacements:              # optional: primitives for <mesh> collisions
///   some_link: {shape: box, size: [0.1, 0.1, 0.2], origin: {xyz: [0, 0, 0.1], rpy: [0, 0, 0]}}
/// collision_mesh_mode: hull            # optional: hull (default) | decomposition
/// collision_decomposition_links: [gripper_link]   # optional: decomposed anyway
/// collision_skip_missing_meshes: false # optional: skip unreadable meshes (warning)
/// disabled_collision_pairs:            # optional: link pairs never checked
///   - [left_arm_shoulder_roll, torso_link]
///   - {links: [arm_1_link, head_1_link], reason: never, min_distance: 0.214}
/// srdf: mbot.srdf                      # optional: its <disable_collisions> too
/// camera_frame: head_camera_optical_frame   # optional: the head camera
/// head_joints: [head_pan_joint]         # optional: the joints that aim it
/// ```
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotConfig {
    /// Robot name (informative).
    pub robot: String,
    /// The URDF: a path (relative ones from the config file's folder) or a
    /// `package://PKG/path` / `file://` URI, resolved to a path on load.
    pub urdf: PathBuf,
    /// Chain root link (the base frame).
    pub base_link: String,
    /// Chain tip link (the end effector).
    pub tip_link: String,
    /// The mobile base kind.
    #[serde(default)]
    pub base: BaseKind,
    /// Named joint configurations: joint name → position (rad or m).
    #[serde(default)]
    pub configurations: BTreeMap<String, BTreeMap<String, f64>>,
    /// Primitives replacing links' `<mesh>` collision geometry, by link name.
    #[serde(default)]
    pub collision_replacements: BTreeMap<String, CollisionReplacement>,
    /// How `<mesh>` collision elements become bodies (see [`MeshMode`]).
    #[serde(default)]
    pub collision_mesh_mode: MeshMode,
    /// Links whose meshes are decomposed into convex parts whatever
    /// `collision_mesh_mode` says.
    #[serde(default)]
    pub collision_decomposition_links: std::collections::BTreeSet<String>,
    /// Skip, with a warning naming the link, a mesh that cannot be found or read
    /// (default: such a mesh is an error).
    #[serde(default)]
    pub collision_skip_missing_meshes: bool,
    /// Link pairs never checked for self-collision: `[link_a, link_b]`, or with the
    /// reason the sampled self-collision matrix gave (`whole_body_servo setup`).
    #[serde(default)]
    pub disabled_collision_pairs: Vec<DisabledPair>,
    /// Optional SRDF whose `<disable_collisions>` are added; relative paths are
    /// resolved against the config file's folder on load.
    #[serde(default)]
    pub srdf: Option<PathBuf>,
    /// The head camera's optical frame (REP 103: z forward) the simulator looks
    /// through (its detector, the experiments' real-robot-like rows); `None`:
    /// `head_camera_optical_frame` when the URDF has it.
    #[serde(default)]
    pub camera_frame: Option<String>,
    /// The joints that aim the head camera in the simulator (the first turns toward
    /// the goal, e.g. `[head_pan_joint]`), outside the controlled chain; any other
    /// joint on the way to the camera is where the robot has it. Empty: the camera is
    /// fixed.
    #[serde(default)]
    pub head_joints: Vec<String>,
    /// The file this config was read from (`None` when parsed from text), named by the
    /// errors about its contents.
    #[serde(skip)]
    path: Option<PathBuf>,
}

impl RobotConfig {
    /// Reads a robot config YAML file; `urdf` comes back resolved against the file's folder.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, ModelError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ModelError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let mut cfg: RobotConfig =
            serde_norway::from_str(&text).map_err(|e| ModelError::Config {
                path: path.to_path_buf(),
                reason: e.to_string(),
            })?;
        if cfg.urdf.as_os_str().is_empty() {
            return Err(ModelError::Config {
                path: path.to_path_buf(),
                reason: "urdf: must name the URDF file, not be empty".into(),
            });
        }
        cfg.path = Some(path.to_path_buf());
        // `urdf` and `srdf`: package:// and file:// URIs (package:// searched along
        // ROS_PACKAGE_PATH) or paths, relative ones from the file's folder.
        let package_path = std::env::var("ROS_PACKAGE_PATH").ok();
        let dir = path.parent();
        let resolve = |file: &Path, key: &str| {
            super::resource_uri::resolve_uri(&file.to_string_lossy(), dir, package_path.as_deref())
                .map_err(|reason| ModelError::Config {
                    path: path.to_path_buf(),
                    reason: format!("{key}: {reason}"),
                })
        };
        cfg.urdf = resolve(&cfg.urdf, "urdf")?;
        if let Some(srdf) = cfg.srdf.take() {
            cfg.srdf = Some(resolve(&srdf, "srdf")?);
        }
        Ok(cfg)
    }

    /// The file this config was read from ([`Self::from_file`]), if any.
    pub fn path(&self) -> Option<&Path> {
        self.path.as_deref()
    }

    /// Loads the URDF and extracts the `base_link → tip_link` chain (an unknown link is
    /// named as `base_link` or `tip_link`, with the closest link of the URDF).
    pub fn load_chain(&self) -> Result<(RobotModel, Chain), ModelError> {
        let model = RobotModel::from_urdf_file(&self.urdf)?;
        let chain =
            model.chain_named(&self.base_link, &self.tip_link, ["base_link", "tip_link"])?;
        Ok((model, chain))
    }

    /// An error about this config's contents, naming its file (or its URDF when it was
    /// not read from a file).
    fn error(&self, reason: String) -> ModelError {
        ModelError::Config {
            path: self.path.clone().unwrap_or_else(|| self.urdf.clone()),
            reason,
        }
    }

    /// The collision settings of this config, with the SRDF (if any) read from its file.
    pub fn collision_options(&self) -> Result<CollisionOptions, ModelError> {
        let srdf = match &self.srdf {
            Some(path) => Some(
                std::fs::read_to_string(path).map_err(|source| ModelError::Io {
                    path: path.clone(),
                    source,
                })?,
            ),
            None => None,
        };
        Ok(CollisionOptions {
            replacements: self.collision_replacements.clone(),
            disabled_pairs: self
                .disabled_collision_pairs
                .iter()
                .map(|p| p.links.clone())
                .collect(),
            srdf,
            mesh_mode: self.collision_mesh_mode,
            decomposition_links: self.collision_decomposition_links.clone(),
            skip_missing_meshes: self.collision_skip_missing_meshes,
            package_path: None,
        })
    }

    /// The passive joints' positions (rad or m, in [`CollisionModel::passive_joints`]
    /// order) of the named configuration: those it lists, the others at their default
    /// (0 clamped into the limits). A listed value must be finite and inside the
    /// joint's limits; listing a mimic joint is refused (it follows its joint).
    pub fn passive_configuration(
        &self,
        name: &str,
        collision: &CollisionModel,
    ) -> Result<Vec<f64>, ModelError> {
        let err = |reason: String| ModelError::Config {
            path: self.urdf.clone(),
            reason,
        };
        let values = self.configurations.get(name);
        collision
            .passive_joints()
            .iter()
            .map(|j| match values.and_then(|v| v.get(j.name())) {
                None => Ok(j.default_position()),
                Some(_) if j.mimic().is_some() => Err(err(format!(
                    "configuration '{name}' lists joint '{}', which mimics '{}' (list that one)",
                    j.name(),
                    j.mimic().map_or("", |m| m.joint.as_str())
                ))),
                Some(&q)
                    if !q.is_finite()
                        || j.joint().position_limits().is_some_and(|l| !l.contains(q)) =>
                {
                    Err(err(format!(
                        "configuration '{name}': passive joint '{}' = {q} is not finite or \
                         outside its limits",
                        j.name()
                    )))
                }
                Some(&q) => Ok(q),
            })
            .collect()
    }

    /// The named configuration as a vector in `chain`'s joint order.
    ///
    /// Every chain joint must be listed, every other name must be a movable joint of
    /// the URDF (a passive joint, read by [`Self::passive_configuration`]), and values
    /// must be finite and inside the joint limits.
    pub fn configuration(&self, name: &str, chain: &Chain) -> Result<Vec<f64>, ModelError> {
        let err = |reason: String| self.error(reason);
        let names = || self.configurations.keys().map(String::as_str);
        let values = self.configurations.get(name).ok_or_else(|| {
            err(format!(
                "no configuration named '{name}'{}; its configurations:{}",
                closest_name::did_you_mean(name, names()),
                if self.configurations.is_empty() {
                    " none".to_owned()
                } else {
                    closest_name::name_list(names())
                }
            ))
        })?;
        // Joints outside the chain are passive joints (see `passive_configuration`): they
        // must be movable joints of the URDF.
        let outside: Vec<&String> = values
            .keys()
            .filter(|k| chain.joint_index(k).is_none())
            .collect();
        if !outside.is_empty() {
            let urdf = RobotModel::from_urdf_file(&self.urdf).ok();
            let movable = |j: &str| {
                urdf.as_ref()
                    .is_some_and(|m| m.movable_joint_names().any(|n| n == j))
            };
            if let Some(unknown) = outside.into_iter().find(|k| !movable(k)) {
                return Err(err(format!(
                    "configuration '{name}' names joint '{unknown}'{}, which is neither in the \
                     chain {} → {} nor a movable joint of the URDF; the chain's joints:{}",
                    closest_name::did_you_mean(unknown, chain.joint_names()),
                    chain.root(),
                    chain.tip(),
                    closest_name::name_list(chain.joint_names())
                )));
            }
        }
        chain
            .joints()
            .iter()
            .map(|j| {
                let q = *values.get(j.name()).ok_or_else(|| {
                    err(format!("configuration '{name}' lacks joint '{}'", j.name()))
                })?;
                if !q.is_finite() {
                    return Err(err(format!(
                        "configuration '{name}': joint '{}' is {q}",
                        j.name()
                    )));
                }
                if let Some(l) = j.position_limits() {
                    if !l.contains(q) {
                        return Err(err(format!(
                            "configuration '{name}': joint '{}' = {q} is outside [{}, {}]",
                            j.name(),
                            l.lower,
                            l.upper
                        )));
                    }
                }
                Ok(q)
            })
            .collect()
    }
}

/// Why a link pair is never checked for self-collision (the sampled self-collision
/// matrix's verdicts, as MoveIt Setup Assistant's).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DisableReason {
    /// The links are joined by one joint (never checked in any case).
    Adjacent,
    /// Closer than the controller's safety distance (or in collision) in almost every
    /// sampled configuration: parts that overlap or sit that close by construction.
    Always,
    /// In collision at the default configuration (`home`).
    Default,
    /// Never closer than the sampling's margin in any sampled configuration.
    Never,
    /// Disabled by hand (the reason is in a comment of the file).
    User,
}

impl DisableReason {
    /// The YAML spelling.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Adjacent => "adjacent",
            Self::Always => "always",
            Self::Default => "default",
            Self::Never => "never",
            Self::User => "user",
        }
    }
}

/// A link pair never checked for self-collision, as the robot config writes it:
/// `[link_a, link_b]` (disabled by hand), or
/// `{links: [link_a, link_b], reason: never, min_distance: 0.083, close_share: 0.0}`
/// with what the sampling measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DisabledPair {
    /// The two links.
    pub links: [String; 2],
    /// Why.
    pub reason: DisableReason,
    /// The smallest distance over the samples (m), when sampled.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_distance: Option<f64>,
    /// The share of samples closer than the safety distance, when sampled.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub close_share: Option<f64>,
}

impl<'de> Deserialize<'de> for DisabledPair {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Written {
            links: [String; 2],
            reason: DisableReason,
            #[serde(default)]
            min_distance: Option<f64>,
            #[serde(default)]
            close_share: Option<f64>,
        }
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Form {
            Pair([String; 2]),
            Written(Written),
        }
        Ok(
            match Form::deserialize(deserializer).map_err(|_| {
                serde::de::Error::custom(
                    "a disabled pair is [link_a, link_b] or {links: [link_a, link_b], reason: \
                 adjacent|always|default|never|user, min_distance: m, close_share: 0-1}",
                )
            })? {
                Form::Pair(links) => Self {
                    links,
                    reason: DisableReason::User,
                    min_distance: None,
                    close_share: None,
                },
                Form::Written(w) => Self {
                    links: w.links,
                    reason: w.reason,
                    min_distance: w.min_distance,
                    close_share: w.close_share,
                },
            },
        )
    }
}
