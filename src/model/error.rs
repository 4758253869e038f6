//! Errors raised while loading a robot model or extracting a chain from it.

use std::path::PathBuf;

/// Everything that can go wrong between a URDF text and a [`crate::model::Chain`].
///
/// Each variant names the offending file, link or joint so that the message
/// alone tells a user what to fix.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// The URDF (or robot config) file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file that was asked for.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The text is not well-formed XML, or not a URDF `<robot>`.
    #[error("malformed URDF: {0}")]
    Malformed(String),
    /// A link name that the model does not contain.
    #[error("{setting}: unknown link '{link}'{hint}; the model has {count} links:{available}")]
    UnknownLink {
        /// The name that was asked for.
        link: String,
        /// The parameter or setting that named it (`ee_frame`, `tip_link`, ...; `chain
        /// root` / `chain tip` when the caller did not say).
        setting: &'static str,
        /// " (did you mean '...'?)" with the closest link name, or empty.
        hint: String,
        /// How many links the model has.
        count: usize,
        /// Every link of the model, comma-separated (wrapped when long, none left out;
        /// it starts with a space or a new line).
        available: String,
    },
    /// `tip` is not a descendant of `root` in the kinematic tree.
    #[error(
        "{tip_setting}: link '{tip}' is not below {root_setting} link '{root}' in the \
         kinematic tree (the links from '{tip}' up to the tree's root: {path})"
    )]
    TipNotBelowRoot {
        /// Requested chain root.
        root: String,
        /// Requested chain tip.
        tip: String,
        /// The setting that named the root (`base_frame`, `base_link`, `chain root`).
        root_setting: &'static str,
        /// The setting that named the tip (`ee_frame`, `tip_link`, `chain tip`).
        tip_setting: &'static str,
        /// The links above the tip, tip first.
        path: String,
    },
    /// A link is the child of more than one joint (the URDF is not a tree).
    #[error("link '{link}' is the child of two joints ('{first}' and '{second}')")]
    TwoParents {
        /// The link.
        link: String,
        /// One joint naming it as child.
        first: String,
        /// The other one.
        second: String,
    },
    /// A joint names a parent or child link that does not exist.
    #[error("joint '{joint}' refers to link '{link}', which the model does not define")]
    DanglingJoint {
        /// The joint.
        joint: String,
        /// The missing link.
        link: String,
    },
    /// A movable joint has a zero, non-finite or non-unit axis.
    #[error("joint '{joint}': axis [{x} {y} {z}] {reason}")]
    InvalidAxis {
        /// The joint.
        joint: String,
        /// Axis x component as written.
        x: f64,
        /// Axis y component as written.
        y: f64,
        /// Axis z component as written.
        z: f64,
        /// Why it was rejected.
        reason: &'static str,
    },
    /// A revolute or prismatic joint without a `<limit>` element (urdfdom rejects these too).
    #[error("joint '{joint}' is {kind} but has no <limit> element (URDF requires one)")]
    MissingLimit {
        /// The joint.
        joint: String,
        /// "revolute" or "prismatic".
        kind: &'static str,
    },
    /// Limits that cannot be used (lower > upper, negative velocity, NaN).
    #[error("joint '{joint}': invalid limit: {reason}")]
    InvalidLimit {
        /// The joint.
        joint: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A non-finite number in a joint origin.
    #[error("joint '{joint}': origin contains a non-finite number")]
    NonFiniteOrigin {
        /// The joint.
        joint: String,
    },
    /// A joint type the chain cannot represent (floating, planar, spherical).
    #[error("joint '{joint}' has type {kind}, which a serial chain cannot represent")]
    UnsupportedJoint {
        /// The joint.
        joint: String,
        /// Its URDF type.
        kind: String,
    },
    /// A robot config (YAML) file that cannot be used.
    #[error("robot config {path}: {reason}")]
    Config {
        /// The config file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// A collision shape that cannot be used: a zero, negative or non-finite size,
    /// the wrong number of size values, a non-finite pose, or a shape not allowed there.
    #[error("{owner}: invalid {field}: {reason}")]
    InvalidShape {
        /// What the shape belongs to, e.g. `link 'left_arm_elbow_pitch' <collision> 1`
        /// or `obstacle 'table'`.
        owner: String,
        /// The offending field (`size`, `origin`, `pose`, `shape`, `name`, `frame`).
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// A collision setting (robot config or SRDF) names a link the URDF does not define.
    #[error("{setting} names link '{link}', which the URDF does not define")]
    UnknownCollisionLink {
        /// Where the name was found, e.g. `disabled_collision_pairs[2]`.
        setting: String,
        /// The unknown link name.
        link: String,
    },
    /// A `<mesh>` collision element whose file cannot be found or read, or whose
    /// vertices make no convex hull.
    #[error(
        "link '{link}': collision mesh '{uri}': {reason} (robot config: give the link a \
         primitive in collision_replacements, or set collision_skip_missing_meshes: true)"
    )]
    Mesh {
        /// The link the mesh belongs to.
        link: String,
        /// The `<mesh filename>` as written.
        uri: String,
        /// What was tried and why it failed: the resolved path, or the
        /// `ROS_PACKAGE_PATH` folders searched for the package.
        reason: String,
    },
    /// An SRDF document that cannot be read.
    #[error("SRDF: {0}")]
    Srdf(String),
}
