//! Mesh collision geometry: the four file formats (binary and ASCII STL, OBJ, COLLADA
//! with its unit and node transform) and the URDF scale give the hulls the vertices
//! make; `package://` along ROS_PACKAGE_PATH, `file://` and relative URIs; meshes loaded
//! once; convex decomposition; the exact meshes of the ground truth (a body inside a
//! closed mesh is a contact, a hull covers the mesh); passive and mimic joints.

mod collision_support;

use std::path::Path;

use nalgebra::{IsometryMatrix3, Point3, Vector3};
use whole_body_servo::kinematics::{CollisionWorkspace, KinematicsError, PairKind};
use whole_body_servo::model::{
    BaseKind, CollisionModel, CollisionOptions, CollisionShape, MeshMode, ModelError, Obstacle,
    RobotModel,
};

/// The corners and outward triangles of the box `[lo, hi]`.
fn box_mesh(lo: [f64; 3], hi: [f64; 3]) -> (Vec<[f64; 3]>, Vec<[usize; 3]>) {
    let v = (0..8)
        .map(|i| {
            [
                if i & 1 == 0 { lo[0] } else { hi[0] },
                if i & 2 == 0 { lo[1] } else { hi[1] },
                if i & 4 == 0 { lo[2] } else { hi[2] },
            ]
        })
        .collect();
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let t = quads
        .iter()
        .flat_map(|&[a, b, c, d]| [[a, b, c], [a, c, d]])
        .collect();
    (v, t)
}

/// An L-shaped prism `z ∈ [0, h]` over the outline (0,0) (2,0) (2,1) (1,1) (1,2) (0,2)
/// scaled by `s` (m), outward triangles: concave, with its notch at (1..2, 1..2)·s.
fn l_mesh(s: f64, h: f64) -> (Vec<[f64; 3]>, Vec<[usize; 3]>) {
    let outline = [
        (0.0, 0.0),
        (2.0, 0.0),
        (2.0, 1.0),
        (1.0, 1.0),
        (1.0, 2.0),
        (0.0, 2.0),
    ];
    let mut v: Vec<[f64; 3]> = outline.iter().map(|&(x, y)| [x * s, y * s, 0.0]).collect();
    v.extend(outline.iter().map(|&(x, y)| [x * s, y * s, h]));
    let mut t = Vec::new();
    // A fan from corner 0 covers the L (every diagonal from it lies inside).
    for k in 1..5 {
        t.push([0, k + 1, k]); // bottom, facing −z
        t.push([6, 6 + k, 6 + k + 1]); // top, facing +z
    }
    for k in 0..6 {
        let n = (k + 1) % 6;
        t.push([k, n, 6 + n]);
        t.push([k, 6 + n, 6 + k]);
    }
    (v, t)
}

fn normal(v: &[[f64; 3]], t: &[usize; 3]) -> [f64; 3] {
    let p = |i: usize| Vector3::from(v[t[i]]);
    let n = (p(1) - p(0)).cross(&(p(2) - p(0))).normalize();
    [n.x, n.y, n.z]
}

fn write_ascii_stl(path: &Path, (v, t): &(Vec<[f64; 3]>, Vec<[usize; 3]>)) {
    let mut s = String::from("solid test\n");
    for tri in t {
        let n = normal(v, tri);
        s += &format!("facet normal {} {} {}\nouter loop\n", n[0], n[1], n[2]);
        for &i in tri {
            s += &format!("vertex {} {} {}\n", v[i][0], v[i][1], v[i][2]);
        }
        s += "endloop\nendfacet\n";
    }
    s += "endsolid test\n";
    std::fs::write(path, s).unwrap();
}

fn write_binary_stl(path: &Path, (v, t): &(Vec<[f64; 3]>, Vec<[usize; 3]>)) {
    let mut b = vec![0u8; 80];
    b.extend((t.len() as u32).to_le_bytes());
    for tri in t {
        let mut floats = normal(v, tri).to_vec();
        for &i in tri {
            floats.extend(v[i]);
        }
        for f in floats {
            b.extend((f as f32).to_le_bytes());
        }
        b.extend(0u16.to_le_bytes());
    }
    std::fs::write(path, b).unwrap();
}

fn write_obj(path: &Path, (v, t): &(Vec<[f64; 3]>, Vec<[usize; 3]>)) {
    let mut s = String::from("# test\no box\n");
    for p in v {
        s += &format!("v {} {} {}\n", p[0], p[1], p[2]);
    }
    for tri in t {
        s += &format!("f {} {} {}\n", tri[0] + 1, tri[1] + 1, tri[2] + 1);
    }
    std::fs::write(path, s).unwrap();
}

/// COLLADA with `<unit meter>` and a node `<translate>`: the vertices as written are in
/// units of `unit` metres, then moved by `offset` (same units).
fn write_dae(path: &Path, (v, t): &(Vec<[f64; 3]>, Vec<[usize; 3]>), unit: f64, offset: [f64; 3]) {
    let positions: Vec<String> = v.iter().flatten().map(f64::to_string).collect();
    let indices: Vec<String> = t.iter().flatten().map(usize::to_string).collect();
    let s = format!(
        r##"<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="test" meter="{unit}"/><up_axis>Y_UP</up_axis></asset>
  <library_geometries>
    <geometry id="box-mesh" name="box">
      <mesh>
        <source id="box-positions">
          <float_array id="box-positions-array" count="{n}">{positions}</float_array>
          <technique_common>
            <accessor source="#box-positions-array" count="{nv}" stride="3">
              <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
            </accessor>
          </technique_common>
        </source>
        <vertices id="box-vertices"><input semantic="POSITION" source="#box-positions"/></vertices>
        <triangles count="{nt}"><input semantic="VERTEX" source="#box-vertices" offset="0"/><p>{indices}</p></triangles>
      </mesh>
    </geometry>
  </library_geometries>
  <library_visual_scenes>
    <visual_scene id="scene" name="scene">
      <node id="box" name="box"><translate>{ox} {oy} {oz}</translate><instance_geometry url="#box-mesh"/></node>
    </visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#scene"/></scene>
</COLLADA>
"##,
        n = positions.len(),
        nv = v.len(),
        nt = t.len(),
        positions = positions.join(" "),
        indices = indices.join(" "),
        ox = offset[0],
        oy = offset[1],
        oz = offset[2],
    );
    std::fs::write(path, s).unwrap();
}

/// A robot whose root link `body` carries the `<collision>` elements `collisions`, and
/// an arm link `tip` on a revolute joint, written as `robot.urdf` into `dir` and loaded
/// from there (relative mesh paths start at `dir`).
fn mesh_robot(dir: &Path, collisions: &str) -> (RobotModel, whole_body_servo::model::Chain) {
    let text = format!(
        r#"<robot name="meshes">
  <link name="body">{collisions}</link>
  <link name="tip"><collision><geometry><sphere radius="0.01"/></geometry></collision></link>
  <joint name="j" type="revolute"><parent link="body"/><child link="tip"/><origin xyz="0 0 2"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"#
    );
    let path = dir.join("robot.urdf");
    std::fs::write(&path, text).unwrap();
    let model = RobotModel::from_urdf_file(&path).unwrap();
    let chain = model.chain("body", "tip").unwrap();
    (model, chain)
}

fn mesh_element(filename: &str, scale: &str, xyz: &str) -> String {
    format!(
        r#"<collision><origin xyz="{xyz}"/><geometry><mesh filename="{filename}" {scale}/></geometry></collision>"#
    )
}

/// The hull's box in its own frame: `(centre, half extents)`.
fn hull_box(shape: &CollisionShape) -> (Vector3<f64>, [f64; 3]) {
    match shape {
        CollisionShape::ConvexMesh(m) => (m.local_bounds().centre, m.local_bounds().half_extents),
        other => panic!("not a hull: {other:?}"),
    }
}

fn close3(a: &[f64], b: &[f64], tol: f64) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
}

#[test]
fn every_format_and_the_urdf_scale_give_the_hull_of_the_vertices() {
    let dir = tempfile::tempdir().unwrap();
    let meshes = dir.path().join("meshes");
    std::fs::create_dir(&meshes).unwrap();
    let cube = box_mesh([-0.1, -0.2, -0.3], [0.1, 0.2, 0.3]);
    write_binary_stl(&meshes.join("binary.stl"), &cube);
    write_ascii_stl(&meshes.join("ascii.stl"), &cube);
    write_obj(&meshes.join("box.obj"), &cube);
    // In centimetres, moved 10 cm along x by its node.
    let in_cm = box_mesh([-10.0, -20.0, -30.0], [10.0, 20.0, 30.0]);
    write_dae(&meshes.join("box.dae"), &in_cm, 0.01, [10.0, 0.0, 0.0]);
    let elements = [
        mesh_element("meshes/binary.stl", "", "0 0 0"),
        mesh_element("meshes/ascii.stl", r#"scale="2 1 0.5""#, "1 0 0"),
        mesh_element("meshes/box.obj", "", "0 1 0"),
        mesh_element("meshes/box.dae", "", "0 0 1"),
    ]
    .concat();
    let (model, chain) = mesh_robot(dir.path(), &elements);
    let collision = CollisionModel::new(&model, &chain, &CollisionOptions::default()).unwrap();
    let hulls: Vec<_> = collision
        .bodies()
        .iter()
        .filter(|b| b.link() == "body")
        .collect();
    assert_eq!(hulls.len(), 4);
    assert_eq!(collision.summary().counts.mesh_hulls, 4);
    let expect = [
        ([0.0, 0.0, 0.0], [0.1, 0.2, 0.3]),
        ([0.0, 0.0, 0.0], [0.2, 0.2, 0.15]),
        ([0.0, 0.0, 0.0], [0.1, 0.2, 0.3]),
        ([0.1, 0.0, 0.0], [0.1, 0.2, 0.3]),
    ];
    for (b, (centre, half)) in hulls.iter().zip(expect) {
        let (c, h) = hull_box(b.shape());
        // f32 files: exact to ~1e-7 m.
        assert!(
            close3(c.as_slice(), &centre, 1e-6),
            "{:?}: centre {c}",
            b.shape()
        );
        assert!(
            close3(&h, &half, 1e-6),
            "{:?}: half extents {h:?}",
            b.shape()
        );
        let CollisionShape::ConvexMesh(m) = b.shape() else {
            unreachable!()
        };
        assert_eq!(m.points().len(), 8, "{:?}", b.shape());
        assert!(m.source().starts_with(&meshes), "{}", m.source().display());
    }
    // The origins place them: the distance to a sphere obstacle 0.5 m beyond the
    // OBJ's face (its element at y = 1, half extent 0.2) is 0.5 − its radius.
    let ball = Obstacle::new(
        "ball",
        CollisionShape::Sphere { radius: 0.05 },
        IsometryMatrix3::translation(0.0, 1.7, 0.0),
    )
    .unwrap();
    let mut ws = CollisionWorkspace::new(&collision, BaseKind::None, 1);
    ws.compute_clearance(&collision, &[0.0], std::slice::from_ref(&ball))
        .unwrap();
    let obj = ws
        .proximities()
        .iter()
        .find(|p| {
            p.pair
                == PairKind::Obstacle {
                    body: 2,
                    obstacle: 0,
                }
        })
        .unwrap();
    assert!((obj.distance - 0.45).abs() < 1e-6, "{}", obj.distance);
}

#[test]
fn package_uris_are_found_along_the_package_path() {
    let dir = tempfile::tempdir().unwrap();
    // A package whose manifest names it `my_robot`, in a folder of another name.
    let pkg = dir.path().join("src/my_robot_description");
    std::fs::create_dir_all(pkg.join("meshes")).unwrap();
    std::fs::write(
        pkg.join("package.xml"),
        "<?xml version=\"1.0\"?><package format=\"2\"><name>my_robot</name></package>",
    )
    .unwrap();
    write_ascii_stl(&pkg.join("meshes/box.stl"), &box_mesh([-0.1; 3], [0.1; 3]));
    let (model, chain) = mesh_robot(
        dir.path(),
        &mesh_element("package://my_robot/meshes/box.stl", "", "0 0 0"),
    );
    let elsewhere = dir.path().join("elsewhere");
    std::fs::create_dir(&elsewhere).unwrap();
    let options = |path: &Path| CollisionOptions {
        package_path: Some(format!("{}:{}", elsewhere.display(), path.display())),
        ..Default::default()
    };
    let collision = CollisionModel::new(&model, &chain, &options(&dir.path().join("src"))).unwrap();
    assert_eq!(collision.summary().counts.mesh_hulls, 1);

    // Not found: the error names the link, the URI and the folders searched.
    let err = CollisionModel::new(&model, &chain, &options(&elsewhere)).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, ModelError::Mesh { .. }), "{msg}");
    assert!(
        msg.contains("link 'body'")
            && msg.contains("package://my_robot/meshes/box.stl")
            && msg.contains("package 'my_robot' not found")
            && msg.contains(&elsewhere.display().to_string()),
        "{msg}"
    );
    // A package found but a file missing in it: the resolved path.
    let (model, chain) = mesh_robot(
        dir.path(),
        &mesh_element("package://my_robot/meshes/nothing.stl", "", "0 0 0"),
    );
    let msg = CollisionModel::new(&model, &chain, &options(&dir.path().join("src")))
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains(&pkg.join("meshes/nothing.stl").display().to_string()),
        "{msg}"
    );
    // ROS_PACKAGE_PATH unset.
    let unset = CollisionOptions {
        package_path: Some(String::new()),
        ..Default::default()
    };
    let msg = CollisionModel::new(&model, &chain, &unset)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("ROS_PACKAGE_PATH is not set"), "{msg}");
}

#[test]
fn file_uris_and_urdf_text_without_a_file() {
    let dir = tempfile::tempdir().unwrap();
    let stl = dir.path().join("box.stl");
    write_binary_stl(&stl, &box_mesh([-0.1; 3], [0.1; 3]));
    let (model, chain) = mesh_robot(
        dir.path(),
        &mesh_element(&format!("file://{}", stl.display()), "", "0 0 0"),
    );
    let collision = CollisionModel::new(&model, &chain, &CollisionOptions::default()).unwrap();
    assert_eq!(collision.summary().counts.mesh_hulls, 1);

    // Text without a file (`/robot_description`): relative paths start at the current
    // directory, the package root under `cargo test`.
    let text = collision_support::rig_urdf(
        r#"<collision><geometry><mesh filename="tests/collision_support/rig_camera.stl"/></geometry></collision>"#,
    );
    let model = RobotModel::from_urdf_str(&text).unwrap();
    assert!(model.source_dir().is_none());
    let chain = model.chain("base", "tool").unwrap();
    let collision = CollisionModel::new(&model, &chain, &CollisionOptions::default()).unwrap();
    assert_eq!(collision.summary().counts.mesh_hulls, 1);
}

#[test]
fn meshes_are_read_once_and_shared_between_models() {
    let dir = tempfile::tempdir().unwrap();
    write_ascii_stl(&dir.path().join("box.stl"), &box_mesh([-0.1; 3], [0.1; 3]));
    let (model, chain) = mesh_robot(dir.path(), &mesh_element("box.stl", "", "0 0 0"));
    let a = CollisionModel::new(&model, &chain, &CollisionOptions::default()).unwrap();
    // The file is gone: the second model is built from the cache (same data).
    std::fs::remove_file(dir.path().join("box.stl")).unwrap();
    let b = CollisionModel::new(&model, &chain, &CollisionOptions::default()).unwrap();
    assert_eq!(a.bodies()[0].shape(), b.bodies()[0].shape());
    // Another scale is another entry: read again (and missing now).
    let (model, chain) = mesh_robot(
        dir.path(),
        &mesh_element("box.stl", r#"scale="2 2 2""#, "0 0 0"),
    );
    let err = CollisionModel::new(&model, &chain, &CollisionOptions::default()).unwrap_err();
    assert!(err.to_string().contains("box.stl"), "{err}");
}

#[test]
fn a_decomposition_follows_a_concave_mesh_and_its_parts_are_bodies_of_the_link() {
    let dir = tempfile::tempdir().unwrap();
    write_ascii_stl(&dir.path().join("l.stl"), &l_mesh(0.1, 0.1));
    let (model, chain) = mesh_robot(dir.path(), &mesh_element("l.stl", "", "0 0 0"));
    let hull = CollisionModel::new(&model, &chain, &CollisionOptions::default()).unwrap();
    let decomposed = |options: CollisionOptions| {
        let m = CollisionModel::new(&model, &chain, &options).unwrap();
        assert_eq!(m.summary().counts.mesh_hulls, 0);
        assert!(
            m.summary().counts.decomposition_parts >= 2,
            "{}",
            m.summary()
        );
        m
    };
    let global = decomposed(CollisionOptions {
        mesh_mode: MeshMode::Decomposition,
        ..Default::default()
    });
    let listed = decomposed(CollisionOptions {
        decomposition_links: ["body".to_owned()].into(),
        ..Default::default()
    });
    assert_eq!(global.bodies().len(), listed.bodies().len());
    for b in global.bodies().iter().filter(|b| b.link() == "body") {
        let CollisionShape::ConvexMesh(m) = b.shape() else {
            panic!("{:?}", b.shape())
        };
        assert!(m.decomposition_part().is_some());
        // Every part lies within the L's box.
        for p in m.points() {
            assert!(
                (-1e-6..=0.2 + 1e-6).contains(&p.x) && (-1e-6..=0.2 + 1e-6).contains(&p.y),
                "{p}"
            );
        }
    }
    // A ball in the notch: inside the hull, clear of the parts and of the exact mesh.
    let ball = Obstacle::new(
        "ball",
        CollisionShape::Sphere { radius: 0.01 },
        IsometryMatrix3::translation(0.13, 0.13, 0.05),
    )
    .unwrap();
    let nearest = |m: &CollisionModel| {
        let mut ws = CollisionWorkspace::new(m, BaseKind::None, 1);
        ws.compute_clearance(m, &[0.0], std::slice::from_ref(&ball))
            .unwrap();
        ws.proximities()
            .iter()
            .filter(|p| matches!(p.pair, PairKind::Obstacle { body, .. } if m.bodies()[body].link() == "body"))
            .map(|p| p.distance)
            .fold(f64::INFINITY, f64::min)
    };
    let exact = global.with_exact_meshes().unwrap();
    // The parts of one mesh are one exact body.
    assert_eq!(exact.summary().counts.exact_meshes, 1);
    assert_eq!(exact.summary().counts.decomposition_parts, 0);
    let (d_hull, d_parts, d_exact) = (nearest(&hull), nearest(&global), nearest(&exact));
    assert!(d_hull < 0.0, "hull {d_hull}");
    // The notch's sides y = 0.1 and x = 0.1 are 0.03 from its centre.
    let truth = 0.03 - 0.01;
    assert!((d_exact - truth).abs() < 1e-6, "exact {d_exact} vs {truth}");
    assert!(
        d_parts > 0.0 && d_parts <= d_exact + 1e-9,
        "parts {d_parts}, exact {d_exact}"
    );
}

#[test]
fn the_exact_model_counts_a_body_inside_a_closed_mesh_as_a_contact() {
    let dir = tempfile::tempdir().unwrap();
    write_binary_stl(
        &dir.path().join("shell.stl"),
        &box_mesh([-0.3; 3], [0.3; 3]),
    );
    let (model, chain) = mesh_robot(dir.path(), &mesh_element("shell.stl", "", "0 0 0"));
    let hull = CollisionModel::new(&model, &chain, &CollisionOptions::default()).unwrap();
    let exact = hull.with_exact_meshes().unwrap();
    let CollisionShape::ExactMesh(mesh) = exact.bodies()[0].shape() else {
        panic!("{:?}", exact.bodies()[0].shape())
    };
    assert!(mesh.is_closed() && mesh.triangle_count() == 12);
    assert!(mesh.contains_local_point(&Point3::new(0.1, 0.2, -0.25)));
    let clearance = |m: &CollisionModel, at: [f64; 3]| {
        let ball = Obstacle::new(
            "ball",
            CollisionShape::Sphere { radius: 0.05 },
            IsometryMatrix3::translation(at[0], at[1], at[2]),
        )
        .unwrap();
        let mut ws = CollisionWorkspace::new(m, BaseKind::None, 1);
        let c = ws.compute_clearance(m, &[0.0], &[ball]).unwrap();
        let d = ws
            .proximities()
            .iter()
            .find(|p| {
                p.pair
                    == PairKind::Obstacle {
                        body: 0,
                        obstacle: 0,
                    }
            })
            .unwrap()
            .distance;
        (d, c.is_colliding())
    };
    // Inside: 0.2 m from every face; the hull and the exact shell agree it is a contact.
    let (d_hull, hit_hull) = clearance(&hull, [0.0, 0.0, 0.05]);
    let (d_exact, hit_exact) = clearance(&exact, [0.0, 0.0, 0.05]);
    assert!(hit_hull && hit_exact, "{d_hull} {d_exact}");
    // (f32 vertices: exact to ~1e-7 m.)
    assert!((d_exact + 0.2).abs() < 1e-6, "{d_exact}");
    // Outside, 0.25 m from the +x face: the same distance both ways.
    let (d_hull, _) = clearance(&hull, [0.6, 0.0, 0.0]);
    let (d_exact, hit) = clearance(&exact, [0.6, 0.0, 0.0]);
    assert!(!hit && (d_exact - 0.25).abs() < 1e-6 && (d_hull - 0.25).abs() < 1e-6);
    // Through a face: a contact.
    assert!(clearance(&exact, [0.3, 0.0, 0.0]).1);
    // A mesh is no obstacle.
    let err = Obstacle::new(
        "m",
        exact.bodies()[0].shape().clone(),
        IsometryMatrix3::identity(),
    )
    .unwrap_err();
    assert!(
        err.to_string().contains("a mesh cannot be an obstacle"),
        "{err}"
    );
}

/// A base with an arm (`wrist`, the chain's joint), a passive pan sensor on the base and
/// two fingers past the tip: `finger_l` passive, `finger_r` mimicking it mirrored, and
/// `thumb` mimicking the chain's wrist.
const GRIPPER: &str = r#"<robot name="gripper">
  <link name="base"><collision><geometry><box size="0.2 0.2 0.2"/></geometry></collision></link>
  <link name="hand"><collision><geometry><box size="0.05 0.1 0.02"/></geometry></collision></link>
  <link name="finger_l"><collision><origin xyz="0 0 0.03"/><geometry><box size="0.01 0.01 0.04"/></geometry></collision></link>
  <link name="finger_r"><collision><origin xyz="0 0 0.03"/><geometry><box size="0.01 0.01 0.04"/></geometry></collision></link>
  <link name="thumb"><collision><origin xyz="0.03 0 0"/><geometry><sphere radius="0.01"/></geometry></collision></link>
  <link name="sensor"><collision><origin xyz="0.05 0 0"/><geometry><sphere radius="0.02"/></geometry></collision></link>
  <joint name="wrist" type="revolute"><parent link="base"/><child link="hand"/><origin xyz="0 0 0.5"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="finger_l_joint" type="prismatic"><parent link="hand"/><child link="finger_l"/><origin xyz="0 0.02 0.01"/><axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="1" velocity="1"/></joint>
  <joint name="finger_r_joint" type="prismatic"><parent link="hand"/><child link="finger_r"/><origin xyz="0 -0.02 0.01"/><axis xyz="0 1 0"/><limit lower="-0.04" upper="0" effort="1" velocity="1"/><mimic joint="finger_l_joint" multiplier="-1"/></joint>
  <joint name="thumb_joint" type="revolute"><parent link="hand"/><child link="thumb"/><origin xyz="0 0 0.02"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/><mimic joint="wrist" multiplier="0.5" offset="0.1"/></joint>
  <joint name="sensor_pan" type="continuous"><parent link="base"/><child link="sensor"/><origin xyz="0 0 0.2"/><axis xyz="0 0 1"/></joint>
</robot>"#;

#[test]
fn passive_joints_place_their_bodies_and_mimic_joints_follow() {
    let model = RobotModel::from_urdf_str(GRIPPER).unwrap();
    let chain = model.chain("base", "hand").unwrap();
    let collision = CollisionModel::new(&model, &chain, &CollisionOptions::default()).unwrap();
    let names: Vec<_> = collision
        .passive_joints()
        .iter()
        .map(|j| j.name())
        .collect();
    // In the order the tree walk from the chain root meets them.
    assert_eq!(
        names,
        [
            "sensor_pan",
            "finger_l_joint",
            "finger_r_joint",
            "thumb_joint"
        ]
    );
    let mimic = collision.passive_joints()[2].mimic().unwrap();
    assert_eq!(
        (mimic.joint.as_str(), mimic.multiplier, mimic.offset),
        ("finger_l_joint", -1.0, 0.0)
    );
    // Only bodies the arm moves apart are pairs: nothing between the fingers, the
    // thumb and the hand (one segment), nor between the sensor and the base (the root).
    for &[a, b] in collision.self_collision_pairs() {
        let (la, lb) = (collision.bodies()[a].link(), collision.bodies()[b].link());
        assert!(
            (la == "base" || la == "sensor") != (lb == "base" || lb == "sensor"),
            "{la}–{lb}"
        );
    }
    let mut ws = CollisionWorkspace::new(&collision, BaseKind::None, 0);
    let pose_of = |ws: &CollisionWorkspace, link: &str| {
        let i = collision
            .bodies()
            .iter()
            .position(|b| b.link() == link)
            .unwrap();
        ws.body_poses()[i].translation.vector
    };
    let wrist = 0.6;
    // finger_r's entry is ignored (it mimics); the continuous sensor is not clamped.
    ws.set_passive_positions(&collision, &[4.0, 0.03, 9.0, 9.0])
        .unwrap();
    ws.compute_clearance(&collision, &[wrist], &[]).unwrap();
    let q = ws.passive_positions();
    assert_eq!(q[0], 4.0);
    assert_eq!(q[1], 0.03);
    assert_eq!(q[2], -0.03);
    assert!((q[3] - (0.5 * wrist + 0.1)).abs() < 1e-15);
    let turn =
        |a: f64, v: Vector3<f64>| nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), a) * v;
    let near = |a: Vector3<f64>, b: Vector3<f64>| (a - b).norm() < 1e-12;
    assert!(near(
        pose_of(&ws, "finger_l"),
        Vector3::new(0.0, 0.0, 0.5) + turn(wrist, Vector3::new(0.0, 0.05, 0.04))
    ));
    assert!(near(
        pose_of(&ws, "finger_r"),
        Vector3::new(0.0, 0.0, 0.5) + turn(wrist, Vector3::new(0.0, -0.05, 0.04))
    ));
    assert!(near(
        pose_of(&ws, "thumb"),
        Vector3::new(0.0, 0.0, 0.52) + turn(wrist + q[3], Vector3::new(0.03, 0.0, 0.0))
    ));
    assert!(near(
        pose_of(&ws, "sensor"),
        Vector3::new(0.0, 0.0, 0.2) + turn(4.0, Vector3::new(0.05, 0.0, 0.0))
    ));
    // Beyond its limits a joint is clamped.
    ws.set_passive_positions(&collision, &[0.0, 1.0, 0.0, 0.0])
        .unwrap();
    assert_eq!(ws.passive_positions()[1], 0.04);
    // Bad input: an error, the positions kept.
    assert!(matches!(
        ws.set_passive_positions(&collision, &[0.0; 3]),
        Err(KinematicsError::SizeMismatch {
            given: 3,
            required: 4,
            ..
        })
    ));
    assert!(matches!(
        ws.set_passive_positions(&collision, &[0.0, f64::NAN, 0.0, 0.0]),
        Err(KinematicsError::NonFinite { ref joint, .. }) if joint == "finger_l_joint"
    ));
    assert_eq!(ws.passive_positions()[1], 0.04);

    // A mimic of a joint that does not exist is an error with the closest name.
    let broken = GRIPPER.replace(
        r#"<mimic joint="finger_l_joint""#,
        r#"<mimic joint="finger_joint_l""#,
    );
    let model = RobotModel::from_urdf_str(&broken).unwrap();
    let chain = model.chain("base", "hand").unwrap();
    let msg = CollisionModel::new(&model, &chain, &CollisionOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("'finger_joint_l'") && msg.contains("did you mean 'finger_l_joint'"),
        "{msg}"
    );
}
