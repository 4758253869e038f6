//! Helpers shared by the kinematics test files: the chains under test and
//! seeded random configurations inside and outside the joint limits.
#![allow(dead_code)] // each test file uses a different part of this module

use std::f64::consts::PI;
use std::path::PathBuf;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use whole_body_servo::model::{Chain, RobotModel};

/// A chain of one of the test models.
#[derive(Debug, Clone, Copy)]
pub struct ChainCase {
    /// Short name used in failure messages.
    pub name: &'static str,
    /// URDF path relative to the crate root.
    pub urdf: &'static str,
    /// Root link.
    pub root: &'static str,
    /// Tip link.
    pub tip: &'static str,
    /// Expected number of movable joints.
    pub dof: usize,
}

impl ChainCase {
    /// Absolute path of the URDF.
    pub fn urdf_path(&self) -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(self.urdf)
    }

    /// The URDF text.
    pub fn urdf_text(&self) -> String {
        std::fs::read_to_string(self.urdf_path())
            .unwrap_or_else(|e| panic!("{}: cannot read {}: {e}", self.name, self.urdf))
    }

    /// The chain, parsed by our own URDF code.
    pub fn chain(&self) -> Chain {
        let model = RobotModel::from_urdf_file(self.urdf_path())
            .unwrap_or_else(|e| panic!("{}: {e}", self.name));
        let chain = model
            .chain(self.root, self.tip)
            .unwrap_or_else(|e| panic!("{}: {e}", self.name));
        assert_eq!(chain.dof(), self.dof, "{}: degrees of freedom", self.name);
        chain
    }
}

/// MBot's arm alone, from its mounting link.
pub const MBOT_ARM: ChainCase = ChainCase {
    name: "mbot arm",
    urdf: "robots/mbot.urdf",
    root: "left_arm_base_link",
    tip: "left_arm_virtual_endeffector",
    dof: 7,
};

/// MBot's controller chain: base (floor level) to the end effector.
pub const MBOT_BASE: ChainCase = ChainCase {
    name: "mbot base",
    urdf: "robots/mbot.urdf",
    root: "base_link",
    tip: "left_arm_virtual_endeffector",
    dof: 7,
};

/// UR5 (6 revolute joints), example-robot-data.
pub const UR5: ChainCase = ChainCase {
    name: "ur5",
    urdf: "tests/models/ur5_robot.urdf",
    root: "world",
    tip: "tool0",
    dof: 6,
};

/// Franka Panda (7 revolute joints), example-robot-data.
pub const PANDA: ChainCase = ChainCase {
    name: "panda",
    urdf: "tests/models/panda.urdf",
    root: "panda_link0",
    tip: "panda_hand_tcp",
    dof: 7,
};

/// PR2 right arm from the base: prismatic torso lift, 5 revolute and 2
/// continuous joints, example-robot-data.
pub const PR2: ChainCase = ChainCase {
    name: "pr2 right arm",
    urdf: "tests/models/pr2.urdf",
    root: "base_footprint",
    tip: "r_gripper_tool_frame",
    dof: 8,
};

/// Synthetic chain with oblique axes, rotated origins and a rotated tip
/// (every FK code path; the arms above have axis-aligned joints only).
pub const OBLIQUE: ChainCase = ChainCase {
    name: "oblique",
    urdf: "tests/models/oblique.urdf",
    root: "base",
    tip: "tool",
    dof: 8,
};

/// Every chain the kinematics are checked on.
pub const ALL_CHAINS: [ChainCase; 6] = [MBOT_ARM, MBOT_BASE, UR5, PANDA, PR2, OBLIQUE];

/// `count` seeded configurations of `chain`: the first half inside the joint
/// limits, the second half with every joint outside them (within a band of
/// half the range on either side, i.e. up to twice the range overall).
/// Continuous joints take values in [−π, π] for the first half and [−2π, 2π]
/// for the second.
pub fn configurations(chain: &Chain, count: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let limits = chain.position_limits();
    (0..count)
        .map(|k| {
            let inside = k < count / 2;
            limits
                .iter()
                .map(|l| {
                    if !l.lower.is_finite() || !l.upper.is_finite() {
                        let bound = if inside { PI } else { 2.0 * PI };
                        return rng.random_range(-bound..=bound);
                    }
                    if inside {
                        return rng.random_range(l.lower..=l.upper);
                    }
                    let band = 0.5 * (l.upper - l.lower);
                    let offset = rng.random_range(1e-9..=band.max(1e-9));
                    if rng.random_bool(0.5) {
                        l.lower - offset
                    } else {
                        l.upper + offset
                    }
                })
                .collect()
        })
        .collect()
}

/// Largest absolute element-wise difference.
pub fn max_abs_diff<'a>(
    a: impl IntoIterator<Item = &'a f64>,
    b: impl IntoIterator<Item = &'a f64>,
) -> f64 {
    a.into_iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}
