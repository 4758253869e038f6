//! The immutable serial kinematic chain between two links of a robot model.

use std::sync::atomic::{AtomicU64, Ordering};

use nalgebra::IsometryMatrix3;

use super::joint::{Joint, JointKind, PositionLimits};

static NEXT_CHAIN_ID: AtomicU64 = AtomicU64::new(1);

/// A serial chain of movable joints from a root link to a tip link.
///
/// Built once (from a URDF by [`crate::model::RobotModel::chain`]) and never
/// changed; per-call data lives in a [`crate::kinematics::ChainWorkspace`].
/// Fixed joints are merged into the placements of the movable joints that follow
/// them, and the fixed transforms after the last movable joint into
/// [`Chain::tip_placement`].
#[derive(Debug, Clone)]
pub struct Chain {
    pub(crate) id: u64,
    pub(crate) root: String,
    pub(crate) tip: String,
    pub(crate) joints: Vec<Joint>,
    pub(crate) tip_placement: IsometryMatrix3<f64>,
    pub(crate) segment_count: usize,
}

impl Chain {
    pub(crate) fn new(
        root: String,
        tip: String,
        joints: Vec<Joint>,
        tip_placement: IsometryMatrix3<f64>,
        segment_count: usize,
    ) -> Self {
        Self {
            id: NEXT_CHAIN_ID.fetch_add(1, Ordering::Relaxed),
            root,
            tip,
            joints,
            tip_placement,
            segment_count,
        }
    }

    /// Identity used by workspaces to check they were made for this chain.
    pub(crate) fn id(&self) -> u64 {
        self.id
    }

    /// Name of the root link: the frame FK poses and Jacobians are expressed in.
    pub fn root(&self) -> &str {
        &self.root
    }

    /// Name of the tip link: the frame whose pose FK returns.
    pub fn tip(&self) -> &str {
        &self.tip
    }

    /// Number of movable joints (the chain's degrees of freedom).
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Number of URDF joints (fixed ones included) between root and tip.
    pub fn segment_count(&self) -> usize {
        self.segment_count
    }

    /// The movable joints, root first.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// The movable joints' names, root first (the order of `q` everywhere).
    pub fn joint_names(&self) -> impl ExactSizeIterator<Item = &str> + '_ {
        self.joints.iter().map(|j| j.name.as_str())
    }

    /// Index of a movable joint by name.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Fixed transform from the last movable joint's frame (or the root, for a
    /// chain without movable joints) to the tip link.
    pub fn tip_placement(&self) -> &IsometryMatrix3<f64> {
        &self.tip_placement
    }

    /// Position limits of each joint (rad or m); continuous joints get `(-inf, inf)`.
    pub fn position_limits(&self) -> Vec<PositionLimits> {
        self.joints
            .iter()
            .map(|j| {
                j.position_limits.unwrap_or(PositionLimits {
                    lower: f64::NEG_INFINITY,
                    upper: f64::INFINITY,
                })
            })
            .collect()
    }

    /// Moves each continuous joint's entry of `q` (rad) by whole turns to the one within π
    /// of `reference`'s (`reference + wrap(q − reference)`), so that a target planned in
    /// `[−π, π]` is reached the short way from a joint measured at, say, 2π + 0.1;
    /// the other joints' entries are left as they are.
    pub fn unwrap_toward(&self, q: &mut [f64], reference: &[f64]) {
        for ((qi, r), joint) in q.iter_mut().zip(reference).zip(&self.joints) {
            if joint.kind == JointKind::Continuous {
                *qi = r + super::joint::wrap_angle(*qi - r);
            }
        }
    }

    /// Whether any joint is continuous (no position limits, positions modulo a turn).
    pub fn has_continuous_joints(&self) -> bool {
        self.joints.iter().any(|j| j.kind == JointKind::Continuous)
    }

    /// Whether every joint is revolute or continuous (no prismatic joints).
    pub fn is_all_rotational(&self) -> bool {
        self.joints.iter().all(|j| j.kind != JointKind::Prismatic)
    }

    /// The same chain with `offsets[i]` (rad or m) added to joint `i`'s zero:
    /// `fk(chain_with_offsets, q) == fk(chain, q + offsets)`. Used to model an
    /// encoder calibration error.
    ///
    /// Returns `None` when `offsets` does not have one value per joint or holds a non-finite value.
    pub fn with_joint_offsets(&self, offsets: &[f64]) -> Option<Chain> {
        if offsets.len() != self.dof() || offsets.iter().any(|o| !o.is_finite()) {
            return None;
        }
        let joints = self
            .joints
            .iter()
            .zip(offsets)
            .map(|(j, &o)| {
                let mut j = j.clone();
                j.placement *= crate::kinematics::joint_motion(j.kind, &j.axis, o);
                if let Some(l) = j.position_limits.as_mut() {
                    l.lower -= o;
                    l.upper -= o;
                }
                j
            })
            .collect();
        Some(Chain::new(
            self.root.clone(),
            self.tip.clone(),
            joints,
            self.tip_placement,
            self.segment_count,
        ))
    }
}
