//! Passive joints: the movable URDF joints outside the controlled chain that carry
//! collision bodies (a head's pan and tilt, gripper fingers past the tip, a second arm,
//! a torso not in the chain), and the frames they move.

use nalgebra::IsometryMatrix3;

use super::collision_model::Attachment;
use crate::model::joint::Joint;

/// A URDF `<mimic>`: the joint's position is `multiplier · q_joint + offset`.
#[derive(Debug, Clone, PartialEq)]
pub struct Mimic {
    /// The joint followed (a chain joint or another passive joint).
    pub joint: String,
    /// Multiplier (1 when not written).
    pub multiplier: f64,
    /// Offset (rad or m; 0 when not written).
    pub offset: f64,
}

/// Where a mimic joint's position comes from, after following mimics of mimics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum MimicSource {
    /// Chain joint `k` (the controller's `q`).
    Chain(usize),
    /// Passive joint `i` (not itself a mimic).
    Passive(usize),
}

/// A movable joint outside the controlled chain that moves collision bodies. Its
/// position is not a decision variable: the controller takes it as measured (from
/// `joint_states`), and what it carries as moving with the robot.
#[derive(Debug, Clone)]
pub struct PassiveJoint {
    /// The joint as URDF has it (placement: its `<origin>`).
    pub(crate) joint: Joint,
    pub(crate) mimic: Option<Mimic>,
    /// `(source, multiplier, offset)` of a mimic, resolved to a joint that is not one.
    pub(crate) follows: Option<(MimicSource, f64, f64)>,
}

impl PassiveJoint {
    /// The joint: name, kind, axis (its frame), limits (rad or m).
    pub fn joint(&self) -> &Joint {
        &self.joint
    }

    /// The URDF joint name.
    pub fn name(&self) -> &str {
        self.joint.name()
    }

    /// The URDF `<mimic>`, if the joint follows another.
    pub fn mimic(&self) -> Option<&Mimic> {
        self.mimic.as_ref()
    }

    /// The position assumed until one is measured: 0, clamped into the limits (rad or m).
    pub fn default_position(&self) -> f64 {
        self.clamp(0.0)
    }

    /// `q` clamped into the limits (unchanged for a continuous joint).
    pub fn clamp(&self, q: f64) -> f64 {
        self.joint.position_limits().map_or(q, |l| l.clamp(q))
    }
}

/// What a passive frame hangs from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum FrameParent {
    /// The frame of the bodies' [`Attachment`] (the chain root or a segment).
    Attachment(Attachment),
    /// Another passive frame.
    Frame(usize),
}

/// The frame of a link reached across a passive joint:
/// `parent_T_frame = pre · motion(sign · q_joint) · post` (`post` is the inverse origin
/// when the tree walk crosses the joint from child to parent).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PassiveFrame {
    pub(crate) parent: FrameParent,
    pub(crate) pre: IsometryMatrix3<f64>,
    pub(crate) joint: usize,
    pub(crate) sign: f64,
    pub(crate) post: IsometryMatrix3<f64>,
}
