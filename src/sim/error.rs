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
    /// A head joint that is not a movable joint of the camera's chain.
    #[error(
        "head joint '{joint}' is not a movable joint between the base and the camera frame \
         '{camera}' (movable joints there: {found})"
    )]
    HeadJoint {
        /// The joint named.
        joint: String,
        /// The camera frame.
        camera: String,
        /// The chain's movable joints.
        found: String,
    },
    /// A camera frame the URDF does not have.
    #[error("camera frame '{frame}' is not a link of the URDF{hint}")]
    UnknownCameraFrame {
        /// The frame named.
        frame: String,
        /// ` (did you mean '…'?)` or empty.
        hint: String,
    },
    /// The collision model's meshes cannot be made exact triangle meshes (the ground
    /// truth of [`crate::sim::run_trial_with_collision`]).
    #[error("ground truth: {0}")]
    ExactMeshes(String),
}
