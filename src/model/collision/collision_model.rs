//! The robot's collision bodies, where each one is carried, and the self-collision pairs.

use std::collections::{BTreeMap, BTreeSet, HashMap, HashSet, VecDeque};
use std::sync::atomic::{AtomicU64, Ordering};

use nalgebra::IsometryMatrix3;

use super::shape::CollisionShape;
use super::spec::CollisionReplacement;
use super::srdf;
use super::urdf_collision::read_link_geometry;
use crate::model::chain::Chain;
use crate::model::error::ModelError;
use crate::model::urdf::{RobotModel, origin_of};

static NEXT_MODEL_ID: AtomicU64 = AtomicU64::new(1);

/// What carries a collision body.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Attachment {
    /// Fixed to the chain root (the base frame): links reached from the root
    /// without crossing a chain joint, such as the base, torso and head.
    Root,
    /// Moves with chain joint `k` (index in chain order): the child link of the
    /// `k`-th movable joint and the links fixed below it, up to the next chain
    /// joint. Its frame is `root_T_joint_k · motion_k(q_k)`, the child link's frame.
    Segment(usize),
}

/// One collision primitive of the robot.
#[derive(Debug, Clone)]
pub struct CollisionBody {
    link: String,
    shape: CollisionShape,
    attachment: Attachment,
    placement: IsometryMatrix3<f64>,
}

impl CollisionBody {
    /// The URDF link the primitive belongs to.
    pub fn link(&self) -> &str {
        &self.link
    }

    /// The primitive, in its own frame (see [`CollisionShape`]).
    pub fn shape(&self) -> &CollisionShape {
        &self.shape
    }

    /// What carries it.
    pub fn attachment(&self) -> Attachment {
        self.attachment
    }

    /// `attachment_T_shape`: the primitive's fixed pose in the frame of its
    /// attachment (the chain root, or segment `k`'s frame), metres.
    pub fn placement(&self) -> &IsometryMatrix3<f64> {
        &self.placement
    }
}

/// Collision settings beyond the URDF, usually from the robot config
/// ([`crate::model::RobotConfig::collision_options`]).
#[derive(Debug, Clone, Default)]
pub struct CollisionOptions {
    /// Primitives replacing `<mesh>` collision geometry, by link name.
    pub replacements: BTreeMap<String, CollisionReplacement>,
    /// Link pairs never checked for self-collision, `[link_a, link_b]`.
    pub disabled_pairs: Vec<[String; 2]>,
    /// An SRDF document whose `<disable_collisions link1 link2>` are disabled too.
    pub srdf: Option<String>,
}

/// The robot's collision geometry for one chain: every collision body with what
/// carries it, and the self-collision pairs to check. Immutable once built
/// (Pinocchio's `GeometryModel`); per-call data lives in
/// [`crate::kinematics::CollisionWorkspace`].
///
/// Bodies come from the links' `<collision>` elements (box, cylinder, sphere;
/// meshes replaced or skipped, see [`CollisionOptions`]). Each link is placed by
/// walking the URDF tree from the chain root (up and down): a chain joint
/// starts a new segment; any other joint, fixed or movable, keeps the attachment
/// and is taken at position 0 — e.g. MBot's `head_pan_joint`, which is not in the
/// arm chain (a warning says so when geometry lies below such a joint).
///
/// Self-collision pairs are all pairs of bodies that can move relative to each
/// other (not both on the root, not on the same segment), minus pairs of links
/// connected directly by a URDF joint, minus the disabled pairs.
#[derive(Debug, Clone)]
pub struct CollisionModel {
    id: u64,
    chain: Chain,
    bodies: Vec<CollisionBody>,
    self_pairs: Vec<[usize; 2]>,
    warnings: Vec<String>,
}

/// Where a link sits: its attachment, `attachment_T_link`, and the nearest
/// non-chain movable joint above it on the path from the root (held at 0).
#[derive(Debug, Clone)]
struct LinkPlacement {
    attachment: Attachment,
    attachment_t_link: IsometryMatrix3<f64>,
    held_joint: Option<usize>,
}

impl CollisionModel {
    /// Builds the collision model of `chain` (which must come from `model`).
    ///
    /// Errors when a collision size or origin is invalid, a setting names a link
    /// the URDF lacks, the SRDF is malformed, or the chain does not match the model.
    pub fn new(
        model: &RobotModel,
        chain: &Chain,
        options: &CollisionOptions,
    ) -> Result<Self, ModelError> {
        let mut warnings = Vec::new();
        let geometry = read_link_geometry(model, &options.replacements, &mut warnings)?;
        let placements = place_links(model, chain)?;

        let mut bodies = Vec::with_capacity(geometry.len());
        let mut body_links = Vec::with_capacity(geometry.len());
        let mut held_with_geometry = BTreeSet::new();
        for g in geometry {
            let link = &model.link_names()[g.link];
            let Some(p) = &placements[g.link] else {
                warnings.push(format!(
                    "link '{link}' is not connected to the chain root '{}'; its collision geometry is skipped",
                    chain.root()
                ));
                continue;
            };
            if let Some(j) = p.held_joint {
                held_with_geometry.insert(j);
            }
            bodies.push(CollisionBody {
                link: link.clone(),
                shape: g.shape,
                attachment: p.attachment,
                placement: p.attachment_t_link * g.link_t_shape,
            });
            body_links.push(g.link);
        }
        for j in held_with_geometry {
            warnings.push(format!(
                "joint '{}' is not in the chain {} → {}: the collision geometry below it is placed at its position 0",
                model.urdf_joints()[j].name,
                chain.root(),
                chain.tip()
            ));
        }

        let excluded = excluded_link_pairs(model, options)?;
        let mut self_pairs = Vec::new();
        for a in 0..bodies.len() {
            for b in a + 1..bodies.len() {
                let (la, lb) = (body_links[a], body_links[b]);
                let moving = bodies[a].attachment != bodies[b].attachment;
                if moving && !excluded.contains(&(la.min(lb), la.max(lb))) {
                    self_pairs.push([a, b]);
                }
            }
        }
        Ok(Self {
            id: NEXT_MODEL_ID.fetch_add(1, Ordering::Relaxed),
            chain: chain.clone(),
            bodies,
            self_pairs,
            warnings,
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

    /// The self-collision pairs as `[a, b]` indices into [`Self::bodies`], `a < b`.
    pub fn self_collision_pairs(&self) -> &[[usize; 2]] {
        &self.self_pairs
    }

    /// What was skipped or assumed while building (meshes without replacement,
    /// unused replacements, non-chain joints held at 0, unconnected links). The
    /// library does not print them; show them to the user.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }
}

/// Places every link reachable from the chain root; `None` for the others.
fn place_links(
    model: &RobotModel,
    chain: &Chain,
) -> Result<Vec<Option<LinkPlacement>>, ModelError> {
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

    let mut placed: Vec<Option<LinkPlacement>> = vec![None; links.len()];
    placed[root] = Some(LinkPlacement {
        attachment: Attachment::Root,
        attachment_t_link: IsometryMatrix3::identity(),
        held_joint: None,
    });
    let mut reached_segments = 0;
    let mut queue = VecDeque::from([root]);
    while let Some(link) = queue.pop_front() {
        let Some(here) = placed[link].clone() else {
            continue;
        };
        for &(j, other, down) in &neighbours[link] {
            if placed[other].is_some() {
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
                        held_joint: None,
                    }
                }
                // A chain joint above the root: the chain is not this model's.
                (Some(_), false) => return Err(mismatch()),
                (None, down) => {
                    let origin = origin_of(uj)?;
                    let movable = uj.joint_type != urdf_rs::JointType::Fixed;
                    LinkPlacement {
                        attachment: here.attachment,
                        attachment_t_link: if down {
                            here.attachment_t_link * origin
                        } else {
                            here.attachment_t_link * origin.inverse()
                        },
                        held_joint: if movable { Some(j) } else { here.held_joint },
                    }
                }
            };
            placed[other] = Some(next);
            queue.push_back(other);
        }
    }
    if reached_segments != chain.dof() {
        return Err(mismatch());
    }
    Ok(placed)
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
