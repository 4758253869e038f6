//! [`Summary`] (the `--json` file) and [`write_csv`] (one row per replayed tick).

use std::io::Write;
use std::path::Path;

use serde::Serialize;

use super::command_comparison::Comparison;
use super::error::BagError;
use super::input_timeline::OutlierInput;
use super::replay::Replay;
use crate::servo::Stamp;
use crate::servo::supervisor::{CommandKind, EventOut};

/// What a replay found, for `--json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// The bag.
    pub bag: String,
    /// `exact` or `aligned`.
    pub timing: &'static str,
    /// Where the parameters came from (`--config` file, the bag's `~parameters`, defaults).
    pub parameters: String,
    /// Ticks replayed.
    pub ticks: usize,
    /// First tick (bag clock, s).
    pub start: f64,
    /// Last tick (bag clock, s).
    pub end: f64,
    /// `end − start` (s).
    pub duration: f64,
    /// Position error at the last tick the controller ran (m).
    pub final_position_error: Option<f64>,
    /// Orientation error at that tick (rad).
    pub final_orientation_error: Option<f64>,
    /// Whether a tick reported `e_success`.
    pub goal_reached: bool,
    /// Seconds from the first tick to the first `e_success`.
    pub goal_reached_after: Option<f64>,
    /// Events the replay would publish, with their times (s).
    pub events: Vec<(String, f64)>,
    /// Largest |arm joint velocity| commanded (rad/s).
    pub max_joint_velocity: f64,
    /// Largest base linear speed `hypot(ẋ, ẏ)` commanded (m/s).
    pub max_base_linear_velocity: f64,
    /// Largest |θ̇| commanded (rad/s).
    pub max_base_angular_velocity: f64,
    /// Exact mode: largest difference to the recorded commands (rad/s, m/s).
    pub max_recorded_diff: Option<f64>,
    /// Exact mode: ticks whose phase, command kind or solver status differ from the
    /// recording.
    pub mismatched_ticks: usize,
    /// Exact mode: live ticks cut by the wall-clock `solver_time_limit`.
    pub time_limited_ticks: usize,
    /// `--compare-topic` figures.
    pub comparison: Option<Comparison>,
    /// Wall time of the replay (s).
    pub wall_time: f64,
    /// Bag seconds replayed per wall second.
    pub real_time_factor: f64,
    /// Aligned: inputs recorded outside the span the ticks covered (topic, record time
    /// in s, whether fed before the first tick or not replayed).
    pub outliers: Vec<OutlierInput>,
}

fn secs(s: Stamp) -> f64 {
    s.as_secs_f64()
}

impl Summary {
    /// The summary of `replay`.
    #[must_use]
    pub fn of(replay: &Replay) -> Self {
        let first = replay.ticks.first().map_or(Stamp::ZERO, |t| t.time);
        let last = replay.ticks.last().map_or(Stamp::ZERO, |t| t.time);
        let with_error = replay
            .ticks
            .iter()
            .rev()
            .find(|t| t.position_error.is_some());
        let success = replay
            .ticks
            .iter()
            .find(|t| t.event == Some(EventOut::Success));
        let published = replay
            .ticks
            .iter()
            .filter(|t| t.command != CommandKind::Nothing);
        let (mut joint, mut linear, mut angular) = (0.0_f64, 0.0_f64, 0.0_f64);
        for t in published {
            joint = t.joint_velocities.iter().fold(joint, |m, v| m.max(v.abs()));
            linear = linear.max(t.base_velocity[0].hypot(t.base_velocity[1]));
            angular = angular.max(t.base_velocity[2].abs());
        }
        let wall = replay.wall_time.as_secs_f64();
        Self {
            bag: replay.bag.display().to_string(),
            timing: if replay.exact { "exact" } else { "aligned" },
            parameters: replay.parameters_source.clone(),
            ticks: replay.ticks.len(),
            start: secs(first),
            end: secs(last),
            duration: replay.bag_duration,
            final_position_error: with_error.and_then(|t| t.position_error),
            final_orientation_error: with_error.and_then(|t| t.orientation_error),
            goal_reached: success.is_some(),
            goal_reached_after: success.map(|t| {
                t.time
                    .checked_since(first)
                    .unwrap_or_default()
                    .as_secs_f64()
            }),
            events: replay
                .ticks
                .iter()
                .filter_map(|t| t.event.map(|e| (e.as_str().to_owned(), secs(t.time))))
                .collect(),
            max_joint_velocity: joint,
            max_base_linear_velocity: linear,
            max_base_angular_velocity: angular,
            max_recorded_diff: replay.max_recorded_diff,
            mismatched_ticks: replay.mismatched_ticks,
            time_limited_ticks: replay.time_limited_ticks,
            comparison: replay.comparison.clone(),
            wall_time: wall,
            real_time_factor: if wall > 0.0 {
                replay.bag_duration / wall
            } else {
                f64::INFINITY
            },
            outliers: replay.outliers.clone(),
        }
    }

    /// Writes the summary as pretty JSON to `path`.
    ///
    /// # Errors
    /// [`BagError::Output`].
    pub fn write_json(&self, path: &Path) -> Result<(), BagError> {
        let text = serde_json::to_string_pretty(self).map_err(|e| BagError::Output {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        std::fs::write(path, text + "\n").map_err(|e| BagError::Output {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })
    }
}

fn opt(v: Option<f64>) -> String {
    v.map(|v| v.to_string()).unwrap_or_default()
}

fn opt_stamp(v: Option<Stamp>) -> String {
    v.map(|v| v.to_string()).unwrap_or_default()
}

/// Writes one CSV row per tick: time, phase, command, event, input status, the
/// inputs' stamps, the pose error (m, rad; base frame) and the commands (rad/s; m/s,
/// rad/s), and in exact mode the difference to the recorded command.
///
/// # Errors
/// [`BagError::Output`].
pub fn write_csv(replay: &Replay, out: &mut impl Write) -> std::io::Result<()> {
    let mut header = vec![
        "time".to_owned(),
        "phase".into(),
        "command".into(),
        "event".into(),
        "input_status".into(),
        "joint_states_stamp".into(),
        "goal_stamp".into(),
        "position_error".into(),
        "orientation_error".into(),
    ];
    header.extend(["ex", "ey", "ez", "erx", "ery", "erz"].map(|e| format!("pose_error_{e}")));
    header.extend(replay.joint_names.iter().cloned());
    header.extend(["base_vx".into(), "base_vy".into(), "base_wz".into()]);
    header.push("recorded_diff".into());
    writeln!(out, "{}", header.join(","))?;
    for t in &replay.ticks {
        let mut row = vec![
            t.time.to_string(),
            t.phase.as_str().into(),
            match t.command {
                CommandKind::Nothing => "nothing",
                CommandKind::Zero => "zero",
                CommandKind::Move => "move",
            }
            .into(),
            t.event.map(|e| e.as_str().to_owned()).unwrap_or_default(),
            t.input_status.as_str().into(),
            opt_stamp(t.joint_stamp),
            opt_stamp(t.goal_stamp),
            opt(t.position_error),
            opt(t.orientation_error),
        ];
        match t.pose_error {
            Some(e) => row.extend(e.iter().map(f64::to_string)),
            None => row.extend(std::iter::repeat_n(String::new(), 6)),
        }
        row.extend(t.joint_velocities.iter().map(f64::to_string));
        row.extend(t.base_velocity.iter().map(f64::to_string));
        row.push(opt(t.recorded_diff));
        writeln!(out, "{}", row.join(","))?;
    }
    Ok(())
}
