//! Offline replay speed (`whole_body_servo replay`): reading, decompressing and
//! decoding a fixture bag, then every tick through `NodeCore` and Clarabel, exact
//! (recorded diagnostics) and time-aligned (inputs by record time). Real-time factor =
//! the bag's replayed seconds (printed once) / the measured time.
//!
//! Also a 60 s bag: `moving.bag` (6 s) tiled ten times by `tests/scripts/tile_bag.py`
//! (Debian's python3-rosbag), replayed time-aligned with a position tolerance no tick
//! reaches, so that every one of its 1200 ticks solves (time-aligned only: the tiled
//! diagnostics keep their original tick stamps in their values, exact replay needs those).

use std::path::{Path, PathBuf};
use std::process::Command;

use criterion::{Criterion, criterion_group, criterion_main};
use whole_body_servo::bag::{ReplayOptions, Timing, replay};

fn options(timing: Timing) -> ReplayOptions {
    let repo = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    ReplayOptions {
        config: Some(repo.join("config/mbot.yaml")),
        set: vec![("solver_time_limit".into(), "0.5".into())],
        timing,
        ..ReplayOptions::default()
    }
}

fn bench_replay(c: &mut Criterion) {
    let repo = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    for name in ["front", "side"] {
        let bag = repo.join(format!("tests/fixtures/bags/{name}.bag"));
        for (label, timing) in [("exact", Timing::Exact), ("aligned", Timing::Aligned)] {
            let o = options(timing);
            let once = replay(&bag, &o).expect("fixture bag replays");
            eprintln!(
                "replay_{name}_{label}: {} ticks, {:.2} s of bag",
                once.ticks.len(),
                once.bag_duration
            );
            c.bench_function(&format!("replay_{name}_{label}"), |b| {
                b.iter(|| replay(&bag, &o).expect("fixture bag replays"));
            });
        }
    }
}

/// Writes a `seconds`-long bag tiled from `source` into `dir` (Debian's rosbag module).
fn tiled_bag(source: &Path, dir: &Path, seconds: f64) -> PathBuf {
    let repo = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let out = dir.join("tiled.bag");
    let status = Command::new("/usr/bin/python3")
        .arg(repo.join("tests/scripts/tile_bag.py"))
        .arg(source)
        .arg(&out)
        .arg(seconds.to_string())
        .status()
        .expect("run /usr/bin/python3 tests/scripts/tile_bag.py (python3-rosbag)");
    assert!(status.success(), "tile_bag.py failed: {status}");
    out
}

fn bench_replay_60s(c: &mut Criterion) {
    let repo = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let dir = std::env::temp_dir().join(format!("wbs-replay-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let bag = tiled_bag(&repo.join("tests/fixtures/bags/moving.bag"), &dir, 60.0);
    let mut aligned = options(Timing::Aligned);
    aligned
        .set
        .push(("position_tolerance".into(), "1e-6".into()));
    let once = replay(&bag, &aligned).expect("tiled bag replays");
    eprintln!(
        "replay_60s_aligned: {} ticks ({} moving), {:.2} s of bag",
        once.ticks.len(),
        once.ticks
            .iter()
            .filter(|t| t.command == whole_body_servo::servo::supervisor::CommandKind::Move)
            .count(),
        once.bag_duration
    );
    c.bench_function("replay_60s_aligned", |b| {
        b.iter(|| replay(&bag, &aligned).expect("tiled bag replays"));
    });
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, bench_replay, bench_replay_60s);
criterion_main!(benches);
