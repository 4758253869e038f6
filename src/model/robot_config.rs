//! Robot config files (`robots/*.yaml`): which URDF, which chain, which base,
//! and named arm configurations such as MBot's `candle` and `pregrasp`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::base::BaseKind;
use super::chain::Chain;
use super::closest_name;
use super::collision::{CollisionOptions, CollisionReplacement};
use super::error::ModelError;
use super::urdf::RobotModel;

/// A robot config file, as written.
///
/// ```yaml
/// robot: mbot
/// urdf: mbot.urdf                      # relative to this file
/// base_link: base_link                 # chain root: the frame goals are given in
/// tip_link: left_arm_virtual_endeffector
/// base: omnidirectional                # none | omnidirectional | differential
/// configurations:
///   candle: {left_arm_joint0: 1.05, ...}   # radians / metres, every chain joint
/// collision_replacements:              # optional: primitives for <mesh> collisions
///   some_link: {shape: box, size: [0.1, 0.1, 0.2], origin: {xyz: [0, 0, 0.1], rpy: [0, 0, 0]}}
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
    /// URDF path; relative paths are resolved against the config file's folder on load.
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
    /// Link pairs never checked for self-collision: `[link_a, link_b]`, or with the
    /// reason the sampled self-collision matrix gave (`whole_body_servo setup`).
    #[serde(default)]
    pub disabled_collision_pairs: Vec<DisabledPair>,
    /// Optional SRDF whose `<disable_collisions>` are added; relative paths are
    /// resolved against the config file's folder on load.
    #[serde(default)]
    pub srdf: Option<PathBuf>,
    /// The head camera's optical frame (REP 103: z forward), for the simulator's
    /// detector and the experiments' real-robot-like rows; `None`: the robot has none.
    #[serde(default)]
    pub camera_frame: Option<String>,
    /// The joints that aim the camera (a pan, a tilt), outside the controlled chain.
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
        if let Some(dir) = path.parent() {
            if cfg.urdf.is_relative() {
                cfg.urdf = dir.join(&cfg.urdf);
            }
            if let Some(srdf) = cfg.srdf.as_mut().filter(|s| s.is_relative()) {
                *srdf = dir.join(&*srdf);
            }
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
        })
    }

    /// The named configuration as a vector in `chain`'s joint order.
    ///
    /// Every chain joint must be listed, no unknown joint may be, and values must
    /// be finite and inside the joint limits.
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
        if let Some(unknown) = values.keys().find(|k| chain.joint_index(k).is_none()) {
            return Err(err(format!(
                "configuration '{name}' names joint '{unknown}'{}, which is not in the chain {} → {}; its joints:{}",
                closest_name::did_you_mean(unknown, chain.joint_names()),
                chain.root(),
                chain.tip(),
                closest_name::name_list(chain.joint_names())
            )));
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
    /// In collision in almost every sampled configuration: parts that overlap by
    /// construction.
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
/// `{links: [link_a, link_b], reason: never, min_distance: 0.083, collision_share: 0.0}`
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
    /// The share of samples in collision, when sampled.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub collision_share: Option<f64>,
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
            collision_share: Option<f64>,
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
                 adjacent|always|default|never|user, min_distance: m, collision_share: 0-1}",
                )
            })? {
                Form::Pair(links) => Self {
                    links,
                    reason: DisableReason::User,
                    min_distance: None,
                    collision_share: None,
                },
                Form::Written(w) => Self {
                    links: w.links,
                    reason: w.reason,
                    min_distance: w.min_distance,
                    collision_share: w.collision_share,
                },
            },
        )
    }
}
