//! Fuzz target: the URDF loader (`model::urdf`) and what runs on its chains. Inputs
//! are `robots/mbot.urdf` and `tests/models/oblique.urdf` mutated as XML trees —
//! elements dropped, duplicated and renamed, attributes dropped, added and altered
//! (numbers to NaN/inf/huge/garbage, one component of a vector, names to other
//! names: loops, two parents, dangling links, joint types) — and, in some cases, a
//! few raw byte mutations of the text. Each accepted model builds the chain from its
//! first link to every link; each chain gets random configurations inside and
//! outside its limits and FK and Jacobians on them. See `fuzz_support` for the
//! properties and `FUZZ_CASES`.

mod fuzz_support;

use fuzz_support::{Outcome, Target, mutate_bytes, names_one_of, nasty_number, run};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use whole_body_servo::kinematics::{ChainWorkspace, compute_jacobian};
use whole_body_servo::model::{LimitRegion, RobotModel, fill_random_configuration};

/// An XML element as an owned tree.
#[derive(Debug, Clone)]
struct Element {
    name: String,
    attributes: Vec<(String, String)>,
    children: Vec<Element>,
}

fn owned(node: roxmltree::Node<'_, '_>) -> Element {
    Element {
        name: node.tag_name().name().to_owned(),
        attributes: node
            .attributes()
            .map(|a| (a.name().to_owned(), a.value().to_owned()))
            .collect(),
        children: node
            .children()
            .filter(|c| c.is_element())
            .map(owned)
            .collect(),
    }
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn write(e: &Element, out: &mut String) {
    out.push('<');
    out.push_str(&e.name);
    for (k, v) in &e.attributes {
        out.push_str(&format!(" {k}=\"{}\"", escape(v)));
    }
    if e.children.is_empty() {
        out.push_str("/>");
        return;
    }
    out.push('>');
    for c in &e.children {
        write(c, out);
    }
    out.push_str(&format!("</{}>", e.name));
}

/// Every element's path (child indices from the root).
fn paths(e: &Element, at: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
    out.push(at.clone());
    for (i, c) in e.children.iter().enumerate() {
        at.push(i);
        paths(c, at, out);
        at.pop();
    }
}

fn get_mut<'a>(e: &'a mut Element, path: &[usize]) -> &'a mut Element {
    match path.split_first() {
        None => e,
        Some((i, rest)) => get_mut(&mut e.children[*i], rest),
    }
}

/// Names used in the document (links, joints), for renaming into each other.
fn names(e: &Element, out: &mut Vec<String>) {
    for (k, v) in &e.attributes {
        if k == "name" || k == "link" {
            out.push(v.clone());
        }
    }
    for c in &e.children {
        names(c, out);
    }
}

const TAGS: &[&str] = &[
    "robot",
    "link",
    "joint",
    "parent",
    "child",
    "origin",
    "axis",
    "limit",
    "mimic",
    "inertial",
    "visual",
    "collision",
    "geometry",
    "box",
    "transmission",
    "material",
    "x",
];
const JOINT_TYPES: &[&str] = &[
    "revolute",
    "continuous",
    "prismatic",
    "fixed",
    "floating",
    "planar",
    "",
    "spherical",
];
const ATTRIBUTES: &[&str] = &[
    "name", "type", "link", "xyz", "rpy", "lower", "upper", "velocity", "effort", "joint",
];

fn mutate_attribute_value(
    rng: &mut ChaCha8Rng,
    key: &str,
    value: &str,
    names: &[String],
) -> String {
    match key {
        "type" => JOINT_TYPES[rng.random_range(0..JOINT_TYPES.len())].to_owned(),
        "name" | "link" | "joint" if !names.is_empty() && rng.random_bool(0.7) => {
            names[rng.random_range(0..names.len())].clone()
        }
        _ => {
            let parts: Vec<&str> = value.split_whitespace().collect();
            if parts.len() > 1 && rng.random_bool(0.6) {
                // One component of a vector.
                let mut parts: Vec<String> = parts.iter().map(|p| (*p).to_owned()).collect();
                let i = rng.random_range(0..parts.len());
                parts[i] = nasty_number(rng);
                if rng.random_bool(0.1) {
                    parts.pop();
                }
                parts.join(" ")
            } else {
                nasty_number(rng)
            }
        }
    }
}

fn mutate(rng: &mut ChaCha8Rng, root: &mut Element) {
    let mut all = Vec::new();
    paths(root, &mut Vec::new(), &mut all);
    let mut known = Vec::new();
    names(root, &mut known);
    let path = all[rng.random_range(0..all.len())].clone();
    match rng.random_range(0..8) {
        0 if !path.is_empty() => {
            let (last, parent) = path.split_last().unwrap();
            get_mut(root, parent).children.remove(*last);
        }
        1 if !path.is_empty() => {
            let (last, parent) = path.split_last().unwrap();
            let parent = get_mut(root, parent);
            let mut copy = parent.children[*last].clone();
            if rng.random_bool(0.5) {
                // A duplicate with another name: a second joint onto the same link, …
                if let Some(a) = copy.attributes.iter_mut().find(|(k, _)| k == "name") {
                    a.1.push_str("_dup");
                }
            }
            let to = rng.random_range(0..=parent.children.len());
            parent.children.insert(to, copy);
        }
        2 => {
            let e = get_mut(root, &path);
            e.name = TAGS[rng.random_range(0..TAGS.len())].to_owned();
        }
        3 => {
            let e = get_mut(root, &path);
            if !e.attributes.is_empty() {
                let i = rng.random_range(0..e.attributes.len());
                e.attributes.remove(i);
            }
        }
        4 => {
            let e = get_mut(root, &path);
            let key = ATTRIBUTES[rng.random_range(0..ATTRIBUTES.len())].to_owned();
            if !e.attributes.iter().any(|(k, _)| *k == key) {
                let value = mutate_attribute_value(rng, &key, "0 0 0", &known);
                e.attributes.push((key, value));
            }
        }
        _ => {
            let e = get_mut(root, &path);
            if !e.attributes.is_empty() {
                let i = rng.random_range(0..e.attributes.len());
                let (key, value) = e.attributes[i].clone();
                e.attributes[i].1 = mutate_attribute_value(rng, &key, &value, &known);
            }
        }
    }
}

fn seeds() -> Vec<Element> {
    ["robots/mbot.urdf", "tests/models/oblique.urdf"]
        .iter()
        .map(|p| {
            let text =
                std::fs::read_to_string(format!("{}/{p}", env!("CARGO_MANIFEST_DIR"))).unwrap();
            owned(roxmltree::Document::parse(&text).unwrap().root_element())
        })
        .collect()
}

/// Loads `text` and runs chains, sampling, FK and Jacobians on what loads.
fn check(text: &str) -> Result<Outcome, String> {
    let model = match RobotModel::from_urdf_str(text) {
        Ok(m) => m,
        Err(e) => {
            return names_one_of(&e.to_string(), &["URDF", "joint '", "link '", "<robot>"]);
        }
    };
    let Some(root) = model.link_names().first().cloned() else {
        return Ok(Outcome::Accepted);
    };
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut outcome = Outcome::Accepted;
    for tip in model.link_names().to_vec() {
        let chain = match model.chain(&root, &tip) {
            Ok(c) => c,
            Err(e) => {
                names_one_of(&e.to_string(), &["joint '", "link '", "URDF"])?;
                outcome = Outcome::Rejected;
                continue;
            }
        };
        let mut ws = ChainWorkspace::new(&chain);
        let mut q = vec![0.0; chain.dof()];
        for region in [LimitRegion::Inside, LimitRegion::Outside] {
            fill_random_configuration(&chain, region, &mut rng, &mut q);
            if q.iter().any(|v| !v.is_finite()) {
                return Err(format!("non-finite random configuration {q:?} for {tip}"));
            }
            // Huge origins may overflow to non-finite poses: no panic is the property.
            let _ = compute_jacobian(&chain, &mut ws, &q);
        }
    }
    Ok(outcome)
}

#[test]
fn fuzz_urdf_loader() {
    let seeds = seeds();
    let target = Target::new("urdf");
    run(
        &target,
        |rng| {
            let mut root = seeds[rng.random_range(0..seeds.len())].clone();
            for _ in 0..rng.random_range(1..=4) {
                mutate(rng, &mut root);
            }
            let mut text = String::from("<?xml version=\"1.0\"?>\n");
            write(&root, &mut text);
            if rng.random_bool(0.1) {
                let mut bytes = text.into_bytes();
                mutate_bytes(rng, &mut bytes);
                text = String::from_utf8_lossy(&bytes).into_owned();
            }
            text
        },
        |text| check(text),
    );
}

#[test]
fn the_unmutated_seeds_load() {
    for seed in seeds() {
        let mut text = String::new();
        write(&seed, &mut text);
        RobotModel::from_urdf_str(&text).unwrap();
        assert!(check(&text).is_ok());
    }
}
