//! Fuzz target: the YAML loaders — the robot config (`RobotConfig`, robots/mbot.yaml),
//! the controller parameters (`ControlConfig` → `ControlParams`, config/mbot.yaml),
//! the node's private parameters (`NodeSettings::from_private_params`), the
//! Dynamixel joint table (`DriverConfig`) and the experiment's real-robot-like model
//! (`RealLikeConfig`, config/real_like.yaml). Inputs are those files parsed to YAML
//! trees and mutated — entries dropped, added (unknown and misspelt keys) and
//! duplicated, values replaced by nasty numbers (`.nan`, `.inf`, `1e309`, …) and by
//! values of other types, lists lengthened and shortened — and, in some cases, the
//! text mutated byte by byte. Accepted parameters must be finite where the loaders
//! promise it; rejections must name a key, a joint, or the line. See `fuzz_support`.
#![cfg(feature = "ros")]

mod fuzz_support;

use std::path::PathBuf;

use fuzz_support::{NASTY_NUMBERS, Outcome, Target, mutate_bytes, names_one_of, run};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use serde_norway::{Mapping, Value};
use whole_body_servo::control::{ControlConfig, MAX_RATE, MIN_RATE};
use whole_body_servo::dynamixel::DriverConfig;
use whole_body_servo::model::{Chain, RobotConfig};
use whole_body_servo::servo::NodeSettings;
use whole_body_servo::servo::settings::MAX_TIMEOUT;
use whole_body_servo::sim::real_like::RealLikeConfig;

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(path)
}

fn load(path: &str) -> Value {
    serde_norway::from_str(&std::fs::read_to_string(repo(path)).unwrap()).unwrap()
}

/// YAML spellings of nasty numbers (`.nan`, `.inf` are YAML's), and other scalars.
fn nasty_scalar(rng: &mut ChaCha8Rng) -> Value {
    const YAML: &[&str] = &[
        ".nan",
        ".inf",
        "-.inf",
        "1e309",
        "-1e309",
        "1e308",
        "5e-324",
        "0",
        "-0",
        "-1",
        "4294967296",
        "18446744073709551616",
        "true",
        "null",
        "~",
        "''",
        "'x'",
        "[]",
        "{}",
        "0x7fffffff",
        "-2147483649",
    ];
    let text = if rng.random_bool(0.7) {
        YAML[rng.random_range(0..YAML.len())].to_owned()
    } else {
        format!(
            "'{}'",
            NASTY_NUMBERS[rng.random_range(0..NASTY_NUMBERS.len())]
        )
    };
    serde_norway::from_str(&text).unwrap_or(Value::Null)
}

/// Every node's path: mapping keys and sequence indices.
#[derive(Debug, Clone)]
enum Step {
    Key(Value),
    Index(usize),
}

fn paths(v: &Value, at: &mut Vec<Step>, out: &mut Vec<Vec<Step>>) {
    out.push(at.clone());
    match v {
        Value::Mapping(m) => {
            for (k, child) in m {
                at.push(Step::Key(k.clone()));
                paths(child, at, out);
                at.pop();
            }
        }
        Value::Sequence(s) => {
            for (i, child) in s.iter().enumerate() {
                at.push(Step::Index(i));
                paths(child, at, out);
                at.pop();
            }
        }
        _ => {}
    }
}

fn get_mut<'a>(v: &'a mut Value, path: &[Step]) -> Option<&'a mut Value> {
    let Some((first, rest)) = path.split_first() else {
        return Some(v);
    };
    let child = match (v, first) {
        (Value::Mapping(m), Step::Key(k)) => m.get_mut(k)?,
        (Value::Sequence(s), Step::Index(i)) => s.get_mut(*i)?,
        _ => return None,
    };
    get_mut(child, rest)
}

fn misspell(rng: &mut ChaCha8Rng, key: &str) -> String {
    let mut chars: Vec<char> = key.chars().collect();
    if chars.is_empty() {
        return "x".into();
    }
    let i = rng.random_range(0..chars.len());
    match rng.random_range(0..3) {
        0 => {
            chars.remove(i);
        }
        1 => chars.insert(i, 'x'),
        _ => chars[i] = chars[i].to_ascii_uppercase(),
    }
    chars.into_iter().collect()
}

fn mutate(rng: &mut ChaCha8Rng, root: &mut Value) {
    let mut all = Vec::new();
    paths(root, &mut Vec::new(), &mut all);
    let path = all[rng.random_range(0..all.len())].clone();
    let Some(node) = get_mut(root, &path) else {
        return;
    };
    match rng.random_range(0..8) {
        0..=2 => *node = nasty_scalar(rng),
        3 => match node {
            Value::Mapping(m) if !m.is_empty() => {
                let k = m.keys().nth(rng.random_range(0..m.len())).unwrap().clone();
                m.remove(&k);
            }
            Value::Sequence(s) if !s.is_empty() => {
                s.remove(rng.random_range(0..s.len()));
            }
            _ => *node = Value::Null,
        },
        4 => match node {
            Value::Mapping(m) if !m.is_empty() => {
                let k = m.keys().nth(rng.random_range(0..m.len())).unwrap().clone();
                let v = m.get(&k).cloned().unwrap();
                let typo = misspell(rng, k.as_str().unwrap_or("key"));
                m.insert(Value::String(typo), v);
            }
            Value::Sequence(s) if !s.is_empty() => {
                let v = s[rng.random_range(0..s.len())].clone();
                s.insert(rng.random_range(0..=s.len()), v);
            }
            _ => *node = Value::Sequence(vec![node.clone(); rng.random_range(0..3)]),
        },
        5 => {
            // Another type: a list, a mapping, a string.
            *node = match rng.random_range(0..3) {
                0 => Value::Sequence(vec![nasty_scalar(rng)]),
                1 => {
                    let mut m = Mapping::new();
                    m.insert("x".into(), nasty_scalar(rng));
                    Value::Mapping(m)
                }
                _ => Value::String("fast".into()),
            }
        }
        6 => {
            // Move a value under another key (values of the right type in wrong places).
            let mut other = Vec::new();
            paths(root, &mut Vec::new(), &mut other);
            let from = other[rng.random_range(0..other.len())].clone();
            let value = get_mut(root, &from).map(|v| v.clone());
            if let (Some(value), Some(node)) = (value, get_mut(root, &path)) {
                *node = value;
            }
        }
        _ => {
            if let Value::Sequence(s) = node {
                s.truncate(rng.random_range(0..=s.len()));
            } else {
                *node = nasty_scalar(rng);
            }
        }
    }
}

/// Every key and string in `v` (what an error may name).
fn words(v: &Value, out: &mut Vec<String>) {
    match v {
        Value::Mapping(m) => {
            for (k, child) in m {
                if let Some(k) = k.as_str() {
                    out.push(k.to_owned());
                }
                words(child, out);
            }
        }
        Value::Sequence(s) => s.iter().for_each(|c| words(c, out)),
        Value::String(s) => out.push(s.clone()),
        _ => {}
    }
}

/// Which loader a case goes to.
#[derive(Debug, Clone, Copy)]
enum Loader {
    Robot,
    Control,
    Node,
    Dynamixel,
    RealLike,
}

#[derive(Debug)]
struct Case {
    loader: Loader,
    text: String,
    /// Keys and strings of the seed and the mutated tree.
    vocabulary: Vec<String>,
}

/// Runs `case`'s loader; `Err` for a property violation.
fn check(case: &Case, chain: &Chain, dir: &std::path::Path) -> Result<Outcome, String> {
    let mut vocabulary: Vec<&str> = case.vocabulary.iter().map(String::as_str).collect();
    // Syntax errors name their place (line, column, position) or at least the text
    // they are in (`<string>`: serde_norway gives no position for some control
    // characters); I/O errors their file.
    vocabulary.extend([
        "<string>",
        "cannot read",
        "position",
        "line",
        "column",
        "field",
        "joint",
        "YAML",
        "mapping",
        "parameter",
    ]);
    let error = match case.loader {
        Loader::Robot => {
            let path = dir.join("robot.yaml");
            std::fs::write(&path, &case.text).map_err(|e| e.to_string())?;
            RobotConfig::from_file(&path)
                .and_then(|cfg| {
                    let (_, chain) = cfg.load_chain()?;
                    for name in cfg.configurations.keys() {
                        if let Ok(q) = cfg.configuration(name, &chain) {
                            if q.iter().any(|v| !v.is_finite()) || q.len() != chain.dof() {
                                return Ok(Some(format!("configuration {name}: {q:?}")));
                            }
                        }
                    }
                    Ok(None)
                })
                .map_err(|e| e.to_string())
        }
        Loader::Control => ControlConfig::from_yaml_str(&case.text)
            .and_then(|c| c.params(chain))
            .map(|p| (!(p.dt().is_finite() && p.dt() > 0.0)).then(|| format!("dt {}", p.dt())))
            .map_err(|e| e.to_string()),
        // The node gets its parameters from the parameter server, already parsed: text
        // that is not YAML is this harness's to reject, not the loader's.
        Loader::Node => serde_norway::from_str::<Value>(&case.text)
            .map_err(|_| "YAML".to_owned())
            .and_then(|v| {
                NodeSettings::from_private_params(&v)
                    .map_err(|e| e.to_string())
                    .and_then(|(s, c)| {
                        let p = c.params(chain).map_err(|e| e.to_string())?;
                        let timeout_ok =
                            s.joint_state_timeout > 0.0 && s.joint_state_timeout <= MAX_TIMEOUT;
                        let rate_ok = (MIN_RATE..=MAX_RATE).contains(&p.rate);
                        let bad = !(timeout_ok && rate_ok);
                        Ok(bad.then(|| format!("accepted {s:?}")))
                    })
            }),
        Loader::Dynamixel => DriverConfig::from_yaml_str(&case.text)
            .map(|c| {
                let finite = c.rate.is_finite()
                    && c.joints.iter().all(|j| {
                        j.position_limits.0.is_finite()
                            && j.position_limits.1.is_finite()
                            && j.velocity_limit.is_finite()
                    });
                (!finite).then(|| format!("accepted non-finite values: {c:?}"))
            })
            .map_err(|e| e.to_string()),
        Loader::RealLike => RealLikeConfig::from_yaml_str(&case.text, "<string>")
            .map(|c| {
                let f = c.faults();
                let p = f.perception.unwrap_or_default();
                let numbers = [
                    p.position_noise,
                    p.orientation_noise,
                    p.detection_rate,
                    p.latency,
                    f.view.max_range,
                    f.view.occluder_margin,
                    f.view.marker_clearance,
                    f.joints.encoder_noise,
                    f.joints.backlash,
                    f.calibration.joint_offset,
                    f.calibration.camera_position,
                    f.calibration.camera_orientation,
                ];
                let ok = numbers.iter().all(|v| v.is_finite() && *v >= 0.0)
                    && p.detection_rate > 0.0
                    && (0.0..1.0).contains(&p.rate_jitter);
                (!ok).then(|| format!("accepted {c:?}"))
            })
            .map_err(|e| e.to_string()),
    };
    match error {
        Ok(None) => Ok(Outcome::Accepted),
        Ok(Some(violation)) => Err(violation),
        Err(message) => names_one_of(&message, &vocabulary),
    }
}

#[test]
fn fuzz_yaml_loaders() {
    let mut robot = load("robots/mbot.yaml");
    robot["urdf"] = Value::String(repo("robots/mbot.urdf").display().to_string());
    let mut control = load("config/mbot.yaml");
    control["urdf_file"] = Value::String(repo("robots/mbot.urdf").display().to_string());
    let mut node = control.clone();
    for (k, v) in [
        ("goal_frame", "box"),
        ("joint_state_timeout", "0.25"),
        ("goal_hold_timeout", "1.0"),
        ("error_timeout", "1.0"),
        ("success_hold_time", "0.3"),
        ("ee_marker_filter_time", "0.5"),
        ("goal_filter", "average"),
        ("goal_filter_time", "0.5"),
        ("goal_outlier_distance", "0.05"),
        ("goal_offset", "[0, 0, 0.1, 0, 0, 0]"),
        ("trigger", "joint_states"),
    ] {
        node[k] = serde_norway::from_str(v).unwrap();
    }
    let dynamixel = load("config/cyton_gamma_1500_dynamixel.yaml");
    let real_like = load("config/real_like.yaml");
    let seeds = [
        (Loader::Robot, robot),
        (Loader::Control, control),
        (Loader::Node, node),
        (Loader::Dynamixel, dynamixel),
        (Loader::RealLike, real_like),
    ];
    let chain = RobotConfig::from_file(repo("robots/mbot.yaml"))
        .unwrap()
        .load_chain()
        .unwrap()
        .1;
    let dir = fuzz_support::scratch_dir();
    run(
        &Target::new("yaml"),
        |rng| {
            let (loader, seed) = &seeds[rng.random_range(0..seeds.len())];
            let mut tree = seed.clone();
            for _ in 0..rng.random_range(1..=3) {
                mutate(rng, &mut tree);
            }
            let mut vocabulary = Vec::new();
            words(seed, &mut vocabulary);
            words(&tree, &mut vocabulary);
            let mut text = serde_norway::to_string(&tree).unwrap_or_default();
            if rng.random_bool(0.1) {
                // A duplicate key, which serde_norway's maps cannot hold.
                if let Some(line) = text.lines().find(|l| !l.starts_with([' ', '-'])) {
                    text = format!("{text}{line}\n");
                }
            }
            if rng.random_bool(0.1) {
                let mut bytes = text.into_bytes();
                mutate_bytes(rng, &mut bytes);
                text = String::from_utf8_lossy(&bytes).into_owned();
            }
            vocabulary.retain(|w| w.len() >= 2);
            Case {
                loader: *loader,
                text,
                vocabulary,
            }
        },
        |case| check(case, &chain, dir.path()),
    );
}

#[test]
fn regression_an_empty_urdf_path_names_the_key() {
    // Found by the fuzzer (FUZZ_SEED=0, `urdf: ''`): the error was "cannot read
    // <config folder>/: Is a directory", naming neither the key nor the config file.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("robot.yaml");
    std::fs::write(&path, "robot: r\nurdf: ''\nbase_link: a\ntip_link: b\n").unwrap();
    let e = RobotConfig::from_file(&path).unwrap_err().to_string();
    assert!(
        e.contains("robot.yaml") && e.contains("urdf: must name the URDF file"),
        "{e}"
    );
}
