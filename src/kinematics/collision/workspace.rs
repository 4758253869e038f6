//! The per-call collision data of a [`CollisionModel`]: body poses, close pairs and
//! their damper rows, all in buffers allocated once.

use nalgebra::{IsometryMatrix3, Vector3};
use parry3d_f64::math::Pose;
use parry3d_f64::query::Contact;

use super::bounding_box::{OrientedBox, SKIP_MARGIN};
use super::primitive::{Primitive, contact, farther_than, to_vector3};
use super::proximity::{Clearance, PairKind, Proximity};
use crate::kinematics::forward::{joint_motion, update_frames};
use crate::kinematics::{ChainWorkspace, KinematicsError};
use crate::model::{
    Attachment, BaseKind, CollisionModel, FrameParent, JointKind, MimicSource, Obstacle,
};

/// A robot body placed at the current `q`.
#[derive(Debug, Clone, Copy)]
struct PlacedBody {
    /// `base_T_shape` in parry's convention.
    pose: Pose,
    /// The centre of the shape's bounding sphere, base frame (m): the origin of its frame
    /// for a primitive.
    centre: Vector3<f64>,
    /// The box around the shape, base frame (every body is bounded).
    bounds: Option<OrientedBox>,
}

/// Pre-allocated data for distance passes over one [`CollisionModel`]
/// (Pinocchio's `GeometryData`). Make one with [`CollisionWorkspace::new`] and
/// reuse it: a pass allocates nothing while the scene has at most the
/// `obstacle_capacity` given at construction (beyond that, the result buffers
/// grow once) and no two boxes or cylinders overlap (parry's EPA, which measures
/// such a penetration, allocates).
///
/// Accuracy: distances and witness points are exact to rounding between boxes,
/// spheres, planes and mesh hulls (polytopes, as boxes); with a cylinder, parry's GJK stops within ~1e-8 m of the
/// distance, leaving witness points up to ~1e-5 m off along a curved rim and the
/// rows good to ~1e-4 (m/s per unit of `v`), a little worse where a box edge lies
/// along a cylinder's side.
///
/// Bodies below passive joints ([`CollisionModel::passive_joints`]) are placed at the
/// positions last given to [`Self::set_passive_positions`] (each joint's default until
/// then); mimic joints follow their joint, a chain joint's at the pass's `q`. The decision
/// variables do not move a passive joint: such a body moves with the segment it hangs
/// from, and its rows act through that segment's joints only.
///
/// Decision velocities, the columns of every damper row, are
/// `v = [q̇ (chain order, rad/s or m/s); base]` with `base` = `[ḃx, ḃy, ḃθ]`
/// (omnidirectional), `[ḃx, ḃθ]` (differential) or nothing (arm only): the base
/// frame's velocity in itself (m/s, rad/s), as in
/// [`crate::kinematics::ExtendedJacobian`]. Everything is in the base frame
/// (the chain root, REP 103).
///
/// The row of a pair with witness points `p_a`, `p_b` and normal `n` is
/// `r = nᵀ (J_b(p_b) − J_a(p_a))`, so that the signed distance changes at
/// `ḋ = r·v`. A point carried by segment `k` has the arm Jacobian
/// `Σ_{j ≤ k} z_j × (p − o_j)` (revolute, continuous) or `z_j` (prismatic), with
/// joint `j`'s axis `z_j` through `o_j`; a body on the root has none. An obstacle
/// is fixed in the world, so the robot point also moves by the base velocity
/// `[ḃx − ḃθ p_y, ḃy + ḃθ p_x, 0]`, and the base columns of a body–obstacle row
/// are `−nᵀ` times that; in self-collision rows the base motion cancels (zeros).
#[derive(Debug, Clone)]
pub struct CollisionWorkspace {
    model_id: u64,
    base: BaseKind,
    columns: usize,
    chain_ws: ChainWorkspace,
    /// `root_T_segment_k`: the child link frame of chain joint k.
    segment_frames: Vec<IsometryMatrix3<f64>>,
    primitives: Vec<Primitive>,
    bounding_radii: Vec<f64>,
    /// The centre of each body's bounding sphere in its own frame, when not its origin.
    sphere_offsets: Vec<Option<Vector3<f64>>>,
    /// Each passive joint's position (rad or m; mimic joints filled at each pass).
    passive_q: Vec<f64>,
    /// `root_T_frame` of each passive frame at the last pass, and whether a joint at
    /// a position other than 0 lies on its way (otherwise a body's placement at 0 is used).
    frame_poses: Vec<IsometryMatrix3<f64>>,
    frame_moved: Vec<bool>,
    body_poses: Vec<IsometryMatrix3<f64>>,
    placed: Vec<PlacedBody>,
    proximities: Vec<Proximity>,
    /// Row-major, `columns` values per proximity.
    rows: Vec<f64>,
}

/// Whether two bounded shapes are shown farther apart than `reach` (m) by their boxes
/// ([`OrientedBox::gap_to`], with [`SKIP_MARGIN`]): such a pair needs no GJK.
fn boxes_apart(a: &Option<OrientedBox>, b: &Option<OrientedBox>, reach: f64) -> bool {
    match (a, b) {
        (Some(a), Some(b)) => a.gap_to(b) > reach + SKIP_MARGIN,
        _ => false,
    }
}

/// An obstacle placed for one pass: its parry shape and pose, and what the pruning
/// tests need (its box, centre, bounding radius, and a plane's normal).
struct PlacedObstacle {
    primitive: Primitive,
    pose: Pose,
    bounds: Option<OrientedBox>,
    centre: Vector3<f64>,
    plane_normal: Vector3<f64>,
    radius: f64,
}

impl PlacedObstacle {
    /// `obstacle` at `base_t_obstacle` (base frame).
    fn new(obstacle: &Obstacle, base_t_obstacle: &IsometryMatrix3<f64>) -> Self {
        let primitive = Primitive::of(obstacle.shape());
        Self {
            pose: primitive.parry_pose(base_t_obstacle),
            primitive,
            bounds: OrientedBox::around(obstacle.shape(), base_t_obstacle),
            centre: base_t_obstacle.translation.vector,
            plane_normal: base_t_obstacle.rotation.matrix().column(2).into_owned(),
            radius: obstacle.shape().bounding_radius(),
        }
    }
}

/// How far a pass looks.
#[derive(Debug, Clone, Copy)]
enum Reach {
    /// Pairs whose distance is at most this (m); bounding spheres, then bounding
    /// boxes ([`OrientedBox`]), prune the rest.
    Within(f64),
    /// Every pair, exactly.
    All,
}

impl CollisionWorkspace {
    /// Allocates the buffers for `model`, with rows laid out for `base`, and room
    /// for every self-collision pair plus every body against up to
    /// `obstacle_capacity` obstacles.
    pub fn new(model: &CollisionModel, base: BaseKind, obstacle_capacity: usize) -> Self {
        let chain = model.chain();
        let bodies = model.bodies();
        let columns = chain.dof() + base.dof();
        let capacity = model.self_collision_pairs().len() + bodies.len() * obstacle_capacity;
        Self {
            model_id: model.id(),
            base,
            columns,
            chain_ws: ChainWorkspace::new(chain),
            segment_frames: vec![IsometryMatrix3::identity(); chain.dof()],
            primitives: bodies.iter().map(|b| Primitive::of(b.shape())).collect(),
            bounding_radii: bodies
                .iter()
                .map(|b| b.shape().bounding_sphere().1)
                .collect(),
            sphere_offsets: bodies
                .iter()
                .map(|b| Some(b.shape().bounding_sphere().0).filter(|c| *c != Vector3::zeros()))
                .collect(),
            passive_q: model.default_passive_positions(),
            frame_poses: vec![IsometryMatrix3::identity(); model.passive_frames().len()],
            frame_moved: vec![false; model.passive_frames().len()],
            body_poses: vec![IsometryMatrix3::identity(); bodies.len()],
            placed: vec![
                PlacedBody {
                    pose: Pose::IDENTITY,
                    centre: Vector3::zeros(),
                    bounds: None,
                };
                bodies.len()
            ],
            proximities: Vec::with_capacity(capacity),
            rows: Vec::with_capacity(capacity * columns),
        }
    }

    /// Sets the passive joints' positions (rad or m, one per
    /// [`CollisionModel::passive_joints`] entry, in that order), used by every pass from
    /// now on; each is clamped into its joint's limits, and a mimic joint's entry is
    /// ignored (it follows its joint). Errors, leaving the positions unchanged, when the
    /// length is wrong, a value is not finite, or the workspace was made for another model.
    /// Allocates nothing.
    pub fn set_passive_positions(
        &mut self,
        model: &CollisionModel,
        positions: &[f64],
    ) -> Result<(), KinematicsError> {
        self.check_model(model)?;
        let joints = model.passive_joints();
        if positions.len() != joints.len() {
            return Err(KinematicsError::SizeMismatch {
                what: "passive joint positions",
                given: positions.len(),
                required: joints.len(),
            });
        }
        if let Some((j, &value)) = joints
            .iter()
            .zip(positions)
            .find(|(j, q)| j.mimic().is_none() && !q.is_finite())
        {
            return Err(KinematicsError::NonFinite {
                joint: j.name().to_owned(),
                value,
            });
        }
        for ((slot, j), &q) in self.passive_q.iter_mut().zip(joints).zip(positions) {
            if j.mimic().is_none() {
                *slot = j.clamp(q);
            }
        }
        Ok(())
    }

    /// An error unless the workspace was made for `model`.
    fn check_model(&self, model: &CollisionModel) -> Result<(), KinematicsError> {
        if self.model_id == model.id() {
            Ok(())
        } else {
            Err(KinematicsError::CollisionModelMismatch {
                expected: model.id(),
                found: self.model_id,
            })
        }
    }

    /// The passive joints' positions the passes use (after clamping; mimic joints as of
    /// the last pass), rad or m.
    pub fn passive_positions(&self) -> &[f64] {
        &self.passive_q
    }

    /// The base kind the rows' base columns are laid out for.
    pub fn base(&self) -> BaseKind {
        self.base
    }

    /// Length of every damper row: arm joints plus base velocities.
    pub fn columns(&self) -> usize {
        self.columns
    }

    /// Places the bodies at `q` and finds every self-collision pair and every
    /// (body, obstacle) pair whose signed distance is at most
    /// `detection_distance` (m), with witness points, normal and damper row
    /// (see the type's documentation). Overlapping pairs are always reported,
    /// with a negative distance. Allocates nothing (see [`CollisionWorkspace`]).
    ///
    /// `obstacles` are posed in the base frame; [`PairKind::Obstacle`] indexes
    /// into this slice. Errors when `q` does not fit the chain, the workspace was
    /// made for another model, or `detection_distance` is negative or not finite.
    pub fn compute_proximities(
        &mut self,
        model: &CollisionModel,
        q: &[f64],
        obstacles: &[Obstacle],
        detection_distance: f64,
    ) -> Result<&[Proximity], KinematicsError> {
        if !(detection_distance.is_finite() && detection_distance >= 0.0) {
            return Err(KinematicsError::InvalidDistance {
                what: "collision detection distance",
                value: detection_distance,
            });
        }
        self.run(model, q, obstacles, Reach::Within(detection_distance))?;
        Ok(&self.proximities)
    }

    /// The exact signed distance of every checked pair (self-collision pairs and
    /// every body against every obstacle), with no detection cut-off: the
    /// simulator's ground truth — on a model whose meshes are exact
    /// ([`CollisionModel::with_exact_meshes`]), the distance to a mesh's triangles, and
    /// a shape wholly inside a closed mesh negative (as deep as its distance to the
    /// surface). The pairs are left in [`CollisionWorkspace::proximities`] (with their
    /// rows). Allocates when an exact mesh is in the model (parry's tree walks). Errors
    /// as [`CollisionWorkspace::compute_proximities`].
    pub fn compute_clearance(
        &mut self,
        model: &CollisionModel,
        q: &[f64],
        obstacles: &[Obstacle],
    ) -> Result<Clearance, KinematicsError> {
        self.run(model, q, obstacles, Reach::All)?;
        let mut clearance = Clearance {
            min_distance: f64::INFINITY,
            closest: None,
            colliding: 0,
        };
        for p in &self.proximities {
            if p.distance < clearance.min_distance {
                clearance.min_distance = p.distance;
                clearance.closest = Some(p.pair);
            }
            if p.distance <= 0.0 {
                clearance.colliding += 1;
            }
        }
        Ok(clearance)
    }

    /// Whether every checked pair at `q` is at least `clearance` (m) apart — the
    /// self-collision pairs only when `self_pairs` — stopping at the first that is not,
    /// with each obstacle at `moved_t_base · base_T_obstacle`: the scene seen from the
    /// base displaced to `moved` (a whole-body plan's base pose; identity: where it is).
    /// Touching or overlapping pairs never pass. Unlike the proximity passes it finds
    /// no witness points or rows (it leaves [`Self::proximities`] empty), so it is
    /// cheaper and allocates nothing even on overlapping shapes: the check for the IK
    /// posture planner's candidates, which may collide. Errors as
    /// [`CollisionWorkspace::compute_proximities`].
    pub fn is_clear(
        &mut self,
        model: &CollisionModel,
        q: &[f64],
        obstacles: &[Obstacle],
        moved_t_base: &IsometryMatrix3<f64>,
        clearance: f64,
        self_pairs: bool,
    ) -> Result<bool, KinematicsError> {
        if !(clearance.is_finite() && clearance >= 0.0) {
            return Err(KinematicsError::InvalidDistance {
                what: "clearance",
                value: clearance,
            });
        }
        self.check_model(model)?;
        self.chain_ws.check(model.chain(), q)?;
        self.place_bodies(model, q);
        self.proximities.clear();
        self.rows.clear();
        if self_pairs {
            for &[a, b] in model.self_collision_pairs() {
                if self.pair_beyond(a, b, clearance) {
                    continue;
                }
                if !farther_than(
                    &self.placed[a].pose,
                    &self.primitives[a],
                    &self.placed[b].pose,
                    &self.primitives[b],
                    clearance,
                ) {
                    return Ok(false);
                }
            }
        }
        for obstacle in obstacles {
            let placed_obstacle = PlacedObstacle::new(obstacle, &(moved_t_base * obstacle.pose()));
            for body in 0..self.placed.len() {
                if self.obstacle_beyond(body, &placed_obstacle, clearance) {
                    continue;
                }
                if !farther_than(
                    &self.placed[body].pose,
                    &self.primitives[body],
                    &placed_obstacle.pose,
                    &placed_obstacle.primitive,
                    clearance,
                ) {
                    return Ok(false);
                }
            }
        }
        Ok(true)
    }

    /// The pairs found by the last pass.
    pub fn proximities(&self) -> &[Proximity] {
        &self.proximities
    }

    /// The damper row of the last pass's proximity `i` ([`Self::columns`] values);
    /// empty when there is no such proximity.
    pub fn damper_row(&self, i: usize) -> &[f64] {
        self.rows
            .get(i * self.columns..(i + 1) * self.columns)
            .unwrap_or(&[])
    }

    /// Every proximity of the last pass with its damper row.
    pub fn damper_rows(&self) -> impl ExactSizeIterator<Item = (&Proximity, &[f64])> + '_ {
        self.proximities
            .iter()
            .enumerate()
            .map(|(i, p)| (p, self.damper_row(i)))
    }

    /// `base_T_shape` of every body at the last pass's `q` (the shape's own frame,
    /// see [`crate::model::CollisionShape`]), in [`CollisionModel::bodies`] order.
    pub fn body_poses(&self) -> &[IsometryMatrix3<f64>] {
        &self.body_poses
    }

    fn run(
        &mut self,
        model: &CollisionModel,
        q: &[f64],
        obstacles: &[Obstacle],
        reach: Reach,
    ) -> Result<(), KinematicsError> {
        self.check_model(model)?;
        let chain = model.chain();
        self.chain_ws.check(chain, q)?;
        self.place_bodies(model, q);
        self.proximities.clear();
        self.rows.clear();
        let prediction = match reach {
            Reach::Within(d) => d,
            Reach::All => f64::INFINITY,
        };

        for &[a, b] in model.self_collision_pairs() {
            if matches!(reach, Reach::Within(d) if self.pair_beyond(a, b, d)) {
                continue;
            }
            let found = contact(
                &self.placed[a].pose,
                &self.primitives[a],
                &self.placed[b].pose,
                &self.primitives[b],
                prediction,
            );
            if let Some(c) = found {
                self.push(
                    model,
                    PairKind::SelfCollision {
                        body_a: a,
                        body_b: b,
                    },
                    &c,
                );
            }
        }

        for (o, obstacle) in obstacles.iter().enumerate() {
            let placed_obstacle = PlacedObstacle::new(obstacle, obstacle.pose());
            for body in 0..self.placed.len() {
                if matches!(reach, Reach::Within(d) if self.obstacle_beyond(body, &placed_obstacle, d))
                {
                    continue;
                }
                let found = contact(
                    &self.placed[body].pose,
                    &self.primitives[body],
                    &placed_obstacle.pose,
                    &placed_obstacle.primitive,
                    prediction,
                );
                if let Some(c) = found {
                    self.push(model, PairKind::Obstacle { body, obstacle: o }, &c);
                }
            }
        }
        Ok(())
    }

    /// FK at `q` (already checked), then every segment frame and body pose.
    fn place_bodies(&mut self, model: &CollisionModel, q: &[f64]) {
        let chain = model.chain();
        update_frames(chain, &mut self.chain_ws, q);
        for (k, (joint, &qk)) in chain.joints().iter().zip(q).enumerate() {
            self.segment_frames[k] =
                self.chain_ws.joint_frames[k] * joint_motion(joint.kind(), joint.axis(), qk);
        }
        self.place_passive_frames(model, q);
        for (i, body) in model.bodies().iter().enumerate() {
            let pose = match body.frame() {
                Some(f) if self.frame_moved[f] => self.frame_poses[f] * body.carrier_t_shape(),
                // Every passive joint on the way at 0: the placement computed at 0.
                _ => match body.attachment() {
                    Attachment::Root => *body.placement(),
                    Attachment::Segment(k) => self.segment_frames[k] * body.placement(),
                },
            };
            self.body_poses[i] = pose;
            self.placed[i] = PlacedBody {
                pose: self.primitives[i].parry_pose(&pose),
                centre: match self.sphere_offsets[i] {
                    Some(c) => pose.translation.vector + pose.rotation * c,
                    None => pose.translation.vector,
                },
                bounds: OrientedBox::around(body.shape(), &pose),
            };
        }
    }

    /// The mimic joints' positions at `q`, then every passive frame (parents first).
    fn place_passive_frames(&mut self, model: &CollisionModel, q: &[f64]) {
        let joints = model.passive_joints();
        for (i, j) in joints.iter().enumerate() {
            if let Some((source, multiplier, offset)) = j.follows {
                let master = match source {
                    MimicSource::Chain(k) => q[k],
                    MimicSource::Passive(s) => self.passive_q[s],
                };
                self.passive_q[i] = j.clamp(multiplier * master + offset);
            }
        }
        for (f, frame) in model.passive_frames().iter().enumerate() {
            let (parent, parent_moved) = match frame.parent {
                FrameParent::Attachment(Attachment::Root) => (IsometryMatrix3::identity(), false),
                FrameParent::Attachment(Attachment::Segment(k)) => (self.segment_frames[k], false),
                FrameParent::Frame(p) => (self.frame_poses[p], self.frame_moved[p]),
            };
            let j = joints[frame.joint].joint();
            let qj = self.passive_q[frame.joint];
            self.frame_moved[f] = parent_moved || qj != 0.0;
            self.frame_poses[f] =
                parent * frame.pre * joint_motion(j.kind(), j.axis(), frame.sign * qj) * frame.post;
        }
    }

    /// Whether bodies `a` and `b` are shown farther apart than `reach` (m) by their
    /// bounding spheres or boxes: the pair needs no GJK.
    fn pair_beyond(&self, a: usize, b: usize, reach: f64) -> bool {
        let (pa, pb) = (&self.placed[a], &self.placed[b]);
        let gap = (pb.centre - pa.centre).norm() - self.bounding_radii[a] - self.bounding_radii[b];
        gap > reach || boxes_apart(&pa.bounds, &pb.bounds, reach)
    }

    /// Whether `body` and `obstacle` are shown farther apart than `reach` (m) by their
    /// bounding spheres (a plane: the body's centre height above it) or boxes.
    fn obstacle_beyond(&self, body: usize, obstacle: &PlacedObstacle, reach: f64) -> bool {
        let placed = &self.placed[body];
        let gap = if obstacle.radius.is_finite() {
            (obstacle.centre - placed.centre).norm() - obstacle.radius
        } else {
            // A plane: the centre's height above it.
            obstacle
                .plane_normal
                .dot(&(placed.centre - obstacle.centre))
        } - self.bounding_radii[body];
        gap > reach || boxes_apart(&placed.bounds, &obstacle.bounds, reach)
    }

    /// Records a contact between shape a and shape b, with its damper row.
    fn push(&mut self, model: &CollisionModel, pair: PairKind, c: &Contact) {
        let proximity = Proximity {
            pair,
            distance: c.dist,
            point_a: to_vector3(c.point1),
            point_b: to_vector3(c.point2),
            normal: to_vector3(c.normal1),
        };
        let start = self.rows.len();
        self.rows.resize(start + self.columns, 0.0);
        let n = proximity.normal;
        let segment = |body: usize| match model.bodies()[body].attachment() {
            Attachment::Root => None,
            Attachment::Segment(k) => Some(k),
        };
        let (chain, ws) = (model.chain(), &self.chain_ws);
        let row = &mut self.rows[start..];
        match pair {
            PairKind::SelfCollision { body_a, body_b } => {
                add_point_row(row, 1.0, &n, &proximity.point_b, segment(body_b), chain, ws);
                add_point_row(
                    row,
                    -1.0,
                    &n,
                    &proximity.point_a,
                    segment(body_a),
                    chain,
                    ws,
                );
            }
            PairKind::Obstacle { body, .. } => {
                let p = proximity.point_a;
                add_point_row(row, -1.0, &n, &p, segment(body), chain, ws);
                // −nᵀ [ḃx − ḃθ p_y, ḃy + ḃθ p_x, 0]
                let dof = chain.dof();
                let yaw = n.x * p.y - n.y * p.x;
                match self.base {
                    BaseKind::None => {}
                    BaseKind::Omnidirectional => {
                        row[dof] = -n.x;
                        row[dof + 1] = -n.y;
                        row[dof + 2] = yaw;
                    }
                    BaseKind::Differential => {
                        row[dof] = -n.x;
                        row[dof + 1] = yaw;
                    }
                }
            }
        }
        self.proximities.push(proximity);
    }
}

/// Adds `sign · nᵀ J(p)` to the arm columns of `row`, for a point `p` carried
/// by segment `segment` (`None`: the root, no arm motion).
fn add_point_row(
    row: &mut [f64],
    sign: f64,
    n: &Vector3<f64>,
    p: &Vector3<f64>,
    segment: Option<usize>,
    chain: &crate::model::Chain,
    ws: &ChainWorkspace,
) {
    let Some(k) = segment else {
        return;
    };
    for (j, joint) in chain.joints().iter().enumerate().take(k + 1) {
        let z = &ws.world_axes[j];
        let v = match joint.kind() {
            JointKind::Revolute | JointKind::Continuous => {
                z.cross(&(p - ws.joint_frames[j].translation.vector))
            }
            JointKind::Prismatic => *z,
        };
        row[j] += sign * n.dot(&v);
    }
}
