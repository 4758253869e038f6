//! The worst tick, not only the median: 10⁵ closed-loop ticks of the experiment's own
//! trials (seed 1) cycling through `base-front`, `arm-random`, `table-on` and
//! `table-base-on` — scenarios whose tracking stalls in local minima, so the IK posture
//! planner searches, and whose table and self-collision rows are active — once with each
//! solver; every tick the controller solves, the braking to rest after `e_success`
//! included. Prints p50, p99, p99.9 and max of the tick time (`TickOutput::tick_time`),
//! the ticks on which the planner searched and the slowest of them, and max / p50; then
//! the solves the dense solver handed to Clarabel and the five slowest ticks, with what
//! they did (solver iterations over all their solves, damper rows yielded, a search).
//!
//! The machine is shared and noisy, and one preempted tick would make the max a measure
//! of the scheduler: the run is repeated (`WORST_TICK_REPEATS`, default 3) and each
//! tick's time is the smallest over the repeats. The trials are deterministic, so the
//! repeats run the very same ticks — checked: every repeat's commands must be identical.
//! The raw max over all repeats is printed beside it.
//!
//! `cargo bench --bench worst_tick` (`WORST_TICK_TICKS` sets the ticks per solver).

use whole_body_servo::control::{Controller, SolverKind};
use whole_body_servo::sim::experiment::{ExperimentSetup, RunOptions, trial_spec};
use whole_body_servo::sim::run_trial_observed;
use whole_body_servo::sim::scenario::all_scenarios;

const SCENARIOS: [&str; 4] = ["base-front", "arm-random", "table-on", "table-base-on"];

/// One tick: its time (µs), whether the planner searched, and a hash of its command.
#[derive(Clone, Copy)]
struct Tick {
    micros: f64,
    searching: bool,
    /// Solver iterations (every solve of the tick).
    iterations: u32,
    /// Solves the dense solver handed to Clarabel.
    fallbacks: u32,
    /// Damper rows that yielded (to the bounds, or at an acceleration conflict: each
    /// round of a conflict is one more solve).
    yielded: usize,
    command: u64,
}

fn env_usize(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// FNV-1a over the command's bits.
fn command_hash(ctl: &Controller) -> u64 {
    let out = ctl.output();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for v in out.joint_velocities.iter().chain(&out.base_velocity) {
        h = (h ^ v.to_bits()).wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// Trials cycling through [`SCENARIOS`] until `ticks` ticks have run.
fn run(setup: &ExperimentSetup, ticks: usize) -> Vec<Tick> {
    let scenarios: Vec<_> = SCENARIOS
        .iter()
        .map(|n| {
            all_scenarios()
                .into_iter()
                .find(|s| s.name == *n)
                .unwrap_or_else(|| panic!("scenario {n}"))
        })
        .collect();
    let options = RunOptions {
        trials: None,
        seed: 1,
        traced_trials: 0,
    };
    let mut out = Vec::with_capacity(ticks + 4000);
    let mut trial = 0;
    while out.len() < ticks {
        let scenario = &scenarios[trial % scenarios.len()];
        let spec =
            trial_spec(setup, scenario, trial / scenarios.len(), &options).expect("trial spec");
        run_trial_observed(
            &setup.chain,
            setup.camera.as_ref(),
            setup.collision.as_ref(),
            &spec,
            &mut |ctl| {
                let o = ctl.output();
                out.push(Tick {
                    micros: o.tick_time.as_secs_f64() * 1e6,
                    searching: o.ik_searching,
                    iterations: o.iterations,
                    fallbacks: o.solver_fallbacks,
                    yielded: o.collision_rows_yielded,
                    command: command_hash(ctl),
                });
            },
        )
        .expect("trial");
        trial += 1;
    }
    out.truncate(ticks);
    out
}

fn main() {
    // `cargo bench` passes `--bench`; nothing else is read from the command line.
    let repo = env!("CARGO_MANIFEST_DIR");
    let ticks = env_usize("WORST_TICK_TICKS", 100_000);
    let repeats = env_usize("WORST_TICK_REPEATS", 3).max(1);
    println!(
        "worst tick: {ticks} closed-loop ticks of {} trials (seed 1), best of {repeats} runs per tick",
        SCENARIOS.join(", ")
    );
    println!(
        "{:<9} {:>9} {:>8} {:>8} {:>8} {:>8} {:>8} {:>13} {:>8}",
        "solver",
        "searching",
        "p50 µs",
        "p99 µs",
        "p99.9 µs",
        "max µs",
        "max/p50",
        "search max µs",
        "raw max"
    );
    for solver in [SolverKind::Clarabel, SolverKind::Dense] {
        let mut setup = ExperimentSetup::load(
            format!("{repo}/robots/mbot.yaml"),
            format!("{repo}/config/mbot.yaml"),
        )
        .expect("experiment setup");
        setup.params.solver = solver;
        let runs: Vec<Vec<Tick>> = (0..repeats).map(|_| run(&setup, ticks)).collect();
        let first = &runs[0];
        for (r, other) in runs.iter().enumerate().skip(1) {
            let same = first
                .iter()
                .zip(other)
                .all(|(a, b)| a.command == b.command && a.searching == b.searching);
            assert!(
                same,
                "repeat {r} commanded differently: the trials are not deterministic"
            );
        }
        let best: Vec<f64> = (0..first.len())
            .map(|k| {
                runs.iter()
                    .map(|r| r[k].micros)
                    .fold(f64::INFINITY, f64::min)
            })
            .collect();
        let raw_max = runs.iter().flatten().map(|t| t.micros).fold(0.0, f64::max);
        let searching: Vec<f64> = best
            .iter()
            .zip(first)
            .filter(|(_, t)| t.searching)
            .map(|(b, _)| *b)
            .collect();
        let search_max = searching.iter().copied().fold(0.0, f64::max);
        let mut sorted = best.clone();
        sorted.sort_by(f64::total_cmp);
        let at = |f: f64| sorted[((sorted.len() - 1) as f64 * f).round() as usize];
        let max = sorted[sorted.len() - 1];
        println!(
            "{:<9} {:>9} {:>8.0} {:>8.0} {:>8.0} {:>8.0} {:>8.1} {:>13.0} {:>8.0}",
            format!("{solver:?}").to_lowercase(),
            searching.len(),
            at(0.5),
            at(0.99),
            at(0.999),
            max,
            max / at(0.5),
            search_max,
            raw_max
        );
        let mean_iterations =
            first.iter().map(|t| f64::from(t.iterations)).sum::<f64>() / first.len() as f64;
        let fallbacks: u32 = first.iter().map(|t| t.fallbacks).sum();
        println!(
            "{:<9} {fallbacks} solves handed to Clarabel, {} ticks with damper rows yielding; {mean_iterations:.1} solver iterations a tick on average",
            "",
            first.iter().filter(|t| t.yielded > 0).count(),
        );
        let mut order: Vec<usize> = (0..best.len()).collect();
        order.sort_by(|a, b| best[*b].total_cmp(&best[*a]));
        let describe = |k: usize| {
            let t = &first[k];
            let mut what = vec![format!("{} iterations", t.iterations)];
            if t.fallbacks > 0 {
                what.push(format!("{} to Clarabel", t.fallbacks));
            }
            if t.yielded > 0 {
                what.push(format!("{} damper rows yielded", t.yielded));
            }
            if t.searching {
                what.push("planner searching".into());
            }
            format!("tick {k} {:.0} µs ({})", best[k], what.join(", "))
        };
        println!("{:<9} slowest: {}", "", describe(order[0]));
        for &k in order.iter().skip(1).take(4) {
            println!("{:<9}          {}", "", describe(k));
        }
    }
}
