//! The robot's collision bodies, where each one is carried, and the self-collision pairs.

use std::collections::{BTreeMap, BTreeSet, HashMap, HashSet, VecDeque};
use std::fmt;
use std::sync::atomic::{AtomicU64, Ordering};

use nalgebra::IsometryMatrix3;

use super::mesh::MeshMode;
use super::passive::{FrameParent, Mimic, MimicSource, PassiveFrame, PassiveJoint};
use super::shape::CollisionShape;
use super::spec::CollisionReplacement;
use super::srdf;
use super::urdf_collision::read_link_geometry;
use crate::model::chain::Chain;
use crate::model::error::ModelError;
use crate::model::urdf::{RobotModel, origin_of};

static NEXT_MODEL_ID: AtomicU64 = AtomicU64::new(1);

/// Which decision variables move a collision body.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Attachment {
    /// None: the body is fixed to the chain root (the base frame) up to passive joints —
    /// links reached from the root without crossing a chain joint, such as the base,
    /// the torso and the head.
    Root,
    /// Chain joints `0..=k` (index in chain order): the child link of the `k`-th movable
    /// joint and every link below it up to the next chain joint, across fixed and
    /// passive joints. Its frame is `root_T_joint_k · motion_k(q_k)`, the child link's frame.
    Segment(usize),
}

/// One collision shape of the robot.
#[derive(Debug, Clone)]
pub struct CollisionBody {
    link: String,
    shape: CollisionShape,
    attachment: Attachment,
    placement: IsometryMatrix3<f64>,
    /// The passive frame carrying it, if a passive joint lies between it and its attachment.
    frame: Option<usize>,
    /// `frame_T_shape` (`attachment_T_shape` without a frame).
    carrier_t_shape: IsometryMatrix3<f64>,
    /// Its link's index in the URDF and its `<collision>` element within the link.
    link_index: usize,
    element: usize,
}

impl CollisionBody {
    /// The URDF link the shape belongs to.
    pub fn link(&self) -> &str {
        &self.link
    }

    /// The shape, in its own frame (see [`CollisionShape`]).
    pub fn shape(&self) -> &CollisionShape {
        &self.shape
    }

    /// Which decision variables move it.
    pub fn attachment(&self) -> Attachment {
        self.attachment
    }

    /// `attachment_T_shape`: the shape's pose in the frame of its attachment (the chain
    /// root, or segment `k`'s frame) with every passive joint at 0, metres. Where a
    /// passive joint lies in between, the pose a pass uses comes from that joint's
    /// position ([`crate::kinematics::CollisionWorkspace::body_poses`]).
    pub fn placement(&self) -> &IsometryMatrix3<f64> {
        &self.placement
    }

    /// Whether a passive joint ([`CollisionModel::passive_joints`]) moves it relative to
    /// its attachment.
    pub fn below_passive_joint(&self) -> bool {
        self.frame.is_some()
    }

    /// The passive frame carrying it (an index into the model's frames), if any.
    pub(crate) fn frame(&self) -> Option<usize> {
        self.frame
    }

    /// Its pose in the frame carrying it: the passive frame ([`Self::frame`]), or the
    /// attachment's.
    pub(crate) fn carrier_t_shape(&self) -> &IsometryMatrix3<f64> {
        &self.carrier_t_shape
    }
}

/// Collision settings beyond the URDF, usually from the robot config
/// ([`crate::model::RobotConfig::collision_options`]).
#[derive(Debug, Clone, Default)]
pub struct CollisionOptions {
    /// Primitives replacing `<mesh>` collision geometry, by link name (they take
    /// precedence over the mesh files).
    pub replacements: BTreeMap<String, CollisionReplacement>,
    /// Link pairs never checked for self-collision, `[link_a, link_b]`.
    pub disabled_pairs: Vec<[String; 2]>,
    /// An SRDF document whose `<disable_collisions link1 link2>` are disabled too.
    pub srdf: Option<String>,
    /// How meshes become bodies: their convex hull (default) or a convex decomposition.
    pub mesh_mode: MeshMode,
    /// Links whose meshes are decomposed whatever `mesh_mode` says.
    pub decomposition_links: BTreeSet<String>,
    /// Skip (with a warning naming the link) a mesh that cannot be found or read,
    /// instead of failing: the link then has no collision geometry there.
    pub skip_missing_meshes: bool,
    /// Where `package://` URIs are searched (a `ROS_PACKAGE_PATH` value); `None`: the
    /// environment's `ROS_PACKAGE_PATH`.
    pub package_path: Option<String>,
}

/// How many bodies of each kind a [`CollisionModel`] has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BodyCounts {
    /// URDF or replacement boxes.
    pub boxes: usize,
    /// Cylinders.
    pub cylinders: usize,
    /// Spheres.
    pub spheres: usize,
    /// Convex hulls of whole meshes.
    pub mesh_hulls: usize,
    /// Parts of meshes' convex decompositions.
    pub decomposition_parts: usize,
    /// Exact triangle meshes ([`CollisionModel::with_exact_meshes`] only).
    pub exact_meshes: usize,
}

impl BodyCounts {
    /// The counts of `bodies`.
    fn of(bodies: &[CollisionBody]) -> Self {
        let mut c = Self::default();
        for b in bodies {
            match b.shape() {
                CollisionShape::Box { .. } => c.boxes += 1,
                CollisionShape::Cylinder { .. } => c.cylinders += 1,
                CollisionShape::Sphere { .. } => c.spheres += 1,
                CollisionShape::Plane => {}
                CollisionShape::ConvexMesh(m) if m.decomposition_part().is_some() => {
                    c.decomposition_parts += 1;
                }
                CollisionShape::ConvexMesh(_) => c.mesh_hulls += 1,
                CollisionShape::ExactMesh(_) => c.exact_meshes += 1,
            }
        }
        c
    }

    /// Every body.
    pub fn total(&self) -> usize {
        self.boxes
            + self.cylinders
            + self.spheres
            + self.mesh_hulls
            + self.decomposition_parts
            + self.exact_meshes
    }
}

impl fmt::Display for BodyCounts {
    /// `box 3, cylinder 2, sphere 1, mesh hull 20, decomposition part 0` (and
    /// `exact mesh n` when there are any).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "box {}, cylinder {}, sphere {}, mesh hull {}, decomposition part {}",
            self.boxes, self.cylinders, self.spheres, self.mesh_hulls, self.decomposition_parts
        )?;
        if self.exact_meshes > 0 {
            write!(f, ", exact mesh {}", self.exact_meshes)?;
        }
        Ok(())
    }
}

/// What a [`CollisionModel`] was built from: bodies by kind, and the links whose
/// meshes were skipped or replaced.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct CollisionSummary {
    /// Bodies by kind.
    pub counts: BodyCounts,
    /// Links with a mesh that could not be read, skipped (`collision_skip_missing_meshes`).
    pub skipped_links: Vec<String>,
    /// Links whose meshes `collision_replacements` primitives replaced.
    pub replaced_links: Vec<String>,
    /// Passive joints (outside the chain) moving bodies.
    pub passive_joints: usize,
}

impl fmt::Display for CollisionSummary {
    /// One line: the counts, the passive joints, then the skipped and replaced links.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} bodies ({}); {} passive joints",
            self.counts.total(),
            self.counts,
            self.passive_joints
        )?;
        if !self.skipped_links.is_empty() {
            write!(f, "; meshes skipped: {}", self.skipped_links.join(", "))?;
        }
        if !self.replaced_links.is_empty() {
            write!(f, "; meshes replaced: {}", self.replaced_links.join(", "))?;
        }
        Ok(())
    }
}

/// The robot's collision geometry for one chain: every collision body of the whole
/// URDF tree with what carries it, the passive joints, and the self-collision pairs to
/// check. Immutable once built (Pinocchio's `GeometryModel`); per-call data lives in
/// [`crate::kinematics::CollisionWorkspace`].
///
/// Bodies come from the links' `<collision>` elements: boxes, cylinders and spheres as
/// written; meshes as convex hulls or convex-decomposition parts (see
/// [`CollisionOptions`] and [`super::mesh`]), or the robot config's replacements. Each
/// link is placed by walking the URDF tree from the chain root (up and down): a chain
/// joint starts a new segment; a fixed joint keeps the frame; any other movable joint —
/// a head's pan, a finger past the tip, a second arm — is a [`PassiveJoint`], whose
/// position the workspace takes each pass
/// ([`crate::kinematics::CollisionWorkspace::set_passive_positions`]); `<mimic>` joints
/// follow their joint. Floating and planar joints outside the chain are taken at their
/// origin (a warning says so).
///
/// Self-collision pairs are all pairs of bodies the decision variables move relative to
/// each other (not both on the root, not on the same segment: a pair moved only by
/// passive joints has a zero damper row), minus pairs of links connected directly by a
/// URDF joint, minus the disabled pairs.
#[derive(Debug, Clone)]
pub struct CollisionModel {
    id: u64,
    chain: Chain,
    bodies: Vec<CollisionBody>,
    passive_joints: Vec<PassiveJoint>,
    frames: Vec<PassiveFrame>,
    self_pairs: Vec<[usize; 2]>,
    /// Link index pairs `(min, max)` never checked.
    excluded: HashSet<(usize, usize)>,
    warnings: Vec<String>,
    summary: CollisionSummary,
}

/// Where a link sits: its attachment, `attachment_T_link` with the passive joints at 0,
/// the passive frame carrying it (if any) and `frame_T_link`.
#[derive(Debug, Clone)]
struct LinkPlacement {
    attachment: Attachment,
    attachment_t_link: IsometryMatrix3<f64>,
    frame: Option<usize>,
    frame_t_link: IsometryMatrix3<f64>,
}

/// The result of the tree walk: every link's placement (`None`: not connected to the
/// chain root), the passive joints crossed (with their URDF joint index) and their frames.
struct TreeWalk {
    placed: Vec<Option<LinkPlacement>>,
    joints: Vec<(usize, PassiveJoint)>,
    frames: Vec<PassiveFrame>,
}

impl CollisionModel {
    /// Builds the collision model of `chain` (which must come from `model`).
    ///
    /// Errors when a collision size or origin is invalid, a mesh cannot be found or
    /// read (unless skipped, see [`CollisionOptions::skip_missing_meshes`]), a setting
    /// names a link the URDF lacks, a `<mimic>` names no movable joint, the SRDF is
    /// malformed, or the chain does not match the model.
    pub fn new(
        model: &RobotModel,
        chain: &Chain,
        options: &CollisionOptions,
    ) -> Result<Self, ModelError> {
        let mut warnings = Vec::new();
        let geometry = read_link_geometry(model, options, &mut warnings)?;
        let walk = walk_tree(model, chain, &mut warnings)?;

        let mut bodies = Vec::with_capacity(geometry.shapes.len());
        let mut unconnected = BTreeSet::new();
        for g in geometry.shapes {
            let link = &model.link_names()[g.link];
            let Some(p) = &walk.placed[g.link] else {
                if unconnected.insert(g.link) {
                    warnings.push(format!(
                        "link '{link}' is not connected to the chain root '{}'; its collision \
                         geometry is skipped",
                        chain.root()
                    ));
                }
                continue;
            };
            bodies.push(CollisionBody {
                link: link.clone(),
                shape: g.shape,
                attachment: p.attachment,
                placement: p.attachment_t_link * g.link_t_shape,
                frame: p.frame,
                carrier_t_shape: p.frame_t_link * g.link_t_shape,
                link_index: g.link,
                element: g.element,
            });
        }
        let (passive_joints, frames) = keep_used(walk, &mut bodies, chain, model)?;
        let excluded = excluded_link_pairs(model, options)?;
        let summary = CollisionSummary {
            counts: BodyCounts::of(&bodies),
            skipped_links: geometry.skipped_links.into_iter().collect(),
            replaced_links: geometry.replaced_links.into_iter().collect(),
            passive_joints: passive_joints.len(),
        };
        Ok(Self {
            id: NEXT_MODEL_ID.fetch_add(1, Ordering::Relaxed),
            chain: chain.clone(),
            self_pairs: self_pairs(&bodies, &excluded),
            bodies,
            passive_joints,
            frames,
            excluded,
            warnings,
            summary,
        })
    }

    /// The same model with every mesh body — a hull, or the parts of one mesh's
    /// decomposition together — replaced by the mesh's exact triangles
    /// ([`CollisionShape::ExactMesh`]): the simulator's ground truth, where a hull that is
    /// too loose shows as clearance lost and one too tight as a contact missed by the
    /// controller. Not for the controller (distances to a triangle mesh cost a tree walk
    /// each). Errors naming the link when a mesh's triangles form no mesh.
    pub fn with_exact_meshes(&self) -> Result<Self, ModelError> {
        let mut bodies: Vec<CollisionBody> = Vec::with_capacity(self.bodies.len());
        for b in &self.bodies {
            let CollisionShape::ConvexMesh(mesh) = &b.shape else {
                bodies.push(b.clone());
                continue;
            };
            let same_element = bodies.last().is_some_and(|last| {
                last.link_index == b.link_index
                    && last.element == b.element
                    && matches!(&last.shape, CollisionShape::ExactMesh(_))
            });
            if same_element {
                continue;
            }
            let exact = mesh.exact().map_err(|reason| ModelError::Mesh {
                link: b.link.clone(),
                uri: mesh.source().display().to_string(),
                reason,
            })?;
            bodies.push(CollisionBody {
                shape: CollisionShape::ExactMesh(exact),
                ..b.clone()
            });
        }
        let summary = CollisionSummary {
            counts: BodyCounts::of(&bodies),
            ..self.summary.clone()
        };
        Ok(Self {
            id: NEXT_MODEL_ID.fetch_add(1, Ordering::Relaxed),
            self_pairs: self_pairs(&bodies, &self.excluded),
            bodies,
            summary,
            ..self.clone()
        })
    }

    /// Identity used by workspaces to check they were made for this model.
    pub(crate) fn id(&self) -> u64 {
        self.id
    }

    /// The chain the bodies' segments refer to.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// Every collision body, in URDF link order.
    pub fn bodies(&self) -> &[CollisionBody] {
        &self.bodies
    }

    /// The passive joints: movable joints outside the chain that move bodies (mimic
    /// joints included, and the joints they follow), in the order their positions are
    /// given to [`crate::kinematics::CollisionWorkspace::set_passive_positions`].
    pub fn passive_joints(&self) -> &[PassiveJoint] {
        &self.passive_joints
    }

    /// Each passive joint's default position (0 clamped into its limits; rad or m).
    pub fn default_passive_positions(&self) -> Vec<f64> {
        self.passive_joints
            .iter()
            .map(PassiveJoint::default_position)
            .collect()
    }

    /// The passive frames, parents before children.
    pub(crate) fn passive_frames(&self) -> &[PassiveFrame] {
        &self.frames
    }

    /// The self-collision pairs as `[a, b]` indices into [`Self::bodies`], `a < b`.
    pub fn self_collision_pairs(&self) -> &[[usize; 2]] {
        &self.self_pairs
    }

    /// Bodies by kind, passive joints, and the links whose meshes were skipped or
    /// replaced.
    pub fn summary(&self) -> &CollisionSummary {
        &self.summary
    }

    /// What was skipped or assumed while building (meshes skipped or replacements
    /// unused, floating joints held, unconnected links). The library does not print
    /// them; show them to the user.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }
}

/// Pairs of bodies on different attachments whose links are not excluded.
fn self_pairs(bodies: &[CollisionBody], excluded: &HashSet<(usize, usize)>) -> Vec<[usize; 2]> {
    let mut pairs = Vec::new();
    for a in 0..bodies.len() {
        for b in a + 1..bodies.len() {
            let (la, lb) = (bodies[a].link_index, bodies[b].link_index);
            let moving = bodies[a].attachment != bodies[b].attachment;
            if moving && !excluded.contains(&(la.min(lb), la.max(lb))) {
                pairs.push([a, b]);
            }
        }
    }
    pairs
}

/// Places every link reachable from the chain root (`None` for the others), creating a
/// passive joint and frame for each movable non-chain joint crossed.
fn walk_tree(
    model: &RobotModel,
    chain: &Chain,
    warnings: &mut Vec<String>,
) -> Result<TreeWalk, ModelError> {
    let links = model.link_names();
    let joints = model.urdf_joints();
    let index: HashMap<&str, usize> = links
        .iter()
        .enumerate()
        .map(|(i, l)| (l.as_str(), i))
        .collect();
    let mismatch = || {
        ModelError::Malformed(format!(
            "the chain {} → {} does not belong to this URDF model",
            chain.root(),
            chain.tip()
        ))
    };
    // Links were checked by the parser: every joint's parent and child exist.
    let mut neighbours: Vec<Vec<(usize, usize, bool)>> = vec![Vec::new(); links.len()];
    for (j, uj) in joints.iter().enumerate() {
        let (Some(&p), Some(&c)) = (
            index.get(uj.parent.link.as_str()),
            index.get(uj.child.link.as_str()),
        ) else {
            return Err(mismatch());
        };
        neighbours[p].push((j, c, true));
        neighbours[c].push((j, p, false));
    }
    let segment_of: HashMap<&str, usize> = chain
        .joint_names()
        .enumerate()
        .map(|(k, name)| (name, k))
        .collect();
    let root = *index.get(chain.root()).ok_or_else(mismatch)?;

    let mut walk = TreeWalk {
        placed: vec![None; links.len()],
        joints: Vec::new(),
        frames: Vec::new(),
    };
    walk.placed[root] = Some(LinkPlacement {
        attachment: Attachment::Root,
        attachment_t_link: IsometryMatrix3::identity(),
        frame: None,
        frame_t_link: IsometryMatrix3::identity(),
    });
    let mut reached_segments = 0;
    let mut queue = VecDeque::from([root]);
    while let Some(link) = queue.pop_front() {
        let Some(here) = walk.placed[link].clone() else {
            continue;
        };
        for &(j, other, down) in &neighbours[link] {
            if walk.placed[other].is_some() {
                continue;
            }
            let uj = &joints[j];
            let segment = segment_of.get(uj.name.as_str()).copied();
            let next = match (segment, down) {
                (Some(k), true) => {
                    reached_segments += 1;
                    LinkPlacement {
                        attachment: Attachment::Segment(k),
                        attachment_t_link: IsometryMatrix3::identity(),
                        frame: None,
                        frame_t_link: IsometryMatrix3::identity(),
                    }
                }
                // A chain joint above the root: the chain is not this model's.
                (Some(_), false) => return Err(mismatch()),
                (None, down) => {
                    let origin = origin_of(uj)?;
                    let step = if down { origin } else { origin.inverse() };
                    let attachment_t_link = here.attachment_t_link * step;
                    match model.movable_joint_at(j)? {
                        None => {
                            if !matches!(uj.joint_type, urdf_rs::JointType::Fixed) {
                                warnings.push(format!(
                                    "joint '{}' is {:?}, which a collision model cannot move: \
                                     the links beyond it are placed at its origin",
                                    uj.name, uj.joint_type
                                ));
                            }
                            LinkPlacement {
                                attachment: here.attachment,
                                attachment_t_link,
                                frame: here.frame,
                                frame_t_link: here.frame_t_link * step,
                            }
                        }
                        Some(joint) => {
                            let passive = walk.joints.len();
                            walk.joints.push((j, passive_joint(joint, uj)));
                            let frame = walk.frames.len();
                            walk.frames.push(PassiveFrame {
                                parent: here
                                    .frame
                                    .map_or(FrameParent::Attachment(here.attachment), |f| {
                                        FrameParent::Frame(f)
                                    }),
                                pre: if down {
                                    here.frame_t_link * origin
                                } else {
                                    here.frame_t_link
                                },
                                joint: passive,
                                sign: if down { 1.0 } else { -1.0 },
                                post: if down {
                                    IsometryMatrix3::identity()
                                } else {
                                    origin.inverse()
                                },
                            });
                            LinkPlacement {
                                attachment: here.attachment,
                                attachment_t_link,
                                frame: Some(frame),
                                frame_t_link: IsometryMatrix3::identity(),
                            }
                        }
                    }
                }
            };
            walk.placed[other] = Some(next);
            queue.push_back(other);
        }
    }
    if reached_segments != chain.dof() {
        return Err(mismatch());
    }
    Ok(walk)
}

fn passive_joint(joint: crate::model::Joint, uj: &urdf_rs::Joint) -> PassiveJoint {
    PassiveJoint {
        joint,
        mimic: uj.mimic.as_ref().map(|m| Mimic {
            joint: m.joint.clone(),
            multiplier: m.multiplier.unwrap_or(1.0),
            offset: m.offset.unwrap_or(0.0),
        }),
        follows: None,
    }
}

/// Keeps the passive frames that carry a body (and their ancestors), the joints of those
/// frames and the joints their mimics follow; re-indexes the bodies' frames.
fn keep_used(
    walk: TreeWalk,
    bodies: &mut [CollisionBody],
    chain: &Chain,
    model: &RobotModel,
) -> Result<(Vec<PassiveJoint>, Vec<PassiveFrame>), ModelError> {
    let TreeWalk { joints, frames, .. } = walk;
    let mut frame_used = vec![false; frames.len()];
    for b in bodies.iter() {
        let mut f = b.frame;
        while let Some(i) = f {
            if frame_used[i] {
                break;
            }
            frame_used[i] = true;
            f = match frames[i].parent {
                FrameParent::Frame(p) => Some(p),
                FrameParent::Attachment(_) => None,
            };
        }
    }
    // Mimic sources, resolved over every joint crossed.
    let by_name: HashMap<&str, usize> = joints
        .iter()
        .enumerate()
        .map(|(i, (_, pj))| (pj.name(), i))
        .collect();
    let mut follows: Vec<Option<(MimicSource, f64, f64)>> = vec![None; joints.len()];
    for (i, (_, pj)) in joints.iter().enumerate() {
        let Some(m) = &pj.mimic else { continue };
        let (mut name, mut multiplier, mut offset) = (m.joint.as_str(), m.multiplier, m.offset);
        let mut hops = 0;
        follows[i] = loop {
            if let Some(k) = chain.joint_index(name) {
                break Some((MimicSource::Chain(k), multiplier, offset));
            }
            let Some(&s) = by_name.get(name) else {
                let hint =
                    crate::model::closest_name::closest_name(name, model.movable_joint_names())
                        .map(|c| format!(" (did you mean '{c}'?)"))
                        .unwrap_or_default();
                return Err(ModelError::Malformed(format!(
                    "joint '{}' mimics '{name}', which is not a movable joint connected to \
                     the chain root{hint}",
                    pj.name()
                )));
            };
            match &joints[s].1.mimic {
                None => break Some((MimicSource::Passive(s), multiplier, offset)),
                Some(next) => {
                    hops += 1;
                    if hops > joints.len() {
                        return Err(ModelError::Malformed(format!(
                            "the <mimic> elements from joint '{}' form a cycle",
                            pj.name()
                        )));
                    }
                    // q = a·(b·q_next + c) + d
                    offset += multiplier * next.offset;
                    multiplier *= next.multiplier;
                    name = next.joint.as_str();
                }
            }
        };
    }
    let mut joint_used = vec![false; joints.len()];
    for (f, used) in frames.iter().zip(&frame_used) {
        if *used {
            joint_used[f.joint] = true;
        }
    }
    for i in 0..joints.len() {
        if let (true, Some((MimicSource::Passive(s), _, _))) = (joint_used[i], follows[i]) {
            joint_used[s] = true;
        }
    }
    let joint_index: Vec<Option<usize>> = renumber(&joint_used);
    let frame_index: Vec<Option<usize>> = renumber(&frame_used);
    let kept_joints = joints
        .into_iter()
        .enumerate()
        .filter(|(i, _)| joint_used[*i])
        .map(|(i, (_, mut pj))| {
            pj.follows = follows[i].map(|(source, a, b)| {
                let source = match source {
                    MimicSource::Passive(s) => MimicSource::Passive(joint_index[s].unwrap_or(0)),
                    chain_joint => chain_joint,
                };
                (source, a, b)
            });
            pj
        })
        .collect();
    let kept_frames = frames
        .into_iter()
        .enumerate()
        .filter(|(i, _)| frame_used[*i])
        .map(|(_, mut f)| {
            f.joint = joint_index[f.joint].unwrap_or(0);
            if let FrameParent::Frame(p) = f.parent {
                f.parent = FrameParent::Frame(frame_index[p].unwrap_or(0));
            }
            f
        })
        .collect();
    for b in bodies.iter_mut() {
        b.frame = b.frame.and_then(|f| frame_index[f]);
    }
    Ok((kept_joints, kept_frames))
}

/// The new index of each kept entry (`None` for the dropped ones), in order.
fn renumber(kept: &[bool]) -> Vec<Option<usize>> {
    let mut next = 0;
    kept.iter()
        .map(|&k| {
            k.then(|| {
                next += 1;
                next - 1
            })
        })
        .collect()
}

/// Link index pairs `(min, max)` never checked: adjacent links and the disabled pairs.
fn excluded_link_pairs(
    model: &RobotModel,
    options: &CollisionOptions,
) -> Result<HashSet<(usize, usize)>, ModelError> {
    let links = model.link_names();
    let index = |setting: &dyn Fn() -> String, name: &str| {
        links
            .iter()
            .position(|l| l == name)
            .ok_or_else(|| ModelError::UnknownCollisionLink {
                setting: setting(),
                link: name.to_owned(),
            })
    };
    let mut excluded = HashSet::new();
    for uj in model.urdf_joints() {
        let p = index(&|| format!("joint '{}'", uj.name), &uj.parent.link)?;
        let c = index(&|| format!("joint '{}'", uj.name), &uj.child.link)?;
        excluded.insert((p.min(c), p.max(c)));
    }
    for (i, [a, b]) in options.disabled_pairs.iter().enumerate() {
        let setting = || format!("disabled_collision_pairs[{i}]");
        let (a, b) = (index(&setting, a)?, index(&setting, b)?);
        excluded.insert((a.min(b), a.max(b)));
    }
    if let Some(text) = &options.srdf {
        for (i, [a, b]) in srdf::disabled_pairs(text)?.iter().enumerate() {
            let setting = || format!("SRDF <disable_collisions> {}", i + 1);
            let (a, b) = (index(&setting, a)?, index(&setting, b)?);
            excluded.insert((a.min(b), a.max(b)));
        }
    }
    Ok(excluded)
}
