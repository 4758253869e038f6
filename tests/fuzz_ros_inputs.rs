//! Fuzz target: the node's message handling — `/tf` and `/tf_static` into the
//! `TfBuffer` (`servo::tf`) and `/joint_states` into the `JointStateCache`. Each case is
//! a sequence of messages built from nasty parts — frame and joint names from a small
//! pool (so that loops, re-parenting, static/dynamic conflicts, duplicates and
//! unknown names happen) plus empty and odd ones; stamps at 0, at the `u32` limits
//! and with `nsec` ≥ 10⁹; NaN, infinite, huge and unnormalised quaternions and
//! translations; arrays of mismatched lengths — with lookups, latest-common-time
//! queries and position reads in between, on buffers with zero, tiny and unbounded
//! cache durations. Accepted lookups must be finite rigid transforms, accepted
//! positions finite; rejections must name the frame, joint or field. See
//! `fuzz_support`.
#![cfg(feature = "ros")]

mod fuzz_support;

use std::time::Duration;

use fuzz_support::{Outcome, Target, names_one_of, nasty_f64, run};
use nalgebra::Isometry3;
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use whole_body_servo::msgs::tf::transform_msg_from_isometry;
use whole_body_servo::msgs::{geometry_msgs, sensor_msgs, std_msgs, tf2_msgs};
use whole_body_servo::servo::Stamp;
use whole_body_servo::servo::joint_state_cache::JointStateCache;
use whole_body_servo::servo::tf::TfBuffer;

const FRAMES: &[&str] = &[
    "map",
    "odom",
    "base_link",
    "/base_link",
    "camera",
    "ar_marker_0",
    "a",
    "b",
    "",
    "/",
    "//a",
    " ",
    "é",
    "a/b",
];
const JOINTS: &[&str] = &["j0", "j1", "j2", "j3", "", " ", "j0 ", "ü"];

fn nasty_time(rng: &mut ChaCha8Rng) -> rosrust::Time {
    let (sec, nsec) = match rng.random_range(0..6) {
        0 => (0, 0),
        1 => (u32::MAX, u32::MAX),
        2 => (rng.random(), rng.random()),
        3 => (100, rng.random_range(1_000_000_000..=u32::MAX)),
        _ => (
            100 + rng.random_range(0..5),
            rng.random_range(0..1_000_000_000),
        ),
    };
    rosrust::Time { sec, nsec }
}

fn stamp(rng: &mut ChaCha8Rng) -> Stamp {
    Stamp::from_ros(nasty_time(rng))
}

fn header(rng: &mut ChaCha8Rng, frame: &str) -> std_msgs::Header {
    std_msgs::Header {
        seq: rng.random(),
        stamp: nasty_time(rng),
        frame_id: frame.to_owned(),
    }
}

fn pick<'a>(rng: &mut ChaCha8Rng, from: &[&'a str]) -> &'a str {
    from[rng.random_range(0..from.len())]
}

fn transform(rng: &mut ChaCha8Rng) -> geometry_msgs::TransformStamped {
    let value = |rng: &mut ChaCha8Rng| {
        if rng.random_bool(0.8) {
            rng.random_range(-2.0..2.0)
        } else {
            nasty_f64(rng)
        }
    };
    let (x, y, z, w) = match rng.random_range(0..4) {
        0 => (value(rng), value(rng), value(rng), value(rng)),
        1 => (0.0, 0.0, 0.0, 1.0 + rng.random_range(-1e-3..1e-3)),
        2 => (0.0, 0.0, 0.0, 0.0),
        _ => {
            let v: [f64; 4] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
            let n = v.iter().map(|c| c * c).sum::<f64>().sqrt().max(1e-9);
            (v[0] / n, v[1] / n, v[2] / n, v[3] / n)
        }
    };
    let parent = pick(rng, FRAMES);
    geometry_msgs::TransformStamped {
        header: header(rng, parent),
        child_frame_id: pick(rng, FRAMES).to_owned(),
        transform: geometry_msgs::Transform {
            translation: geometry_msgs::Vector3 {
                x: value(rng),
                y: value(rng),
                z: value(rng),
            },
            rotation: geometry_msgs::Quaternion { x, y, z, w },
        },
    }
}

fn joint_state(rng: &mut ChaCha8Rng) -> sensor_msgs::JointState {
    let n = rng.random_range(0..5);
    let names: Vec<String> = (0..n).map(|_| pick(rng, JOINTS).to_owned()).collect();
    let array = |rng: &mut ChaCha8Rng| -> Vec<f64> {
        let len = match rng.random_range(0..4) {
            0 => 0,
            1 => rng.random_range(0..7),
            _ => n,
        };
        (0..len)
            .map(|_| {
                if rng.random_bool(0.8) {
                    rng.random_range(-3.0..3.0)
                } else {
                    nasty_f64(rng)
                }
            })
            .collect()
    };
    sensor_msgs::JointState {
        header: header(rng, ""),
        name: names,
        position: array(rng),
        velocity: array(rng),
        effort: array(rng),
    }
}

fn duration(rng: &mut ChaCha8Rng) -> Duration {
    match rng.random_range(0..5) {
        0 => Duration::ZERO,
        1 => Duration::from_nanos(1),
        2 => Duration::MAX,
        3 => Duration::from_secs(u64::from(u32::MAX) * 4),
        _ => Duration::from_millis(rng.random_range(0..20_000)),
    }
}

#[derive(Debug)]
enum Op {
    Tf(tf2_msgs::TFMessage, bool),
    Lookup(&'static str, &'static str, Stamp),
    LatestCommonTime(&'static str, &'static str),
    Clear,
    JointState(sensor_msgs::JointState, Stamp),
    Positions(Vec<&'static str>, Stamp, Duration),
}

#[derive(Debug)]
struct Case {
    cache: Duration,
    future: Duration,
    ops: Vec<Op>,
}

fn generate(rng: &mut ChaCha8Rng) -> Case {
    let ops = (0..rng.random_range(1..40))
        .map(|_| match rng.random_range(0..12) {
            0..=4 => Op::Tf(
                tf2_msgs::TFMessage {
                    transforms: (0..rng.random_range(0..4))
                        .map(|_| transform(rng))
                        .collect(),
                },
                rng.random_bool(0.3),
            ),
            5 | 6 => Op::Lookup(pick(rng, FRAMES), pick(rng, FRAMES), stamp(rng)),
            7 => Op::LatestCommonTime(pick(rng, FRAMES), pick(rng, FRAMES)),
            8 if rng.random_bool(0.2) => Op::Clear,
            8 | 9 => Op::JointState(joint_state(rng), stamp(rng)),
            _ => Op::Positions(
                (0..rng.random_range(0..4))
                    .map(|_| pick(rng, JOINTS))
                    .collect(),
                stamp(rng),
                duration(rng),
            ),
        })
        .collect();
    Case {
        cache: duration(rng),
        future: duration(rng),
        ops,
    }
}

const TF_WORDS: &[&str] = &["frame", "transform", "tf"];
const JOINT_WORDS: &[&str] = &["joint", "position", "velocity"];

fn check(case: &Case) -> Result<Outcome, String> {
    let mut tf = TfBuffer::new(case.cache, case.future);
    let mut joints = JointStateCache::new();
    let mut outcome = Outcome::Accepted;
    let mut reject = |message: String, words: &[&str]| -> Result<(), String> {
        names_one_of(&message, words)?;
        outcome = Outcome::Rejected;
        Ok(())
    };
    for op in &case.ops {
        match op {
            Op::Tf(message, is_static) => {
                for e in tf.insert_tf_message(message, *is_static) {
                    reject(e.to_string(), TF_WORDS)?;
                }
            }
            Op::Lookup(target, source, time) => match tf.lookup_stamped(target, source, *time) {
                Ok(found) => {
                    let t = found.target_t_source;
                    let rotation_ok = (t.rotation.quaternion().norm() - 1.0).abs() < 1e-6;
                    if !(t.translation.vector.iter().all(|v| v.is_finite()) && rotation_ok) {
                        return Err(format!("lookup {target} <- {source} gave {t:?}"));
                    }
                }
                Err(e) => reject(e.to_string(), TF_WORDS)?,
            },
            Op::LatestCommonTime(target, source) => {
                if let Err(e) = tf.latest_common_time(target, source) {
                    reject(e.to_string(), TF_WORDS)?;
                }
            }
            Op::Clear => tf.clear(),
            Op::JointState(message, received) => {
                if let Err(e) = joints.update_from_msg(message, *received) {
                    reject(e.to_string(), JOINT_WORDS)?;
                }
            }
            Op::Positions(names, now, max_age) => {
                match joints.positions_for(names, *now, *max_age) {
                    Ok(q) if q.len() == names.len() && q.iter().all(|v| v.is_finite()) => {}
                    Ok(q) => return Err(format!("positions {q:?} for {names:?}")),
                    Err(e) => reject(e.to_string(), JOINT_WORDS)?,
                }
            }
        }
    }
    Ok(outcome)
}

#[test]
fn fuzz_tf_and_joint_state_messages() {
    run(&Target::new("ros_inputs"), generate, check);
}

/// A transform message `parent -> child` at `sec` with translation `(x, 0, 0)`.
fn translation_x(parent: &str, child: &str, sec: u32, x: f64) -> tf2_msgs::TFMessage {
    tf2_msgs::TFMessage {
        transforms: vec![geometry_msgs::TransformStamped {
            header: std_msgs::Header {
                seq: 0,
                stamp: rosrust::Time { sec, nsec: 0 },
                frame_id: parent.into(),
            },
            child_frame_id: child.into(),
            transform: transform_msg_from_isometry(&Isometry3::translation(x, 0.0, 0.0)),
        }],
    }
}

#[test]
fn regression_huge_finite_translations_do_not_compose_to_infinity() {
    // Found by the fuzzer (case 807 of FUZZ_SEED=0, minimised): two finite samples of
    // 1e308 m compose to an infinite translation, which a lookup returned (a goal of
    // inf m). Now a lookup error naming the frames.
    let mut tf = TfBuffer::default();
    assert!(
        tf.insert_tf_message(&translation_x("map", "a", 0, 1e308), true)
            .is_empty()
    );
    assert!(
        tf.insert_tf_message(&translation_x("a", "b", 0, 1e308), true)
            .is_empty()
    );
    let e = tf.lookup("map", "b", Stamp::ZERO).unwrap_err();
    assert!(
        e.to_string().contains("lookup of map <- b") && e.to_string().contains("non-finite"),
        "{e}"
    );
    for (sec, x) in [(1, -f64::MAX), (2, f64::MAX)] {
        assert!(
            tf.insert_tf_message(&translation_x("map", "c", sec, x), false)
                .is_empty()
        );
    }
    // (Interpolation is `a (1 − s) + b s`: no overflow, the midpoint is 0.)
    let t = tf
        .lookup("map", "c", Stamp::from_nanos(1_500_000_000))
        .unwrap();
    assert_eq!(t.translation.vector.x, 0.0);
    // Ordinary values still compose.
    assert!(
        tf.insert_tf_message(&translation_x("b", "d", 0, 1.0), true)
            .is_empty()
    );
    assert!(
        tf.insert_tf_message(&translation_x("map", "e", 0, 2.0), true)
            .is_empty()
    );
    assert!(
        tf.insert_tf_message(&translation_x("e", "f", 0, 3.0), true)
            .is_empty()
    );
    let t = tf.lookup("map", "f", Stamp::ZERO).unwrap();
    assert_eq!(t.translation.vector.x, 5.0);
}
