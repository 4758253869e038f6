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
}
