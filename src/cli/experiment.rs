//! `whole_body_servo experiment`: the paper's experiments on the kinematic simulator.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use whole_body_servo::sim::experiment::{
    ExperimentError, ExperimentSetup, RunOptions, ScenarioOutcome, run_experiment, select_scenarios,
};
use whole_body_servo::sim::plots::write_plots;
use whole_body_servo::sim::scenario::all_scenarios;

use super::UsageError;

/// Arguments of `experiment`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// Scenario name, repeatable, or `all` (default). `--list` shows them.
    #[arg(long = "scenario", value_name = "NAME")]
    scenarios: Vec<String>,
    /// Trials per scenario (default: each scenario's, as in the paper: 100/50/50/50, 20 real-robot-like).
    #[arg(long)]
    trials: Option<usize>,
    /// Master random seed (goal draws and noise).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Folder for the plots (PNG + SVG); none when not given.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Write the summary as JSON to this file.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Robot config (URDF, chain, start configurations).
    #[arg(long, default_value = concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml"))]
    robot: PathBuf,
    /// Controller parameter file.
    #[arg(long, default_value = concat!(env!("CARGO_MANIFEST_DIR"), "/config/mbot.yaml"))]
    config: PathBuf,
    /// List the scenarios and exit.
    #[arg(long)]
    list: bool,
}

fn usage(e: ExperimentError) -> anyhow::Error {
    match e {
        ExperimentError::NoReachableGoal { .. } => anyhow::Error::new(e),
        other => UsageError(other.to_string()).into(),
    }
}

pub(crate) fn run(args: Args) -> anyhow::Result<ExitCode> {
    if args.list {
        for s in all_scenarios() {
            println!("{:28} {:4} trials  {}", s.name, s.trials, s.description);
        }
        return Ok(ExitCode::SUCCESS);
    }
    if args.trials == Some(0) {
        return Err(UsageError("--trials must be at least 1".into()).into());
    }
    let scenarios = select_scenarios(all_scenarios(), &args.scenarios).map_err(usage)?;
    let setup = ExperimentSetup::load(&args.robot, &args.config).map_err(usage)?;
    let options = RunOptions {
        trials: args.trials,
        seed: args.seed,
        traced_trials: if args.out.is_some() { 3 } else { 0 },
    };
    let total: usize = scenarios
        .iter()
        .map(|s| args.trials.unwrap_or(s.trials))
        .sum();
    let bar = ProgressBar::new(total as u64);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} trials")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let started = Instant::now();
    let outcomes = run_experiment(&setup, &scenarios, &options, &|| bar.inc(1))?;
    bar.finish_and_clear();
    print_table(&outcomes);
    println!(
        "{total} trials in {:.1} s wall time (seed {}, {} threads)",
        started.elapsed().as_secs_f64(),
        args.seed,
        rayon::current_num_threads()
    );
    if let Some(path) = &args.json {
        let summaries: Vec<_> = outcomes.iter().map(|o| &o.summary).collect();
        let json = serde_json::json!({ "seed": args.seed, "scenarios": summaries });
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        }
        std::fs::write(path, serde_json::to_string_pretty(&json)? + "\n")
            .with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(dir) = &args.out {
        let files = write_plots(dir, &outcomes)?;
        println!(
            "plots: {}",
            files
                .iter()
                .map(|f| f.display().to_string())
                .collect::<Vec<_>>()
                .join(" ")
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn print_table(outcomes: &[ScenarioOutcome]) {
    let pct = |v: f64| format!("{:.0} %", v * 100.0);
    let secs = |v: Option<f64>| v.map_or("-".to_owned(), |t| format!("{t:.1} s"));
    println!(
        "{:28} {:>6} {:>9} {:>7} {:>7} {:>8} {:>8} {:>6}  failures",
        "scenario", "trials", "successes", "rate", "paper", "median", "p95", "acc"
    );
    for o in outcomes {
        let s = &o.summary;
        let failures = if s.failures.is_empty() {
            "-".to_owned()
        } else {
            s.failures
                .iter()
                .map(|(k, v)| format!("{k} {v}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        println!(
            "{:28} {:>6} {:>9} {:>7} {:>7} {:>8} {:>8} {:>6.2}  {}",
            s.name,
            s.trials,
            s.successes,
            pct(s.success_rate),
            s.paper_success_rate.map_or("-".to_owned(), pct),
            secs(s.median_time_s),
            secs(s.p95_time_s),
            s.max_acceleration_ratio,
            failures
        );
    }
}
