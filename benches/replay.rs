//! Offline replay speed (`whole_body_servo replay`): reading, decompressing and
//! decoding a fixture bag, then every tick through `NodeCore` and Clarabel, exact
//! (recorded diagnostics) and time-aligned (inputs by record time). Real-time factor =
//! the bag's replayed seconds (printed once) / the measured time.

use std::path::PathBuf;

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

criterion_group!(benches, bench_replay);
criterion_main!(benches);
