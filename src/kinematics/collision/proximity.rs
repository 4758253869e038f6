//! Results of a distance pass: one entry per close pair, and the all-pairs summary.

use nalgebra::Vector3;

use crate::model::{CollisionModel, Obstacle};

/// Which two shapes a [`Proximity`] is about. Indices are into
/// [`CollisionModel::bodies`] and into the obstacle slice of the call.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PairKind {
    /// Two robot bodies (`body_a < body_b`); shape a is `body_a`.
    SelfCollision {
        /// First body.
        body_a: usize,
        /// Second body.
        body_b: usize,
    },
    /// A robot body (shape a) and a scene obstacle (shape b).
    Obstacle {
        /// The robot body.
        body: usize,
        /// The obstacle.
        obstacle: usize,
    },
}

/// Two shapes within the detection distance, in the base frame (m).
///
/// `distance` is signed: positive when apart, zero when touching, negative when
/// they overlap (minus the penetration depth). `normal` is the unit vector from
/// shape a toward shape b along which the distance is measured
/// (`point_b − point_a = distance · normal`), so `normal` keeps pointing the way
/// a must not move while they overlap. The distance's rate is `ḋ = row · v` with
/// the row from [`crate::kinematics::CollisionWorkspace::damper_row`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Proximity {
    /// The pair.
    pub pair: PairKind,
    /// Signed distance (m).
    pub distance: f64,
    /// Witness point on shape a, base frame (m).
    pub point_a: Vector3<f64>,
    /// Witness point on shape b, base frame (m).
    pub point_b: Vector3<f64>,
    /// Unit normal from a toward b, base frame.
    pub normal: Vector3<f64>,
}

impl Proximity {
    /// The names of the two shapes: the bodies' links, or the link and the
    /// obstacle's name (`"?"` for an index the arguments do not have).
    pub fn names<'a>(
        &self,
        model: &'a CollisionModel,
        obstacles: &'a [Obstacle],
    ) -> (&'a str, &'a str) {
        let link = |i: usize| model.bodies().get(i).map_or("?", |b| b.link());
        match self.pair {
            PairKind::SelfCollision { body_a, body_b } => (link(body_a), link(body_b)),
            PairKind::Obstacle { body, obstacle } => (
                link(body),
                obstacles.get(obstacle).map_or("?", Obstacle::name),
            ),
        }
    }
}

/// Exact distances over every checked pair (no detection cut-off), for the simulator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clearance {
    /// The smallest signed distance over all pairs (m); `+∞` when there is no pair.
    pub min_distance: f64,
    /// The pair at `min_distance`.
    pub closest: Option<PairKind>,
    /// How many pairs touch or overlap (signed distance ≤ 0).
    pub colliding: usize,
}

impl Clearance {
    /// Whether any pair touches or overlaps.
    pub fn is_colliding(&self) -> bool {
        self.colliding > 0
    }
}
