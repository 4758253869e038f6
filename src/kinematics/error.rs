//! Errors of kinematics calls: wrong sizes and bad numbers, never panics.

/// What was wrong with the input of a kinematics call.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum KinematicsError {
    /// A vector has the wrong length.
    #[error("{what} has {given} values, the chain needs {required}")]
    SizeMismatch {
        /// Which argument.
        what: &'static str,
        /// Its length.
        given: usize,
        /// The expected length.
        required: usize,
    },
    /// A joint position is NaN or infinite.
    #[error("joint '{joint}' position is {value}")]
    NonFinite {
        /// The joint's name.
        joint: String,
        /// The value.
        value: f64,
    },
    /// The workspace was allocated for a different chain.
    #[error("the workspace was made for another chain (chain {expected} vs workspace {found})")]
    WorkspaceMismatch {
        /// The chain's identity.
        expected: u64,
        /// The workspace's.
        found: u64,
    },
    /// A collision workspace used with another collision model.
    #[error(
        "the collision workspace was made for another collision model (model {expected} vs workspace {found})"
    )]
    CollisionModelMismatch {
        /// The model's identity.
        expected: u64,
        /// The workspace's.
        found: u64,
    },
    /// A distance argument that is negative, NaN or infinite.
    #[error("{what} is {value}; it must be a non-negative finite number (m)")]
    InvalidDistance {
        /// Which argument.
        what: &'static str,
        /// The value.
        value: f64,
    },
}
