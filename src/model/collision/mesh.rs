//! Mesh collision geometry: a URDF `<mesh>` file read with `mesh-loader` (STL binary and
//! ASCII, COLLADA, OBJ), scaled, and turned into convex shapes for the controller (its
//! convex hull, or the parts of a V-HACD convex decomposition) and, for the simulator's
//! ground truth, the exact triangle mesh.
//!
//! Files are read and hulls computed once per process: a cache keyed by the resolved
//! path, the scale and the [`MeshMode`] holds them (robot models built again, e.g. one
//! per experiment trial or per test, share the same data).
//!
//! COLLADA files are read as ROS reads them (RViz, MoveIt's `geometric_shapes`): node
//! transforms and `<unit meter>` applied to the whole scene, `<up_axis>` ignored
//! (vertices stay in the file's own axes, which URDF meshes are drawn in).

use std::collections::HashMap;
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock, PoisonError};

use nalgebra::{Point3, Vector3};
use parry3d_f64::math::Vector;
use parry3d_f64::shape::{ConvexPolyhedron, TriMesh, TriMeshFlags};
use parry3d_f64::transformation::vhacd::{VHACD, VHACDParameters};
use serde::Deserialize;

/// How a `<mesh>` collision element becomes collision bodies (robot config key
/// `collision_mesh_mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MeshMode {
    /// One body: the mesh's convex hull (tight for convex parts, a cover for others).
    #[default]
    Hull,
    /// The convex parts of a V-HACD approximate convex decomposition (at most
    /// [`MAX_DECOMPOSITION_PARTS`]), each a body of the link: follows concave parts
    /// (a gripper's opening) more closely, at the cost of more pairs a tick.
    Decomposition,
}

/// The most convex parts one mesh is decomposed into ([`MeshMode::Decomposition`]).
pub const MAX_DECOMPOSITION_PARTS: u32 = 16;

/// A box and a sphere around a shape, in the shape's own frame (m): what the distance
/// passes test before running GJK.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalBounds {
    /// Centre of the box (and of the sphere).
    pub centre: Vector3<f64>,
    /// Half-extents of the box along the frame's axes.
    pub half_extents: [f64; 3],
    /// Radius of the sphere about `centre` holding every vertex.
    pub radius: f64,
}

impl LocalBounds {
    fn of(points: &[Vector]) -> Self {
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for p in points {
            for (k, v) in [p.x, p.y, p.z].into_iter().enumerate() {
                lo[k] = lo[k].min(v);
                hi[k] = hi[k].max(v);
            }
        }
        let centre = Vector3::new(
            0.5 * (lo[0] + hi[0]),
            0.5 * (lo[1] + hi[1]),
            0.5 * (lo[2] + hi[2]),
        );
        let radius = points
            .iter()
            .map(|p| (Vector3::new(p.x, p.y, p.z) - centre).norm())
            .fold(0.0, f64::max);
        Self {
            centre,
            half_extents: [0, 1, 2].map(|k| 0.5 * (hi[k] - lo[k])),
            radius,
        }
    }
}

/// The triangles of one mesh file at one scale (mesh frame, m).
pub(crate) struct MeshData {
    path: PathBuf,
    scale: [f64; 3],
    vertices: Vec<Vector>,
    indices: Vec<[u32; 3]>,
    exact: OnceLock<Result<ExactMesh, String>>,
}

impl fmt::Debug for MeshData {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("MeshData")
            .field("path", &self.path)
            .field("scale", &self.scale)
            .field("triangles", &self.indices.len())
            .finish()
    }
}

/// A convex hull of a mesh, or one part of its convex decomposition, in the mesh's frame
/// (the `<collision><origin>` frame, scale applied; m). Cheap to clone (shared data).
#[derive(Clone)]
pub struct ConvexMesh {
    inner: Arc<ConvexPart>,
}

struct ConvexPart {
    hull: ConvexPolyhedron,
    bounds: LocalBounds,
    mesh: Arc<MeshData>,
    part: Option<usize>,
}

impl ConvexMesh {
    /// The hull's vertices (m, mesh frame).
    pub fn points(&self) -> impl ExactSizeIterator<Item = Point3<f64>> + '_ {
        self.inner
            .hull
            .points()
            .iter()
            .map(|p| Point3::new(p.x, p.y, p.z))
    }

    /// Its box and sphere (mesh frame).
    pub fn local_bounds(&self) -> &LocalBounds {
        &self.inner.bounds
    }

    /// The mesh file it was made from.
    pub fn source(&self) -> &Path {
        &self.inner.mesh.path
    }

    /// The URDF `scale` applied to the file's vertices.
    pub fn scale(&self) -> [f64; 3] {
        self.inner.mesh.scale
    }

    /// Which part of the mesh's convex decomposition this is; `None` for the hull of the
    /// whole mesh.
    pub fn decomposition_part(&self) -> Option<usize> {
        self.inner.part
    }

    /// The exact triangle mesh it covers (see [`ExactMesh`]); an error when the mesh's
    /// triangles cannot form one.
    pub fn exact(&self) -> Result<ExactMesh, String> {
        self.inner.mesh.exact()
    }

    pub(crate) fn parry(&self) -> &ConvexPolyhedron {
        &self.inner.hull
    }
}

impl PartialEq for ConvexMesh {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.inner, &other.inner)
    }
}

impl fmt::Debug for ConvexMesh {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ConvexMesh")
            .field("source", &self.inner.mesh.path)
            .field("scale", &self.inner.mesh.scale)
            .field("part", &self.inner.part)
            .field("vertices", &self.inner.hull.points().len())
            .finish()
    }
}

/// The exact triangle mesh of a mesh file (mesh frame, m): the simulator's ground truth,
/// never the controller's (distances to it cost a bounding-volume tree walk). Duplicate
/// vertices are merged; a closed mesh (every edge shared by two triangles) is a solid,
/// and a shape inside it counts as a contact. Cheap to clone (shared data).
#[derive(Clone)]
pub struct ExactMesh {
    inner: Arc<ExactData>,
}

struct ExactData {
    trimesh: TriMesh,
    closed: bool,
    bounds: LocalBounds,
    path: PathBuf,
}

impl ExactMesh {
    fn build(mesh: &MeshData) -> Result<Self, String> {
        let flags = TriMeshFlags::MERGE_DUPLICATE_VERTICES
            | TriMeshFlags::DELETE_DEGENERATE_TRIANGLES
            | TriMeshFlags::DELETE_DUPLICATE_TRIANGLES;
        let mut trimesh = TriMesh::with_flags(mesh.vertices.clone(), mesh.indices.clone(), flags)
            .map_err(|e| format!("{}: {e}", mesh.path.display()))?;
        let closed = is_closed(trimesh.indices());
        if closed {
            // Outward normals: the containment test reads the pseudo-normals' side.
            if signed_volume(trimesh.vertices(), trimesh.indices()) < 0.0 {
                trimesh.reverse();
            }
            let _ = trimesh.set_flags(flags | TriMeshFlags::ORIENTED);
        }
        Ok(Self {
            inner: Arc::new(ExactData {
                bounds: LocalBounds::of(trimesh.vertices()),
                trimesh,
                closed,
                path: mesh.path.clone(),
            }),
        })
    }

    /// Triangles after merging duplicates.
    pub fn triangle_count(&self) -> usize {
        self.inner.trimesh.indices().len()
    }

    /// Whether every edge is shared by exactly two triangles (a closed surface: a solid).
    pub fn is_closed(&self) -> bool {
        self.inner.closed
    }

    /// Its box and sphere (mesh frame).
    pub fn local_bounds(&self) -> &LocalBounds {
        &self.inner.bounds
    }

    /// The mesh file.
    pub fn source(&self) -> &Path {
        &self.inner.path
    }

    /// Whether the point `p` (mesh frame, m) lies inside the solid (closed meshes only;
    /// `false` for an open one).
    pub fn contains_local_point(&self, p: &Point3<f64>) -> bool {
        use parry3d_f64::query::PointQuery;
        self.inner.closed
            && self
                .inner
                .trimesh
                .contains_local_point(Vector::new(p.x, p.y, p.z))
    }

    pub(crate) fn parry(&self) -> &TriMesh {
        &self.inner.trimesh
    }
}

impl PartialEq for ExactMesh {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.inner, &other.inner)
    }
}

impl fmt::Debug for ExactMesh {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ExactMesh")
            .field("source", &self.inner.path)
            .field("triangles", &self.inner.trimesh.indices().len())
            .field("closed", &self.inner.closed)
            .finish()
    }
}

impl MeshData {
    fn exact(&self) -> Result<ExactMesh, String> {
        self.exact.get_or_init(|| ExactMesh::build(self)).clone()
    }
}

/// Every undirected edge used by exactly two triangles. Written here: parry's half-edge
/// topology refuses many closed meshes exported with inconsistent windings, and only
/// closedness is needed.
fn is_closed(indices: &[[u32; 3]]) -> bool {
    let mut uses: HashMap<(u32, u32), u32> = HashMap::with_capacity(indices.len() * 3 / 2);
    for t in indices {
        for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            *uses.entry((a.min(b), a.max(b))).or_insert(0) += 1;
        }
    }
    !uses.is_empty() && uses.values().all(|&n| n == 2)
}

/// Six times the signed volume enclosed (positive for outward windings).
fn signed_volume(vertices: &[Vector], indices: &[[u32; 3]]) -> f64 {
    indices
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| vertices[i as usize]);
            a.dot(b.cross(c))
        })
        .sum()
}

type SoupKey = (PathBuf, [u64; 3]);
type PartsKey = (PathBuf, [u64; 3], MeshMode);

/// The process-wide caches: triangles by file and scale, convex parts by file, scale and mode.
struct Caches {
    soups: HashMap<SoupKey, Arc<MeshData>>,
    parts: HashMap<PartsKey, Arc<[ConvexMesh]>>,
}

fn caches() -> &'static Mutex<Caches> {
    static CACHES: OnceLock<Mutex<Caches>> = OnceLock::new();
    CACHES.get_or_init(|| {
        Mutex::new(Caches {
            soups: HashMap::new(),
            parts: HashMap::new(),
        })
    })
}

/// The convex bodies of the mesh file at `path` with `scale` in `mode` (from the cache,
/// or read and computed now). The error is a sentence naming the file and the reason.
pub(crate) fn convex_parts(
    path: &Path,
    scale: [f64; 3],
    mode: MeshMode,
) -> Result<Arc<[ConvexMesh]>, String> {
    let scale_key = scale.map(f64::to_bits);
    let key = (path.to_path_buf(), scale_key, mode);
    if let Some(parts) = lock().parts.get(&key) {
        return Ok(parts.clone());
    }
    let soup_key = (path.to_path_buf(), scale_key);
    let cached = lock().soups.get(&soup_key).cloned();
    let mesh = match cached {
        Some(m) => m,
        None => {
            // Read outside the lock: another model may be loading another mesh.
            let m = Arc::new(read_mesh(path, scale)?);
            lock().soups.entry(soup_key).or_insert(m).clone()
        }
    };
    let parts: Arc<[ConvexMesh]> = match mode {
        MeshMode::Hull => vec![hull_of(&mesh)?].into(),
        MeshMode::Decomposition => decompose(&mesh)?.into(),
    };
    Ok(lock().parts.entry(key).or_insert(parts).clone())
}

fn lock() -> std::sync::MutexGuard<'static, Caches> {
    // The caches hold only finished entries: a panic elsewhere cannot leave one half-made.
    caches().lock().unwrap_or_else(PoisonError::into_inner)
}

/// Reads every mesh of the file into one triangle list, `scale` applied (a mirroring
/// scale, with a negative determinant, reverses the windings so normals stay outward).
fn read_mesh(path: &Path, scale: [f64; 3]) -> Result<MeshData, String> {
    let show = path.display();
    if !scale.iter().all(|s| s.is_finite() && *s != 0.0) {
        return Err(format!(
            "scale {scale:?} must be three non-zero finite numbers"
        ));
    }
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {show}: {e}"))?;
    let loader = mesh_loader::Loader::default();
    let is_collada = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("dae"));
    let (scene, unit) = match is_collada.then(|| collada_without_unit(&bytes)).flatten() {
        Some((text, unit)) => (loader.load_collada_from_slice(text.as_bytes(), path), unit),
        None => (loader.load_from_slice(&bytes, path), 1.0),
    };
    let scene = scene.map_err(|e| format!("cannot read {show}: {e}"))?;
    let factor = scale.map(|s| s * unit);
    let mut vertices = Vec::new();
    let mut indices = Vec::new();
    let mirrored = scale[0] * scale[1] * scale[2] < 0.0;
    for mesh in &scene.meshes {
        let base =
            u32::try_from(vertices.len()).map_err(|_| format!("{show}: too many vertices"))?;
        vertices.extend(mesh.vertices.iter().map(|v| {
            Vector::new(
                f64::from(v[0]) * factor[0],
                f64::from(v[1]) * factor[1],
                f64::from(v[2]) * factor[2],
            )
        }));
        let n = mesh.vertices.len();
        for f in &mesh.faces {
            if f.iter().any(|&i| i as usize >= n) {
                return Err(format!(
                    "{show}: a face refers to a vertex it does not have"
                ));
            }
            let [a, b, c] = f.map(|i| i + base);
            indices.push(if mirrored { [a, c, b] } else { [a, b, c] });
        }
    }
    if indices.is_empty() {
        return Err(format!("{show} holds no triangles"));
    }
    if let Some(v) = vertices
        .iter()
        .find(|v| !(v.x.is_finite() && v.y.is_finite() && v.z.is_finite()))
    {
        return Err(format!("{show} has a non-finite vertex {v:?}"));
    }
    Ok(MeshData {
        path: path.to_path_buf(),
        scale,
        vertices,
        indices,
        exact: OnceLock::new(),
    })
}

/// A COLLADA document's text with its `<asset><unit meter>` set to 1, and that unit
/// (m); `None` when it has no other unit (or is not UTF-8 XML: read as it is then).
/// Written here because mesh-loader 0.1.13 applies the unit after the node transforms,
/// leaving their translations unscaled; COLLADA (and assimp, which RViz and MoveIt
/// read meshes with) scales the whole scene, so the unit is applied to the vertices
/// once mesh-loader has placed them in file units.
fn collada_without_unit(bytes: &[u8]) -> Option<(String, f64)> {
    let text = std::str::from_utf8(bytes).ok()?;
    let doc = roxmltree::Document::parse(text).ok()?;
    let unit = doc
        .root_element()
        .children()
        .find(|n| n.has_tag_name("asset"))?
        .children()
        .find(|n| n.has_tag_name("unit"))?
        .attribute_node("meter")?;
    let meter: f64 = unit.value().trim().parse().ok()?;
    if meter == 1.0 || !meter.is_finite() || meter <= 0.0 {
        return None;
    }
    let range = unit.range_value();
    let mut fixed = String::with_capacity(text.len());
    fixed.push_str(&text[..range.start]);
    fixed.push('1');
    fixed.push_str(&text[range.end..]);
    Some((fixed, meter))
}

fn convex_part(mesh: &Arc<MeshData>, points: &[Vector], part: Option<usize>) -> Option<ConvexMesh> {
    let hull = ConvexPolyhedron::from_convex_hull(points)?;
    Some(ConvexMesh {
        inner: Arc::new(ConvexPart {
            bounds: LocalBounds::of(hull.points()),
            hull,
            mesh: mesh.clone(),
            part,
        }),
    })
}

fn hull_of(mesh: &Arc<MeshData>) -> Result<ConvexMesh, String> {
    convex_part(mesh, &mesh.vertices, None).ok_or_else(|| {
        format!(
            "{}: no convex hull (its vertices are coplanar or fewer than four)",
            mesh.path.display()
        )
    })
}

/// The V-HACD parts (parry's defaults: 64³ voxels, concavity 0.01; at most
/// [`MAX_DECOMPOSITION_PARTS`]), each part's hull taken over the mesh's own vertices in
/// it; a mesh V-HACD cannot split gives its hull.
fn decompose(mesh: &Arc<MeshData>) -> Result<Vec<ConvexMesh>, String> {
    let params = VHACDParameters {
        max_convex_hulls: MAX_DECOMPOSITION_PARTS,
        ..VHACDParameters::default()
    };
    let vhacd = VHACD::decompose(&params, &mesh.vertices, &mesh.indices, true);
    let parts: Vec<ConvexMesh> = vhacd
        .compute_exact_convex_hulls(&mesh.vertices, &mesh.indices)
        .into_iter()
        .enumerate()
        .filter_map(|(i, (points, _))| convex_part(mesh, &points, Some(i)))
        .collect();
    if parts.is_empty() {
        return hull_of(mesh).map(|h| vec![h]);
    }
    Ok(parts)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit cube's 12 triangles, outward.
    fn cube() -> (Vec<Vector>, Vec<[u32; 3]>) {
        let v: Vec<Vector> = (0..8)
            .map(|i| {
                Vector::new(
                    f64::from(i & 1) - 0.5,
                    f64::from((i >> 1) & 1) - 0.5,
                    f64::from((i >> 2) & 1) - 0.5,
                )
            })
            .collect();
        let idx = vec![
            [0, 2, 1],
            [1, 2, 3],
            [4, 5, 6],
            [5, 7, 6],
            [0, 1, 4],
            [1, 5, 4],
            [2, 6, 3],
            [3, 6, 7],
            [0, 4, 2],
            [2, 4, 6],
            [1, 3, 5],
            [3, 7, 5],
        ];
        (v, idx)
    }

    #[test]
    fn a_closed_cube_contains_its_centre_and_an_open_one_nothing() {
        let (v, idx) = cube();
        assert!(is_closed(&idx));
        assert!(signed_volume(&v, &idx) > 0.0);
        let data = MeshData {
            path: "cube".into(),
            scale: [1.0; 3],
            vertices: v.clone(),
            indices: idx.clone(),
            exact: OnceLock::new(),
        };
        let exact = data.exact().unwrap();
        assert!(exact.is_closed());
        assert!(exact.contains_local_point(&Point3::new(0.1, -0.2, 0.3)));
        assert!(!exact.contains_local_point(&Point3::new(0.6, 0.0, 0.0)));
        // Inward windings are turned outward.
        let inward: Vec<[u32; 3]> = idx.iter().map(|t| [t[0], t[2], t[1]]).collect();
        let flipped = ExactMesh::build(&MeshData {
            indices: inward,
            ..data_like(&data)
        })
        .unwrap();
        assert!(flipped.contains_local_point(&Point3::origin()));
        let open = ExactMesh::build(&MeshData {
            indices: idx[..10].to_vec(),
            ..data_like(&data)
        })
        .unwrap();
        assert!(!open.is_closed() && !open.contains_local_point(&Point3::origin()));
    }

    fn data_like(d: &MeshData) -> MeshData {
        MeshData {
            path: d.path.clone(),
            scale: d.scale,
            vertices: d.vertices.clone(),
            indices: d.indices.clone(),
            exact: OnceLock::new(),
        }
    }

    #[test]
    fn bounds_hold_every_vertex() {
        let (v, _) = cube();
        let b = LocalBounds::of(&v);
        assert_eq!(b.centre, Vector3::zeros());
        assert_eq!(b.half_extents, [0.5; 3]);
        assert!((b.radius - 0.75f64.sqrt()).abs() < 1e-15);
    }
}
