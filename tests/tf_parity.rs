//! tf buffer parity with Debian's tf2: seeded random trees (static and dynamic edges,
//! several samples, pruning, repeated stamps, out-of-order insertion, two unconnected
//! trees, names with a leading '/'; not a frame moving to a second parent, which our
//! buffer rejects on purpose) and random queries (interpolation, exact stamps,
//! time 0, extrapolation into past and future, unknown frames) are answered by our
//! `TfBuffer` and by `tf2.BufferCore` (via `tests/tf2_reference.py`, run with Debian's
//! `/usr/bin/python3`); the answers must agree (≤ 1e-9 on transforms, equal stamps,
//! equal error kinds and times).
#![cfg(feature = "ros")]

use std::collections::BTreeMap;
use std::process::Command;
use std::time::Duration;

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};
use whole_body_servo::servo::tf::{ExtrapolationDirection, Stamp, TfBuffer, TfLookupError};

const SCENARIOS: usize = 300;
const QUERIES_PER_SCENARIO: usize = 24;
/// Base time of the generated stamps (s): small enough that tf2's `%.09f` messages are
/// exact to the nanosecond.
const BASE_SECS: u64 = 1000;

struct Generated {
    cache_secs: f64,
    transforms: Vec<Value>,
    queries: Vec<Value>,
}

fn random_quaternion(rng: &mut ChaCha8Rng) -> [f64; 4] {
    let q = Quaternion::new(
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
    );
    let q = UnitQuaternion::new_normalize(q);
    let sign = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
    [sign * q.i, sign * q.j, sign * q.k, sign * q.w]
}

/// A quaternion a small random rotation away from `q` (so slerp across samples is
/// meaningful), with a random sign to exercise the shortest path.
fn nearby_quaternion(rng: &mut ChaCha8Rng, q: [f64; 4]) -> [f64; 4] {
    let base = UnitQuaternion::new_normalize(Quaternion::new(q[3], q[0], q[1], q[2]));
    let delta = UnitQuaternion::from_scaled_axis(Vector3::new(
        rng.random_range(-0.8..0.8),
        rng.random_range(-0.8..0.8),
        rng.random_range(-0.8..0.8),
    ));
    let r = delta * base;
    let sign = if rng.random_bool(0.3) { -1.0 } else { 1.0 };
    [sign * r.i, sign * r.j, sign * r.k, sign * r.w]
}

fn random_translation(rng: &mut ChaCha8Rng) -> [f64; 3] {
    [
        rng.random_range(-2.0..2.0),
        rng.random_range(-2.0..2.0),
        rng.random_range(-2.0..2.0),
    ]
}

fn generate(rng: &mut ChaCha8Rng) -> Generated {
    let cache_secs = if rng.random_bool(0.5) { 10.0 } else { 4.0 };
    let frame_count = rng.random_range(2..10usize);
    let frames: Vec<String> = (0..frame_count).map(|i| format!("frame_{i}")).collect();
    // Roots: frame 0, and with probability 0.3 a second tree rooted at the last third.
    let second_root = (rng.random_bool(0.3) && frame_count >= 4).then(|| frame_count * 2 / 3);
    let span_nanos = rng.random_range(1_000_000_000..15_000_000_000u64);
    let start_nanos = BASE_SECS * 1_000_000_000 + rng.random_range(0..1_000_000_000u64);
    let mut transforms = Vec::new();
    let mut stamps: Vec<u64> = Vec::new();
    for child in 1..frame_count {
        if Some(child) == second_root {
            continue;
        }
        let lowest = match second_root {
            Some(root) if child > root => root,
            _ => 0,
        };
        let parent = rng.random_range(lowest..child);
        let name = |i: usize, rng: &mut ChaCha8Rng| {
            if rng.random_bool(0.1) {
                format!("/{}", frames[i])
            } else {
                frames[i].clone()
            }
        };
        let (parent_name, child_name) = (name(parent, rng), name(child, rng));
        if rng.random_bool(0.3) {
            transforms.push(json!({
                "parent": parent_name, "child": child_name, "stamp_nanos": start_nanos,
                "static": true, "t": random_translation(rng), "q": random_quaternion(rng),
            }));
            continue;
        }
        let samples = rng.random_range(1..7usize);
        let mut q = random_quaternion(rng);
        let mut edge_stamps: Vec<u64> = (0..samples)
            .map(|_| start_nanos + rng.random_range(0..span_nanos))
            .collect();
        edge_stamps.sort_unstable();
        edge_stamps.dedup();
        // tf2 lets a frame move to another parent half way (it stores the parent per
        // sample); our buffer rejects a second parent on purpose (two publishers that
        // disagree about the tree, issue #14; `TfInsertError::Reparent`), so that case
        // is drawn (the random stream stays as it was) but not generated.
        let _moved_parent = (edge_stamps.len() >= 2 && rng.random_bool(0.2))
            .then(|| frames[rng.random_range(lowest..child)].clone());
        let moved_parent: Option<String> = None;
        let half = edge_stamps.len() / 2;
        for (k, &stamp) in edge_stamps.iter().enumerate() {
            q = nearby_quaternion(rng, q);
            let parent_name = match &moved_parent {
                Some(moved) if k >= half => moved.clone(),
                _ => parent_name.clone(),
            };
            transforms.push(json!({
                "parent": parent_name, "child": child_name, "stamp_nanos": stamp,
                "static": false, "t": random_translation(rng), "q": q,
            }));
            stamps.push(stamp);
            if rng.random_bool(0.05) {
                // Repeated stamp with other values: tf2 keeps the first.
                transforms.push(json!({
                    "parent": parent_name, "child": child_name, "stamp_nanos": stamp,
                    "static": false, "t": random_translation(rng), "q": random_quaternion(rng),
                }));
            }
        }
    }
    if rng.random_bool(0.3) {
        // Out-of-order arrival (changes which samples count as too old).
        let len = transforms.len();
        for i in 0..len {
            let j = rng.random_range(0..len);
            transforms.swap(i, j);
        }
    }
    let min_stamp = stamps.iter().copied().min().unwrap_or(start_nanos);
    let max_stamp = stamps.iter().copied().max().unwrap_or(start_nanos);
    let mut queries = Vec::new();
    for _ in 0..QUERIES_PER_SCENARIO {
        let pick = |rng: &mut ChaCha8Rng| {
            if rng.random_bool(0.03) {
                "no_such_frame".to_owned()
            } else {
                frames[rng.random_range(0..frame_count)].clone()
            }
        };
        let (target, source) = (pick(rng), pick(rng));
        let time_nanos = match rng.random_range(0..10) {
            0 | 1 => 0,
            2 if !stamps.is_empty() => stamps[rng.random_range(0..stamps.len())],
            3 => max_stamp + rng.random_range(1..2_000_000_000u64),
            4 => min_stamp.saturating_sub(rng.random_range(1..2_000_000_000u64)),
            _ => rng.random_range(min_stamp..=max_stamp),
        };
        queries.push(json!({"target": target, "source": source, "time_nanos": time_nanos}));
    }
    Generated {
        cache_secs,
        transforms,
        queries,
    }
}

fn floats<const N: usize>(value: &Value) -> [f64; N] {
    let list = value.as_array().expect("array");
    std::array::from_fn(|i| list[i].as_f64().expect("number"))
}

fn isometry(t: [f64; 3], q: [f64; 4]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(t[0], t[1], t[2]),
        UnitQuaternion::new_normalize(Quaternion::new(q[3], q[0], q[1], q[2])),
    )
}

fn fill(buffer: &mut TfBuffer, transforms: &[Value]) {
    for entry in transforms {
        let parent = entry["parent"].as_str().unwrap();
        let child = entry["child"].as_str().unwrap();
        let parent_t_child = isometry(floats(&entry["t"]), floats(&entry["q"]));
        // Rejections (repeated / too old) are part of the comparison: tf2 drops the same.
        let _ = if entry["static"].as_bool().unwrap() {
            buffer.insert_static(parent, child, &parent_t_child)
        } else {
            let stamp = Stamp::from_nanos(entry["stamp_nanos"].as_u64().unwrap());
            buffer.insert_dynamic(parent, child, stamp, &parent_t_child)
        };
    }
}

fn run_tf2(request: &Value) -> Value {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in.json");
    let output = dir.path().join("out.json");
    std::fs::write(&input, request.to_string()).unwrap();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/tf2_reference.py");
    let status = Command::new("/usr/bin/python3")
        .arg(script)
        .arg(&input)
        .arg(&output)
        .stderr(std::process::Stdio::null()) // tf2 warns about the repeated/old data
        .status()
        .expect("run /usr/bin/python3 (Debian python3-tf2-ros)");
    assert!(status.success(), "tf2_reference.py failed: {status}");
    serde_json::from_str(&std::fs::read_to_string(output).unwrap()).unwrap()
}

#[test]
fn lookups_agree_with_debian_tf2() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x7f2_0001);
    let scenarios: Vec<Generated> = (0..SCENARIOS).map(|_| generate(&mut rng)).collect();
    let request = json!({"scenarios": scenarios.iter().map(|s| json!({
        "cache_secs": s.cache_secs, "transforms": s.transforms, "queries": s.queries,
    })).collect::<Vec<_>>()});
    let reply = run_tf2(&request);

    let mut outcomes: BTreeMap<&str, usize> = BTreeMap::new();
    for (index, (scenario, answers)) in scenarios
        .iter()
        .zip(reply["scenarios"].as_array().unwrap())
        .enumerate()
    {
        let mut buffer =
            TfBuffer::new(Duration::from_secs_f64(scenario.cache_secs), Duration::ZERO);
        fill(&mut buffer, &scenario.transforms);
        for (query, expected) in scenario
            .queries
            .iter()
            .zip(answers["answers"].as_array().unwrap())
        {
            let target = query["target"].as_str().unwrap();
            let source = query["source"].as_str().unwrap();
            let time = Stamp::from_nanos(query["time_nanos"].as_u64().unwrap());
            let ours = buffer.lookup_stamped(target, source, time);
            let context = format!(
                "scenario {index}, lookup({target}, {source}, {time}): ours {ours:?}, tf2 {expected}"
            );
            match (&ours, expected["ok"].as_bool().unwrap()) {
                (Ok(found), true) => {
                    let reference = isometry(floats(&expected["t"]), floats(&expected["q"]));
                    let dt = (found.target_t_source.translation.vector
                        - reference.translation.vector)
                        .norm();
                    let dq = found.target_t_source.rotation.angle_to(&reference.rotation);
                    assert!(
                        dt <= 1e-9 && dq <= 1e-9,
                        "{context}: |dt| {dt:e}, angle {dq:e}"
                    );
                    assert_eq!(
                        found.stamp.as_nanos(),
                        expected["stamp_nanos"].as_u64().unwrap(),
                        "{context}"
                    );
                    let kind = if time.is_zero() {
                        "ok_latest"
                    } else if target == source {
                        "ok_identity"
                    } else {
                        "ok_at_time"
                    };
                    *outcomes.entry(kind).or_default() += 1;
                }
                (Err(error), false) => {
                    let tf2_kind = expected["error"].as_str().unwrap();
                    match error {
                        TfLookupError::UnknownFrame { frame, .. } => {
                            assert_eq!(tf2_kind, "LookupException", "{context}");
                            assert!(
                                expected["message"]
                                    .as_str()
                                    .unwrap()
                                    .contains(frame.as_str()),
                                "{context}"
                            );
                            *outcomes.entry("unknown_frame").or_default() += 1;
                        }
                        TfLookupError::NotConnected { .. } => {
                            assert_eq!(tf2_kind, "ConnectivityException", "{context}");
                            *outcomes.entry("not_connected").or_default() += 1;
                        }
                        TfLookupError::Extrapolation {
                            direction,
                            requested,
                            available,
                            ..
                        } => {
                            assert_eq!(tf2_kind, "ExtrapolationException", "{context}");
                            assert_eq!(
                                requested.as_nanos(),
                                expected["requested_nanos"].as_u64().unwrap(),
                                "{context}"
                            );
                            assert_eq!(
                                available.as_nanos(),
                                expected["available_nanos"].as_u64().unwrap(),
                                "{context}"
                            );
                            let past = *direction == ExtrapolationDirection::Past;
                            assert_eq!(past, requested < available, "{context}");
                            *outcomes
                                .entry(if past {
                                    "extrapolation_past"
                                } else {
                                    "extrapolation_future"
                                })
                                .or_default() += 1;
                        }
                        other => panic!("{context}: unexpected {other}"),
                    }
                }
                _ => panic!("{context}: outcomes differ"),
            }
        }
    }
    eprintln!("outcomes: {outcomes:?}");
    // The generator must really exercise every case (a change that stops it would
    // otherwise pass silently).
    for (kind, at_least) in [
        ("ok_at_time", 1000),
        ("ok_latest", 300),
        ("ok_identity", 100),
        ("unknown_frame", 50),
        ("not_connected", 50),
        ("extrapolation_past", 200),
        ("extrapolation_future", 200),
    ] {
        let count = outcomes.get(kind).copied().unwrap_or(0);
        assert!(
            count >= at_least,
            "only {count} '{kind}' answers (want ≥ {at_least})"
        );
    }
}
