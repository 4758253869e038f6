//! Errors of the controller's set-up: bad parameters, bad parameter files, solver set-up.
//!
//! A control tick never returns these: its problems are a [`super::TickStatus`]
//! with a zero command.

use std::path::PathBuf;

use crate::kinematics::KinematicsError;
use crate::model::ModelError;

/// What was wrong while loading parameters or building a [`super::Controller`].
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ControlError {
    /// A parameter has a value outside its allowed range.
    #[error("parameter '{name}': {reason}")]
    InvalidParameter {
        /// The parameter's key (as in the YAML file).
        name: String,
        /// What is wrong and what is allowed.
        reason: String,
    },
    /// A per-joint or per-axis list has the wrong number of entries.
    #[error("parameter '{name}' has {given} values, {required} are needed ({what})")]
    WrongLength {
        /// The parameter's key.
        name: String,
        /// How many values it has.
        given: usize,
        /// How many it needs.
        required: usize,
        /// What the entries stand for.
        what: String,
    },
    /// A key in a parameter file that no layer knows (probably a typo).
    #[error("unknown parameter key '{key}'{hint}")]
    UnknownKey {
        /// The key as written.
        key: String,
        /// " (did you mean '...'?)" or empty.
        hint: String,
    },
    /// A per-joint parameter names a joint the controlled chain does not have.
    #[error("parameter '{parameter}' names joint '{joint}'{hint}, which is not in {chain}")]
    UnknownJoint {
        /// The parameter's key.
        parameter: String,
        /// The joint name as written.
        joint: String,
        /// " (did you mean '...'?)" with the closest joint, or empty.
        hint: String,
        /// The chain and every joint of it: `the chain root → tip; its joints: …`.
        chain: String,
    },
    /// A MoveIt-style `joint_limits.yaml` (`joint_limits_file`) that cannot be used.
    #[error("joint_limits_file {}: {reason}", path.display())]
    JointLimitsFile {
        /// The file.
        path: PathBuf,
        /// What is wrong with it (the joint and key, where one is at fault).
        reason: String,
    },
    /// The controller's parameters contradict the robot config loaded with them.
    #[error("parameter '{name}' contradicts the robot config {}: {reason}", robot_config.display())]
    RobotConfigConflict {
        /// The controller parameter's key (`base_kind`, `mode`).
        name: String,
        /// The robot config file.
        robot_config: PathBuf,
        /// The contradiction and how to resolve it.
        reason: String,
    },
    /// The parameter file is not valid YAML or a value has the wrong type.
    #[error("parameter file {}: {reason}", path.as_ref().map_or_else(|| "<string>".to_owned(), |p| p.display().to_string()))]
    Yaml {
        /// The file, when read from one.
        path: Option<PathBuf>,
        /// The parser's message.
        reason: String,
    },
    /// The parameter file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The robot model named by the parameters could not be loaded.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// Kinematics rejected the chain or a configuration.
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    /// Clarabel refused the problem or its settings at construction.
    #[error("cannot set up the Clarabel solver: {0}")]
    Solver(String),
}

impl ControlError {
    /// The parameter key this error is about, when it is about one (for a report that
    /// groups problems by parameter).
    pub fn parameter(&self) -> Option<&str> {
        match self {
            Self::InvalidParameter { name, .. }
            | Self::WrongLength { name, .. }
            | Self::RobotConfigConflict { name, .. } => Some(name),
            Self::UnknownKey { key, .. } => Some(key),
            Self::UnknownJoint { parameter, .. } => Some(parameter),
            Self::JointLimitsFile { .. } => Some("joint_limits_file"),
            _ => None,
        }
    }

    pub(crate) fn invalid(name: &str, reason: impl Into<String>) -> Self {
        Self::InvalidParameter {
            name: name.to_owned(),
            reason: reason.into(),
        }
    }
}

/// Something a parameter file asks for that the loader accepted but that is probably
/// not what was meant (e.g. a limit margin that leaves a joint little room): the
/// parameters are used, and the caller reports the warning (the node logs it).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("parameter '{parameter}': {message}")]
pub struct ParamWarning {
    /// The parameter's key.
    pub parameter: String,
    /// What was noticed, naming the joint.
    pub message: String,
}

/// One finding of [`super::ControlConfig::check`]: an error (the parameters cannot be
/// used) or a warning.
#[derive(Debug, thiserror::Error)]
pub enum Problem {
    /// The parameters cannot be used as written.
    #[error("error: {0}")]
    Error(ControlError),
    /// They can, but probably not as meant.
    #[error("warning: {0}")]
    Warning(ParamWarning),
}

impl Problem {
    /// Whether this is an error (not a warning).
    pub fn is_error(&self) -> bool {
        matches!(self, Self::Error(_))
    }
}
