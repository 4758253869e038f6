//! [`SimError`]: why the simulator cannot start a trial or a world.

/// Why a simulated robot (and so a trial or a world) cannot be set up.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// The start configuration has another length than the chain has joints.
    #[error("start configuration: {given} joint positions given, the chain has {required} joints")]
    StartLength {
        /// Positions given.
        given: usize,
        /// Joints of the chain.
        required: usize,
    },
    /// A start joint position is NaN or infinite.
    #[error("start configuration: joint {index} (chain order) position {value} is not finite")]
    NonFiniteStart {
        /// The joint's index in chain order.
        index: usize,
        /// The value given.
        value: f64,
    },
    /// A joint's limits are NaN or have `lower > upper`.
    #[error("joint {index} (chain order): limits [{lower}, {upper}] are not an interval")]
    InvalidLimits {
        /// The joint's index in chain order.
        index: usize,
        /// Its lower limit.
        lower: f64,
        /// Its upper limit.
        upper: f64,
    },
}
