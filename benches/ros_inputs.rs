//! Cost of the ROS-side inputs of one control tick: a tf lookup across the MBot-like
//! tree (map → odom → base_link → head → camera → marker), at the latest common time and
//! interpolated, and taking 7 arm joint positions out of the joint-state cache.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Isometry3, Vector3};
use whole_body_servo::servo::Stamp;
use whole_body_servo::servo::joint_state_cache::JointStateCache;
use whole_body_servo::servo::tf::TfBuffer;

fn stamp(secs: f64) -> Stamp {
    Stamp::from_secs_f64(secs).expect("valid stamp")
}

/// 10 s of history at 50 Hz for the dynamic frames, as in a running robot.
fn filled_buffer() -> TfBuffer {
    let mut tf = TfBuffer::default();
    let pose = |k: f64| Isometry3::new(Vector3::new(k * 0.01, 0.2, 0.0), Vector3::z() * k * 0.001);
    for i in 0..500 {
        let t = stamp(100.0 + f64::from(i) * 0.02);
        let k = f64::from(i);
        tf.insert_dynamic("map", "odom", t, &pose(k)).unwrap();
        tf.insert_dynamic("odom", "base_link", t, &pose(k)).unwrap();
        tf.insert_dynamic("head_link", "camera", t, &pose(k))
            .unwrap();
        tf.insert_dynamic("camera", "ar_marker_0", t, &pose(k))
            .unwrap();
    }
    tf.insert_static("base_link", "head_link", &pose(1.0))
        .unwrap();
    tf
}

fn bench_tf(c: &mut Criterion) {
    let tf = filled_buffer();
    c.bench_function("tf_lookup_base_marker_latest", |b| {
        b.iter(|| {
            tf.lookup(
                black_box("base_link"),
                black_box("ar_marker_0"),
                Stamp::ZERO,
            )
        })
    });
    c.bench_function("tf_lookup_map_marker_interpolated", |b| {
        b.iter(|| {
            tf.lookup(
                black_box("map"),
                black_box("ar_marker_0"),
                black_box(stamp(105.013)),
            )
        })
    });
    let mut filling = filled_buffer();
    let mut t = 110.0;
    c.bench_function("tf_insert_dynamic_with_pruning", |b| {
        b.iter(|| {
            t += 0.02;
            filling
                .insert_dynamic("map", "odom", stamp(t), &Isometry3::identity())
                .unwrap();
        })
    });
}

fn bench_joint_states(c: &mut Criterion) {
    let names: Vec<String> = (0..7).map(|i| format!("left_arm_joint{i}")).collect();
    let mut cache = JointStateCache::new();
    let positions: Vec<f64> = (0..7).map(|i| f64::from(i) * 0.1).collect();
    cache.update(&names, &positions, &[], stamp(10.0)).unwrap();
    let mut out = vec![0.0; 7];
    c.bench_function("joint_state_positions_into_7", |b| {
        b.iter(|| {
            cache
                .positions_into(&names, stamp(10.01), Duration::from_millis(500), &mut out)
                .unwrap();
            black_box(&out);
        })
    });
    c.bench_function("joint_state_update_7", |b| {
        b.iter(|| {
            cache
                .update(&names, black_box(&positions), &[], stamp(10.0))
                .unwrap()
        })
    });
}

criterion_group!(benches, bench_tf, bench_joint_states);
criterion_main!(benches);
