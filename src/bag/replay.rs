//! [`replay`]: a bag through [`NodeCore`] — the node's supervisor, goal hold, event
//! handling and controller — tick by tick on the bag's clock.
//!
//! * **Exact** (the bag holds the node's `~diagnostics`): one tick per recorded
//!   diagnostics message, at its `stamp`, on the inputs it recorded
//!   ([`NodeCore::tick_recorded`]), after the `~event_in` texts it recorded as handled
//!   before it. Every tick is replayed, idle ones included, so the stateful
//!   controller (warm start, posture planner, active set) sees the live sequence and
//!   the commands match the live node's (to ≤ 1e-9; `max_recorded_diff`).
//! * **Aligned** (no diagnostics, or `Timing::Aligned`): ticks every `1/rate` s from
//!   the first input's record time; before each tick, every input recorded at or
//!   before it is fed to a [`JointStateCache`] / [`TfBuffer`] as the node's
//!   subscribers would (joint states stamped with their header stamp, or the record
//!   time when it is zero; `~event_in` handled at its record time; goal poses set).
//!   The bag's clock is the record time: it is when the live node received the
//!   messages (the recorder is another subscriber), which header stamps are not.
//!   The ticks span the inputs' dense span ([`InputTimeline::dense_span`]): inputs
//!   recorded more than `max_input_gap` away from it (a message at `t = 0` under
//!   `/use_sim_time`) are reported in [`Replay::outliers`], and at most
//!   [`MAX_ALIGNED_TICKS`] ticks are run.
//!
//! Without any `~event_in` in the bag, the run starts at the first tick (as with
//! `autostart`).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use super::command_comparison::{CommandSeries, Comparison, ReplayedCommand, compare};
use super::error::BagError;
use super::input_timeline::{Input, InputTimeline, InputTopics, OutlierInput, resolve};
use super::reader::BagFile;
use super::recorded_ticks::RecordedTick;
use crate::control::Mode;
use crate::model::RobotModel;
use crate::msgs::tf::isometry_from_pose_msg;
use crate::msgs::{diagnostic_msgs, std_msgs};
use crate::servo::Stamp;
use crate::servo::goal::PoseGoal;
use crate::servo::joint_state_cache::JointStateCache;
use crate::servo::supervisor::{CommandKind, EventOut, Phase};
use crate::servo::tf::TfBuffer;
use crate::servo::{InputStatus, NodeCore, NodeSettings};

/// How ticks are timed and fed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Timing {
    /// Exact when the bag has the diagnostics topic, else aligned.
    Auto,
    /// The recorded diagnostics' ticks and inputs (error without them).
    Exact,
    /// Ticks at `rate` on the bag clock, inputs by record time.
    Aligned,
}

/// What to replay and how.
#[derive(Debug, Clone)]
pub struct ReplayOptions {
    /// The node's YAML parameters (`config/mbot.yaml`); `None`: those the live node
    /// published on its latched `~parameters` topic when the bag has it, else
    /// `default_config`.
    pub config: Option<PathBuf>,
    /// The parameter file when neither `config` nor the bag gives parameters; `None`:
    /// the built-in defaults.
    pub default_config: Option<PathBuf>,
    /// The URDF; `None`: the bag's `/robot_description` topic if it has one, else the
    /// config's `urdf_file`, else `robots/mbot.urdf`.
    pub urdf: Option<PathBuf>,
    /// The robot config (collision settings, see the node's `~robot_config`); `None`:
    /// the parameters' `robot_config`, or — when that path does not exist here (a bag
    /// recorded on another machine) — `robots/<its file name>` in the working folder.
    pub robot_config: Option<PathBuf>,
    /// Overrides the config's `mode`.
    pub mode: Option<Mode>,
    /// Overrides the config's `goal_frame`.
    pub goal_frame: Option<String>,
    /// Further parameter overrides `(key, YAML value)`, applied last (e.g. what the
    /// launch file set: `position_tolerance`, `solver_time_limit`).
    pub set: Vec<(String, String)>,
    /// Exact / aligned.
    pub timing: Timing,
    /// The live node's name (resolves `~diagnostics`, `~event_in`, `~goal_pose`).
    pub node_name: String,
    /// The diagnostics topic; `None`: `<node_name>/diagnostics`.
    pub diagnostics_topic: Option<String>,
    /// A recorded command topic to compare the replayed commands with.
    pub compare_topic: Option<String>,
    /// Aligned: record times further apart than this split the inputs; only the
    /// densest part is ticked through (see [`InputTimeline::dense_span`]). Default
    /// [`DEFAULT_MAX_INPUT_GAP`].
    pub max_input_gap: Duration,
}

/// The default [`ReplayOptions::max_input_gap`]: 10 s. A live system publishes its
/// joint states many times a second, so a longer silence in a bag is a clock jump or
/// a message recorded before `/clock` arrived, not a part of the run.
pub const DEFAULT_MAX_INPUT_GAP: Duration = Duration::from_secs(10);

/// The most ticks a time-aligned replay runs (and holds in [`Replay::ticks`]):
/// 2·10⁶, 27.8 h of bag at 20 Hz. A longer span is an error.
pub const MAX_ALIGNED_TICKS: u32 = 2_000_000;

impl Default for ReplayOptions {
    fn default() -> Self {
        Self {
            config: None,
            default_config: None,
            urdf: None,
            robot_config: None,
            mode: None,
            goal_frame: None,
            set: Vec::new(),
            timing: Timing::Auto,
            node_name: "/whole_body_servo".into(),
            diagnostics_topic: None,
            compare_topic: None,
            max_input_gap: DEFAULT_MAX_INPUT_GAP,
        }
    }
}

/// One replayed tick.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayedTick {
    /// The tick's time (bag clock).
    pub time: Stamp,
    /// Phase after the tick.
    pub phase: Phase,
    /// What the node would publish.
    pub command: CommandKind,
    /// The event it would publish.
    pub event: Option<EventOut>,
    /// How its inputs were judged.
    pub input_status: InputStatus,
    /// Newest `/joint_states` stamp used (aligned) or recorded (exact).
    pub joint_stamp: Option<Stamp>,
    /// Stamp of the goal used.
    pub goal_stamp: Option<Stamp>,
    /// Pose error `[m; rad]` (base frame), when the controller ran.
    pub pose_error: Option<[f64; 6]>,
    /// Position error norm (m), when the controller ran.
    pub position_error: Option<f64>,
    /// Orientation error angle (rad), when the controller ran.
    pub orientation_error: Option<f64>,
    /// Arm command (rad/s, chain order).
    pub joint_velocities: Vec<f64>,
    /// Base command `[ẋ, ẏ, θ̇]` (m/s, rad/s).
    pub base_velocity: [f64; 3],
    /// Exact mode: largest difference to the command the live node recorded.
    pub recorded_diff: Option<f64>,
}

/// The result of a replay.
#[derive(Debug, Clone)]
pub struct Replay {
    /// The bag.
    pub bag: PathBuf,
    /// `true`: exact, `false`: aligned.
    pub exact: bool,
    /// The chain's joint names (CSV columns).
    pub joint_names: Vec<String>,
    /// Every tick.
    pub ticks: Vec<ReplayedTick>,
    /// Exact mode: largest command difference to the recorded diagnostics, over all
    /// ticks (rad/s, m/s).
    pub max_recorded_diff: Option<f64>,
    /// Exact mode: ticks whose phase, command kind or solver status differ from the
    /// recorded ones.
    pub mismatched_ticks: usize,
    /// Exact mode: live ticks whose solve Clarabel's wall-clock `solver_time_limit`
    /// cut (`solver_status: time_limit`); such ticks need not replay exactly.
    pub time_limited_ticks: usize,
    /// `--compare-topic` figures.
    pub comparison: Option<Comparison>,
    /// Wall time the replay took (reading the bag excluded).
    pub wall_time: Duration,
    /// Seconds of bag replayed (first to last tick).
    pub bag_duration: f64,
    /// Where the parameters came from: `--config FILE`, the bag's `~parameters`
    /// topic (what the live node ran with), or the defaults; `--set` applies on top.
    pub parameters_source: String,
    /// Aligned: the inputs recorded outside the span the ticks covered (more than
    /// `max_input_gap` from it), in record-time order; empty in exact mode.
    pub outliers: Vec<OutlierInput>,
}

fn config_error(e: impl std::fmt::Display) -> BagError {
    BagError::Config(e.to_string())
}

/// The live node's parameters, recorded from its latched `~parameters` topic (the
/// last message), as YAML.
fn recorded_parameters(
    bag: &BagFile,
    topic: &str,
) -> Result<Option<serde_norway::Value>, BagError> {
    if !bag.has_topic(topic) {
        return Ok(None);
    }
    let Some((_, text)) = bag.decode_topic::<std_msgs::String>(topic)?.pop() else {
        return Ok(None);
    };
    serde_norway::from_str(&text.data)
        .map(Some)
        .map_err(|e| BagError::Config(format!("{}: {topic}: {e}", bag.path().display())))
}

/// Node settings and controller configuration — from `--config`, else the bag's
/// `~parameters` (what the live node ran with), else the defaults — with the
/// overrides; and where they came from.
type LoadedSettings = (
    NodeSettings,
    crate::control::ControlConfig,
    Option<PathBuf>,
    String,
);

fn load_settings(bag: &BagFile, options: &ReplayOptions) -> Result<LoadedSettings, BagError> {
    let parameters_topic = resolve(&options.node_name, "~parameters");
    // (parameters, where they came from, the folder relative `urdf_file`s start from)
    let read = |path: &Path| -> Result<(serde_norway::Value, String, Option<PathBuf>), BagError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| BagError::Config(format!("--config {}: {e}", path.display())))?;
        let value = serde_norway::from_str::<serde_norway::Value>(&text)
            .map_err(|e| BagError::Config(format!("--config {}: {e}", path.display())))?;
        Ok((
            value,
            path.display().to_string(),
            path.parent().map(Path::to_path_buf),
        ))
    };
    let (mut value, source, config_dir) = match (&options.config, &options.default_config) {
        (Some(path), _) => read(path)?,
        (None, fallback) => match (recorded_parameters(bag, &parameters_topic)?, fallback) {
            (Some(value), _) => (value, format!("the bag's {parameters_topic}"), None),
            (None, Some(path)) => read(path)?,
            (None, None) => (
                serde_norway::Value::Mapping(serde_norway::Mapping::new()),
                "defaults".to_owned(),
                None,
            ),
        },
    };
    if let serde_norway::Value::Mapping(map) = &mut value {
        if let Some(mode) = options.mode {
            map.insert("mode".into(), mode.as_str().into());
        }
        if let Some(frame) = &options.goal_frame {
            map.insert("goal_frame".into(), frame.as_str().into());
        }
        for (key, text) in &options.set {
            let v: serde_norway::Value = serde_norway::from_str(text)
                .map_err(|e| BagError::Config(format!("--set {key}={text}: {e}")))?;
            map.insert(key.as_str().into(), v);
        }
    } else {
        return Err(BagError::Config(
            "the config file is not a mapping of parameter keys".into(),
        ));
    }
    let (settings, mut config) = NodeSettings::from_private_params(&value)
        .map_err(|e| BagError::Config(format!("{source}: {e}")))?;
    // The controller's files (`joint_limits_file`), relative to the config file too.
    if let Some(dir) = &config_dir {
        config.resolve_paths_from(dir);
    }
    // The node's `urdf_file`, relative to the config file like the controller's loader.
    let urdf = settings.urdf_file.as_ref().map(|u| {
        let u = PathBuf::from(u);
        match &config_dir {
            Some(dir) if u.is_relative() => dir.join(u),
            _ => u,
        }
    });
    Ok((settings, config, urdf, source))
}

fn load_model(
    bag: &BagFile,
    options: &ReplayOptions,
    config_urdf: Option<PathBuf>,
) -> Result<RobotModel, BagError> {
    let from_file = |path: &Path| {
        RobotModel::from_urdf_file(path)
            .map_err(|e| BagError::Config(format!("URDF {}: {e}", path.display())))
    };
    if let Some(path) = &options.urdf {
        return from_file(path);
    }
    if bag.has_topic("/robot_description") {
        let texts = bag.decode_topic::<std_msgs::String>("/robot_description")?;
        if let Some((_, text)) = texts.last() {
            return RobotModel::from_urdf_str(&text.data).map_err(|e| {
                BagError::Config(format!("{}: /robot_description: {e}", bag.path().display()))
            });
        }
    }
    from_file(&config_urdf.unwrap_or_else(|| PathBuf::from("robots/mbot.urdf")))
}

/// Points `settings.robot_config` at a file that exists here (see
/// [`ReplayOptions::robot_config`]); returns a note when it had to look elsewhere.
fn resolve_robot_config(
    settings: &mut NodeSettings,
    options: &ReplayOptions,
) -> Result<Option<String>, BagError> {
    if let Some(path) = &options.robot_config {
        if !path.exists() {
            return Err(BagError::Config(format!(
                "--robot-config {}: no such file",
                path.display()
            )));
        }
        settings.robot_config = Some(path.display().to_string());
        return Ok(None);
    }
    let Some(recorded) = settings.robot_config.clone() else {
        // As a live node without one: no self-collision avoidance.
        return Ok(None);
    };
    if Path::new(&recorded).exists() {
        return Ok(None);
    }
    let local = Path::new(&recorded)
        .file_name()
        .map(|name| Path::new("robots").join(name))
        .filter(|p| p.exists());
    match local {
        Some(local) => {
            settings.robot_config = Some(local.display().to_string());
            Ok(Some(format!(
                "robot_config {recorded} is not here: using {}",
                local.display()
            )))
        }
        None => Err(BagError::Config(format!(
            "robot_config {recorded}: no such file here (nor robots/ in the working \
             folder): give --robot-config"
        ))),
    }
}

/// Replays the bag at `path` (see the module docs).
///
/// # Errors
/// [`BagError`]: unreadable/corrupt bag, missing topics, wrong message types,
/// diagnostics without the keys exact replay needs, invalid configuration.
pub fn replay(path: impl AsRef<Path>, options: &ReplayOptions) -> Result<Replay, BagError> {
    let bag = BagFile::open(path)?;
    replay_bag(&bag, options)
}

/// [`replay`] of a bag already read.
///
/// # Errors
/// As [`replay`].
pub fn replay_bag(bag: &BagFile, options: &ReplayOptions) -> Result<Replay, BagError> {
    let (mut settings, config, config_urdf, mut parameters_source) = load_settings(bag, options)?;
    let model = load_model(bag, options, config_urdf)?;
    if let Some(note) = resolve_robot_config(&mut settings, options)? {
        parameters_source = format!("{parameters_source} ({note})");
    }
    let chain = config.chain_in(&model).map_err(config_error)?;
    let params = config.params(&chain).map_err(config_error)?;
    let diagnostics_topic = options
        .diagnostics_topic
        .clone()
        .unwrap_or_else(|| resolve(&options.node_name, "~diagnostics"));
    let exact = match options.timing {
        Timing::Exact => true,
        Timing::Aligned => false,
        Timing::Auto => bag.has_topic(&diagnostics_topic),
    };
    let mut ticks = Vec::new();
    let started = Instant::now();
    let (joint_names, max_recorded_diff, mismatched_ticks);
    let mut time_limited_ticks = 0;
    let mut outliers = Vec::new();
    if exact {
        let recorded = recorded_ticks(bag, &diagnostics_topic)?;
        let first = recorded.first().map_or(Stamp::ZERO, |t| t.stamp);
        if !recorded.iter().any(|t| !t.events_in.is_empty()) {
            settings.autostart = true;
        }
        let mut core = NodeCore::with_robot_model(&model, chain, params, settings, first)
            .map_err(config_error)?;
        joint_names = core.joint_names().to_vec();
        let (mut max_diff, mut mismatched) = (0.0_f64, 0);
        for tick in &recorded {
            for (text, at) in &tick.events_in {
                // Unknown texts were rejected live too.
                let _ = core.handle_event(text, *at);
            }
            let report = core.tick_recorded(tick.stamp, &tick.inputs);
            let mut row = row_of(report);
            row.joint_stamp = tick.joint_stamp;
            let diff = report
                .joint_velocities
                .iter()
                .chain(&report.base_velocity)
                .zip(tick.joint_velocities.iter().chain(&tick.base_velocity))
                .map(|(a, b)| (a - b).abs())
                .fold(0.0_f64, f64::max);
            let lengths_match = tick.joint_velocities.len() == report.joint_velocities.len();
            let diff = if lengths_match { diff } else { f64::INFINITY };
            max_diff = max_diff.max(diff);
            let command = match report.command {
                CommandKind::Nothing => "nothing",
                CommandKind::Zero => "zero",
                CommandKind::Move => "move",
            };
            let status = report.controller.as_ref().map(|o| o.status.as_str());
            if tick.solver_status.as_deref() == Some("time_limit") {
                time_limited_ticks += 1;
            }
            if report.phase.as_str() != tick.phase
                || command != tick.command
                || status != tick.solver_status.as_deref()
            {
                mismatched += 1;
            }
            row.recorded_diff = Some(diff);
            ticks.push(row);
        }
        max_recorded_diff = Some(max_diff);
        mismatched_ticks = mismatched;
    } else {
        let topics = InputTopics::for_node(&options.node_name, &settings.goal_pose_topic);
        let timeline = InputTimeline::from_bag(bag, &topics)?;
        let Some(span) = timeline.dense_span(options.max_input_gap) else {
            return Err(BagError::MissingTopics {
                path: bag.path().to_path_buf(),
                reason: "no input messages".into(),
                found: bag.topics_text(),
            });
        };
        outliers = timeline.outliers(&span, &topics);
        if !timeline.has_events {
            settings.autostart = true;
        }
        let dt = crate::servo::saturating_duration(params.dt());
        let tick_count = aligned_tick_count(bag, span.start, span.end, dt)?;
        let mut core = NodeCore::with_robot_model(&model, chain, params, settings, span.start)
            .map_err(config_error)?;
        joint_names = core.joint_names().to_vec();
        let mut cache = JointStateCache::new();
        let mut tf = TfBuffer::default();
        // Inputs before the span are fed before its first tick; those after it never.
        let inputs = &timeline.inputs[..span.last];
        let mut next = 0;
        for k in 0..tick_count {
            let now = span.start.saturating_add(dt * k);
            while let Some((t, input)) = inputs.get(next).filter(|(t, _)| *t <= now) {
                next += 1;
                feed(&mut core, &mut cache, &mut tf, *t, input);
            }
            ticks.push(row_of(core.tick(now, &cache, &tf)));
        }
        max_recorded_diff = None;
        mismatched_ticks = 0;
    }
    let wall_time = started.elapsed();
    let comparison = match &options.compare_topic {
        Some(topic) => {
            let series = CommandSeries::from_bag(bag, topic, &joint_names)?;
            let published: Vec<ReplayedCommand<'_>> = ticks
                .iter()
                .filter(|t| t.command != CommandKind::Nothing)
                .map(|t| (t.time, t.joint_velocities.as_slice(), &t.base_velocity))
                .collect();
            Some(compare(&series, &published))
        }
        None => None,
    };
    let bag_duration = match (ticks.first(), ticks.last()) {
        (Some(a), Some(b)) => b
            .time
            .checked_since(a.time)
            .unwrap_or_default()
            .as_secs_f64(),
        _ => 0.0,
    };
    Ok(Replay {
        bag: bag.path().to_path_buf(),
        exact,
        joint_names,
        ticks,
        max_recorded_diff,
        mismatched_ticks,
        time_limited_ticks,
        comparison,
        wall_time,
        bag_duration,
        parameters_source,
        outliers,
    })
}

/// Ticks `start, start + dt, …` up to `end`: `⌊(end − start)/dt⌋ + 1`.
///
/// # Errors
/// [`BagError::TooLong`] above [`MAX_ALIGNED_TICKS`]; [`BagError::Config`] for a zero
/// `dt`.
fn aligned_tick_count(
    bag: &BagFile,
    start: Stamp,
    end: Stamp,
    dt: Duration,
) -> Result<u32, BagError> {
    let span = end.checked_since(start).unwrap_or_default();
    if dt.is_zero() {
        return Err(BagError::Config("the tick period 1/rate is zero".into()));
    }
    let count = span.as_nanos() / dt.as_nanos() + 1;
    u32::try_from(count)
        .ok()
        .filter(|c| *c <= MAX_ALIGNED_TICKS)
        .ok_or_else(|| BagError::TooLong {
            path: bag.path().to_path_buf(),
            span: span.as_secs_f64(),
            ticks: count,
            max: MAX_ALIGNED_TICKS,
        })
}

fn recorded_ticks(bag: &BagFile, topic: &str) -> Result<Vec<RecordedTick>, BagError> {
    let messages = bag.decode_topic::<diagnostic_msgs::DiagnosticArray>(topic)?;
    if messages.is_empty() {
        return Err(BagError::MissingTopics {
            path: bag.path().to_path_buf(),
            reason: format!("exact replay needs the node's diagnostics on {topic}"),
            found: bag.topics_text(),
        });
    }
    let mut ticks = messages
        .iter()
        .map(|(time, m)| {
            RecordedTick::parse(*time, m).map_err(|reason| BagError::Diagnostics {
                path: bag.path().to_path_buf(),
                topic: topic.to_owned(),
                time: *time,
                reason,
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    ticks.sort_by_key(|t| t.stamp);
    Ok(ticks)
}

fn feed(
    core: &mut NodeCore,
    cache: &mut JointStateCache,
    tf: &mut TfBuffer,
    t: Stamp,
    input: &Input,
) {
    match input {
        // Bad messages are ignored as the node's subscribers ignore them.
        Input::JointState(m) => {
            let _ = cache.update_from_msg(m, t);
        }
        Input::Tf(m, is_static) => {
            let _ = tf.insert_tf_message(m, *is_static);
        }
        Input::Event(text) => {
            let _ = core.handle_event(text, t);
        }
        Input::GoalPose(m) => {
            if let Ok(frame_t_goal) =
                isometry_from_pose_msg(&m.pose, &m.header.frame_id, "goal_pose")
            {
                let stamp = match Stamp::from_ros(m.header.stamp) {
                    s if s.is_zero() => t,
                    s => s,
                };
                core.set_pose_goal(PoseGoal {
                    frame: m.header.frame_id.trim_start_matches('/').to_owned(),
                    frame_t_goal,
                    stamp,
                });
            }
        }
        Input::Obstacles(m) => {
            let (updates, errors) = crate::msgs::obstacle_markers::updates_from_markers(
                m,
                &core.params().base_frame.clone(),
            );
            core.update_obstacles(updates, errors, t);
        }
    }
}

fn row_of(report: &crate::servo::TickReport) -> ReplayedTick {
    let out = report.controller.as_ref();
    ReplayedTick {
        time: report.now,
        phase: report.phase,
        command: report.command,
        event: report.event,
        input_status: report.input_status,
        joint_stamp: report.joint_stamps.map(|s| s.1),
        goal_stamp: report.goal.map(|g| g.stamp),
        pose_error: out.map(|o| o.pose_error),
        position_error: out.map(|o| o.position_error_norm),
        orientation_error: out.map(|o| o.orientation_error_norm),
        joint_velocities: report.joint_velocities.clone(),
        base_velocity: report.base_velocity,
        recorded_diff: None,
    }
}
