//! `whole_body_servo experiment`: the paper's experiments on the kinematic simulator.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use whole_body_servo::sim::experiment::{
    ExperimentError, RunOptions, ScenarioOutcome, run_experiment, select_scenarios,
};
use whole_body_servo::sim::jog::{JogResult, JogScenario, jog_scenarios, run_jog};
use whole_body_servo::sim::plots::{write_jog_plot, write_plots};
use whole_body_servo::sim::real_like::RealLikeConfig;
use whole_body_servo::sim::scenario::all_scenarios_with;

use super::UsageError;
use super::setup_args::SetupArgs;

/// Arguments of `experiment`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// Scenario name, repeatable, or `all` (default). `--list` shows them.
    #[arg(long = "scenario", value_name = "NAME")]
    scenarios: Vec<String>,
    /// Trials per scenario (default: each scenario's: the paper's 100/50/50/50 in
    /// simulation, 100 for the three real-robot-like rows calibrated against the paper,
    /// 20 for the other real-robot-like rows).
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
    /// The real-robot-like model of the `real-*` rows (default: the repository's
    /// `config/real_like.yaml`, built in).
    #[arg(long, value_name = "FILE")]
    real_like_config: Option<PathBuf>,
    #[command(flatten)]
    setup: SetupArgs,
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
    let real_like = match &args.real_like_config {
        Some(path) => RealLikeConfig::from_file(path).map_err(|e| UsageError(e.to_string()))?,
        None => RealLikeConfig::repo_default(),
    };
    let all_scenarios = || all_scenarios_with(&real_like);
    if args.list {
        for s in all_scenarios() {
            println!("{:28} {:4} trials  {}", s.name, s.trials, s.description);
        }
        for s in jog_scenarios() {
            println!(
                "{:28} {:>4.1} s       {}",
                s.name, s.duration, s.description
            );
        }
        return Ok(ExitCode::SUCCESS);
    }
    if args.trials == Some(0) {
        return Err(UsageError("--trials must be at least 1".into()).into());
    }
    // `jog-…` names select jog scenarios; no name (or `all`) runs both kinds.
    let all_names = args.scenarios.is_empty() || args.scenarios.iter().any(|n| n == "all");
    let (jog_names, goal_names): (Vec<String>, Vec<String>) = args
        .scenarios
        .iter()
        .cloned()
        .partition(|n| n.starts_with("jog-"));
    let jogs: Vec<JogScenario> = if all_names {
        jog_scenarios()
    } else {
        jog_names
            .iter()
            .map(|n| {
                jog_scenarios()
                    .into_iter()
                    .find(|s| s.name == n)
                    .ok_or_else(|| {
                        let known: Vec<_> = jog_scenarios().iter().map(|s| s.name).collect();
                        UsageError(format!(
                            "unknown jog scenario '{n}' (known: {})",
                            known.join(", ")
                        ))
                    })
            })
            .collect::<Result<_, _>>()?
    };
    let scenarios = if !all_names && goal_names.is_empty() {
        Vec::new()
    } else {
        select_scenarios(all_scenarios(), &goal_names).map_err(usage)?
    };
    let setup = args.setup.load().map_err(usage)?;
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
    if !outcomes.is_empty() {
        print_table(&outcomes);
        print_follow_table(&outcomes);
    }
    let jog_results = jogs
        .par_iter()
        .map(|s| run_jog(&setup, s).map_err(|e| anyhow::anyhow!("{}: {e}", s.name)))
        .collect::<anyhow::Result<Vec<JogResult>>>()?;
    if !jog_results.is_empty() {
        print_jog_table(&jog_results);
    }
    if !outcomes.is_empty() {
        println!(
            "{total} trials in {:.1} s wall time (seed {}, {} threads)",
            started.elapsed().as_secs_f64(),
            args.seed,
            rayon::current_num_threads()
        );
    }
    if let Some(path) = &args.json {
        let summaries: Vec<_> = outcomes.iter().map(|o| &o.summary).collect();
        let real_like_config = args
            .real_like_config
            .as_ref()
            .map_or_else(|| "built-in".to_owned(), |p| p.display().to_string());
        let json = serde_json::json!({
            "seed": args.seed,
            "real_like_config": real_like_config,
            "scenarios": summaries,
            "jog": jog_results,
        });
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        }
        std::fs::write(path, serde_json::to_string_pretty(&json)? + "\n")
            .with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(dir) = &args.out {
        let mut files = if outcomes.is_empty() {
            Vec::new()
        } else {
            write_plots(dir, &outcomes, setup.params.collision_safety_distance)?
        };
        if !jog_results.is_empty() {
            files.extend(write_jog_plot(dir, &jog_results)?);
        }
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

fn print_jog_table(results: &[JogResult]) {
    println!(
        "\n{:14} {:>10} {:>9} {:>7} {:>6} {:>9} {:>9} {:>9} {:>5}",
        "jog", "rms (m/s)", "dir (°)", "speed", "base", "base (m)", "ee (m)", "clearance", "acc"
    );
    for r in results {
        println!(
            "{:14} {:>10.4} {:>9.1} {:>7.2} {:>6} {:>9.2} {:>9.2} {:>6.1} cm {:>5.2}{}",
            r.name,
            r.rms_velocity_error,
            r.mean_direction_error_deg,
            r.speed_ratio,
            if r.base_joined { "yes" } else { "no" },
            r.base_travel_m,
            r.ee_travel_m,
            100.0 * r.min_clearance_m,
            r.max_acceleration_ratio,
            if r.collided { "  CONTACT" } else { "" }
        );
    }
}

/// The moving-object rows: how closely the end effector followed (true error).
fn print_follow_table(outcomes: &[ScenarioOutcome]) {
    let follow: Vec<_> = outcomes
        .iter()
        .filter(|o| o.scenario.follow_time.is_some())
        .collect();
    if follow.is_empty() {
        return;
    }
    println!(
        "\n{:28} {:>8} {:>8} {:>9} {:>9} {:>9} {:>9}",
        "following", "speed", "trials", "followed", "rms", "p95", "max"
    );
    let cm = |v: Option<f64>| v.map_or("-".to_owned(), |m| format!("{:.1} cm", m * 100.0));
    for o in follow {
        let s = &o.summary;
        let e = s.following_error_m;
        println!(
            "{:28} {:>3.0} cm/s {:>8} {:>9} {:>9} {:>9} {:>9}",
            s.name,
            s.object_speed_m_s * 100.0,
            s.trials,
            s.successes,
            cm(e.map(|e| e.rms)),
            cm(e.map(|e| e.p95)),
            cm(e.map(|e| e.max)),
        );
    }
}

fn print_table(outcomes: &[ScenarioOutcome]) {
    let pct = |v: f64| format!("{:.0} %", v * 100.0);
    let secs = |v: Option<f64>| v.map_or("-".to_owned(), |t| format!("{t:.1} s"));
    println!(
        "{:28} {:>6} {:>9} {:>7} {:>7} {:>8} {:>8} {:>5} {:>9} {:>5}  failures",
        "scenario",
        "trials",
        "successes",
        "rate",
        "paper",
        "median",
        "p95",
        "coll",
        "clearance",
        "acc"
    );
    for o in outcomes {
        let s = &o.summary;
        let failures = if s.failures.is_empty() {
            "-".to_owned()
        } else {
            s.failures
                .iter()
                .map(|(k, v)| match k.as_str() {
                    "lost_goal" if !s.lost_goal_reasons.is_empty() => {
                        let why: Vec<String> = s
                            .lost_goal_reasons
                            .iter()
                            .map(|(r, n)| format!("{r} {n}"))
                            .collect();
                        format!("{k} {v} ({})", why.join(", "))
                    }
                    _ => format!("{k} {v}"),
                })
                .collect::<Vec<_>>()
                .join(", ")
        };
        println!(
            "{:28} {:>6} {:>9} {:>7} {:>7} {:>8} {:>8} {:>5} {:>9} {:>5.2}  {}",
            s.name,
            s.trials,
            s.successes,
            pct(s.success_rate),
            s.paper_success_rate.map_or("-".to_owned(), pct),
            secs(s.median_time_s),
            secs(s.p95_time_s),
            s.collisions,
            s.min_clearance_m
                .map_or("-".to_owned(), |c| format!("{:.1} cm", c * 100.0)),
            s.max_acceleration_ratio,
            failures
        );
    }
}
