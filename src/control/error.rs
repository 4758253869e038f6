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
        /// ", did you mean '...'?" or empty.
        hint: String,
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
    pub(crate) fn invalid(name: &str, reason: impl Into<String>) -> Self {
        Self::InvalidParameter {
            name: name.to_owned(),
            reason: reason.into(),
        }
    }
}
