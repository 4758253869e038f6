//! `whole_body_servo step`: one controller tick for the chain a parameter file names,
//! printed as one JSON object.

use std::path::PathBuf;
use std::process::ExitCode;

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use whole_body_servo::control::{ControlConfig, Controller, Mode};

use super::UsageError;
use super::q_arg::parse_exact;

/// Arguments of `step`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// Controller parameter file (YAML, e.g. config/mbot.yaml); its `urdf_file`,
    /// `base_frame` and `ee_frame` name the chain.
    #[arg(long)]
    config: PathBuf,
    /// Joint positions in chain order (rad or m), comma-separated.
    #[arg(long, allow_hyphen_values = true)]
    q: String,
    /// Goal pose in the base frame: x,y,z (m), qx,qy,qz,qw.
    #[arg(
        long,
        allow_hyphen_values = true,
        conflicts_with = "twist",
        required_unless_present = "twist"
    )]
    goal: Option<String>,
    /// Instead of --goal: an end-effector twist to follow, base frame:
    /// vx,vy,vz (m/s), wx,wy,wz (rad/s) (the jogging tick).
    #[arg(long, allow_hyphen_values = true)]
    twist: Option<String>,
    /// arm or arm_base (default: the file's `mode`).
    #[arg(long)]
    mode: Option<String>,
}

pub(crate) fn run(args: Args) -> anyhow::Result<ExitCode> {
    let usage = |e: &dyn std::fmt::Display| UsageError(e.to_string());
    let cfg = ControlConfig::from_yaml_file(&args.config).map_err(|e| usage(&e))?;
    let (_, chain) = cfg.load_chain().map_err(|e| usage(&e))?;
    let mut params = cfg.params(&chain).map_err(|e| usage(&e))?;
    if let Some(mode) = &args.mode {
        params.mode = mode
            .parse::<Mode>()
            .map_err(|e| UsageError(format!("--mode: {e}")))?;
        params.validate(&chain).map_err(|e| usage(&e))?;
    }
    let q = parse_exact(
        "--q",
        &args.q,
        chain.dof(),
        &format!(
            "the chain {} → {} ({} joints)",
            chain.root(),
            chain.tip(),
            chain.dof()
        ),
    )?;
    let mut controller;
    let out = if let Some(text) = &args.twist {
        let t = parse_exact("--twist", text, 6, "a twist vx,vy,vz,wx,wy,wz")?;
        let twist = [t[0], t[1], t[2], t[3], t[4], t[5]];
        controller = Controller::new(chain, params).map_err(|e| usage(&e))?;
        controller.tick_twist(&q, &twist)
    } else {
        let text = args.goal.as_deref().unwrap_or_default();
        let g = parse_exact("--goal", text, 7, "a pose x,y,z,qx,qy,qz,qw")?;
        let quat = Quaternion::new(g[6], g[3], g[4], g[5]);
        let norm = quat.norm();
        if norm < 1e-9 {
            return Err(UsageError("--goal: the quaternion qx,qy,qz,qw is zero".into()).into());
        }
        let goal = Isometry3::from_parts(
            Translation3::new(g[0], g[1], g[2]),
            UnitQuaternion::from_quaternion(quat),
        );
        controller = Controller::new(chain, params).map_err(|e| usage(&e))?;
        controller.tick(&q, &goal, None)
    };
    let json = serde_json::json!({
        "joint_velocities": out.joint_velocities,
        "base_velocity": out.base_velocity,
        "status": out.status.as_str(),
        "status_detail": out.status,
        "pose_error": out.pose_error,
        "position_error_norm": out.position_error_norm,
        "orientation_error_norm": out.orientation_error_norm,
        "within_tolerance": out.within_tolerance,
        "heading_deg": out.heading_deg,
        "cost_terms": out.cost_terms,
        "solve_time_us": out.solve_time.as_secs_f64() * 1e6,
        "tick_time_us": out.tick_time.as_secs_f64() * 1e6,
        "iterations": out.iterations,
        "sigma_min": out.sigma_min,
        "manipulability": out.manipulability,
        "damping": out.damping,
        "acceleration_conflict": out.acceleration_conflict,
        "collision_rows": out.collision_rows,
    });
    println!("{json}");
    Ok(if out.status.is_ok() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
