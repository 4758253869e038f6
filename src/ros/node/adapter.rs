//! The rosrust adapter of the controller node: reads parameters and the robot model,
//! subscribes the inputs into the [`JointStateCache`] / [`TfBuffer`], runs
//! [`NodeCore::tick`] on a timer (or on each `/joint_states`), and publishes the
//! report. All decisions are in [`NodeCore`]; this file only moves messages. A
//! configuration error keeps the node up without commanding ([`super::failed_state`]).

use std::sync::mpsc::{self, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use super::messages::{
    StartWhenReceived, diagnostics, group_command, joint_trajectory, markers, twist,
};
use crate::control::{ControlError, Mode};
use crate::model::RobotModel;
use crate::msgs::obstacle_markers::{markers_from_obstacles, updates_from_markers};
use crate::msgs::tf::isometry_from_pose_msg;
use crate::msgs::{
    diagnostic_msgs, geometry_msgs, sensor_msgs, std_msgs, tf2_msgs, visualization_msgs,
};
use crate::ros::lock::lock;
use crate::ros::params::{ParamError, private_params_as_yaml};
use crate::servo::Stamp;
use crate::servo::goal::PoseGoal;
use crate::servo::jog::JogCommand;
use crate::servo::joint_state_cache::JointStateCache;
use crate::servo::node_core::{InputKind, NodeCore, TickReport};
use crate::servo::position_output::PositionCommand;
use crate::servo::settings::{JointCommand, NodeSettings, SettingsError, Trigger};
use crate::servo::supervisor::{CommandKind, EventOut};
use crate::servo::tf::TfBuffer;

/// Why the node could not start or stopped with an error.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum NodeError {
    /// rosrust could not register with the master.
    #[error("cannot connect to the ROS master: {0}")]
    Init(String),
    /// The private parameters could not be read.
    #[error(transparent)]
    Params(#[from] ParamError),
    /// A node parameter is invalid.
    #[error("invalid parameter: {0}")]
    Settings(#[from] SettingsError),
    /// A controller parameter is invalid (or the robot model does not fit it).
    #[error("invalid controller parameter: {0}")]
    Control(#[from] ControlError),
    /// The robot model could not be loaded.
    #[error("robot model: {0}")]
    Model(String),
    /// A publisher or subscriber could not be created.
    #[error("ROS: {0}")]
    Ros(String),
    /// The ROS master stopped answering while the node ran: the node commanded zero and
    /// exited (non-zero), so that `respawn="true"` starts it again once the master is
    /// back (rosrust cannot re-register a running node).
    #[error(
        "the ROS master stopped answering for {0:.1} s: zero command sent, exiting (a \
         launch file's respawn=\"true\" starts the node again)"
    )]
    MasterLost(f64),
    /// The node was shut down in its configuration-error state (see
    /// [`super::failed_state`]); the error itself was reported once, when it was found.
    #[error("shut down with the configuration error reported above")]
    ShutDownUnconfigured,
}

impl NodeError {
    /// Whether the user's configuration is at fault (parameters, model): exit code 2.
    #[must_use]
    pub fn is_configuration_error(&self) -> bool {
        matches!(
            self,
            Self::Settings(_) | Self::Control(_) | Self::Model(_) | Self::ShutDownUnconfigured
        )
    }
}

/// How often the watchdog asks the master for its state.
const MASTER_CHECK_PERIOD: Duration = Duration::from_millis(250);
/// How long the master may fail to answer before the node stops.
pub(super) const MASTER_TIMEOUT: Duration = Duration::from_millis(1000);

enum Wake {
    Event(String),
    Pose(PoseGoal),
}

pub(super) fn now() -> Stamp {
    Stamp::from_ros(rosrust::now())
}

pub(super) fn ros_err(what: &str, e: impl std::fmt::Display) -> NodeError {
    NodeError::Ros(format!("{what}: {e}"))
}

/// A command publisher on `topic` (queue of one: only the latest command matters).
fn publish_one<T: rosrust::Message>(topic: &str) -> Result<rosrust::Publisher<T>, NodeError> {
    rosrust::publish(topic, 1).map_err(|e| ros_err(topic, e))
}

/// Logs the first few occurrences of a repeated problem, then every 100th.
#[derive(Default)]
struct Throttle(std::sync::atomic::AtomicU64);

impl Throttle {
    fn due(&self) -> bool {
        let k = self.0.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        k <= 5 || k % 100 == 0
    }
}

/// The robot model: `~urdf_file` when given, else the URDF text of `/robot_description`.
fn load_model(settings: &NodeSettings) -> Result<RobotModel, NodeError> {
    Ok(match &settings.urdf_file {
        Some(path) => RobotModel::from_urdf_file(path)
            .map_err(|e| NodeError::Model(format!("~urdf_file '{path}': {e}")))?,
        None => {
            let param = rosrust::param("robot_description")
                .ok_or_else(|| NodeError::Model("bad name robot_description".into()))?;
            let text: String = param.get().map_err(|e| {
                NodeError::Model(format!(
                    "no ~urdf_file given and {} is not readable ({e}): set one of them",
                    param.name()
                ))
            })?;
            RobotModel::from_urdf_str(&text)
                .map_err(|e| NodeError::Model(format!("{}: {e}", param.name())))?
        }
    })
}

/// Command publishers.
struct Commands {
    cmd_vel: Option<rosrust::Publisher<geometry_msgs::Twist>>,
    per_joint: Vec<rosrust::Publisher<std_msgs::Float64>>,
    /// `joint_command: group` (velocities).
    group: Option<rosrust::Publisher<std_msgs::Float64MultiArray>>,
    /// `joint_command: trajectory` on `~joint_trajectory_topic`.
    trajectory: Option<rosrust::Publisher<StartWhenReceived>>,
    /// `joint_command: position_group` (positions).
    positions: Option<rosrust::Publisher<std_msgs::Float64MultiArray>>,
    /// The chain's joints (the trajectory's `joint_names`).
    joint_names: Vec<String>,
    /// The trajectory point's `time_from_start` (s).
    time_from_start: f64,
    /// `~head_command_topics` (`~gaze_enabled`), `~head_joints` order.
    head: Vec<rosrust::Publisher<std_msgs::Float64>>,
}

impl Commands {
    /// The arm and base command of `report` (velocities on a zero or moving tick; the
    /// position output's point, stop or hold as [`NodeCore`] decided).
    fn send(&self, report: &TickReport) {
        if report.command != CommandKind::Nothing {
            if let Some(p) = &self.cmd_vel {
                let _ = p.send(twist(report.base_velocity));
            }
            for (p, v) in self.per_joint.iter().zip(&report.joint_velocities) {
                let _ = p.send(std_msgs::Float64 { data: *v });
            }
            if let Some(p) = &self.group {
                let _ = p.send(group_command(&report.joint_velocities));
            }
        }
        if let Some(p) = &self.trajectory {
            if let Some(message) = joint_trajectory(
                report.position_command,
                &self.joint_names,
                &report.joint_positions,
                &report.joint_velocities,
                self.time_from_start,
            ) {
                let _ = p.send(message);
            }
        }
        if let Some(p) = &self.positions {
            if report.position_command != PositionCommand::Nothing {
                let _ = p.send(group_command(&report.joint_positions));
            }
        }
    }
}

/// Everything the node publishes, shared by the loop thread and the `/joint_states`
/// callback (which ticks in place with `trigger: joint_states`).
struct Outputs {
    commands: Commands,
    event_out: rosrust::Publisher<std_msgs::String>,
    diagnostics_out: rosrust::Publisher<diagnostic_msgs::DiagnosticArray>,
    markers_out: rosrust::Publisher<visualization_msgs::MarkerArray>,
    node_name: String,
    base_frame: String,
}

impl Outputs {
    /// Publishes a tick's commands first, then its event, then diagnostics and markers.
    fn publish(&self, report: &TickReport) {
        self.commands.send(report);
        for (p, q) in self.commands.head.iter().zip(&report.head_command) {
            let _ = p.send(std_msgs::Float64 { data: *q });
        }
        if let Some(event) = report.event {
            self.event(event);
            rosrust::ros_info!("{event}: {}", report.reason);
        }
        // Built and sent only when someone listens (as roscpp nodes check
        // getNumSubscribers()): keeps the tick → command path free of that work.
        if self.diagnostics_out.subscriber_count() > 0 {
            let _ = self
                .diagnostics_out
                .send(diagnostics(report, &self.node_name));
        }
        if self.markers_out.subscriber_count() > 0 {
            let mut array = markers(report, &self.base_frame);
            // The scene as the controller saw it (base frame), gone 0.5 s after the
            // last tick that had it.
            array.markers.extend(
                markers_from_obstacles(
                    &report.obstacles,
                    &self.base_frame,
                    "whole_body_servo/obstacles",
                    report.now,
                    Some(Duration::from_millis(500)),
                )
                .markers,
            );
            let _ = self.markers_out.send(array);
        }
    }

    fn event(&self, event: EventOut) {
        let _ = self.event_out.send(std_msgs::String {
            data: event.as_str().into(),
        });
    }
}

/// The node's state behind one lock: the core, and when the next timer tick is due.
struct Ticker {
    core: NodeCore,
    period: Duration,
    next: Instant,
    /// `trigger: joint_states`: each message ticks; the timer only ticks when they stop.
    js_trigger: bool,
    /// Set at shutdown, before the final zero commands: no tick publishes after them.
    shut_down: bool,
    /// The ROS time of the previous tick: a later tick at an earlier time means the
    /// clock went backwards.
    last_now: Option<Stamp>,
}

impl Ticker {
    /// One tick on the current inputs, published.
    fn tick(&mut self, cache: &Mutex<JointStateCache>, tf: &Mutex<TfBuffer>, out: &Outputs) {
        if self.shut_down {
            return;
        }
        let wall = Instant::now();
        self.next = if self.js_trigger || self.next + self.period < wall {
            wall + self.period
        } else {
            self.next + self.period
        };
        let t = now();
        if let Some(last) = self.last_now.filter(|last| t < *last) {
            // `rosbag play --loop`, a simulator restart, a wall clock stepped back: every
            // stored stamp is from a future that will not come.
            lock(cache).clear();
            lock(tf).clear_dynamic();
            self.core.time_jumped(last, t);
            rosrust::ros_warn!(
                "time went backwards by {:.3} s (from {last} to {t}): dynamic tf and joint \
                 states cleared, zero command until fresh inputs arrive",
                last.checked_since(t).unwrap_or_default().as_secs_f64()
            );
        }
        self.last_now = Some(t);
        let report = {
            let (cache, tf) = (lock(cache), lock(tf));
            self.core.tick(t, &cache, &tf)
        };
        out.publish(report);
    }
}

/// The publishers a node has in every state: `~event_out` and `~diagnostics`.
pub(super) struct StatusPublishers {
    pub(super) event_out: rosrust::Publisher<std_msgs::String>,
    pub(super) diagnostics_out: rosrust::Publisher<diagnostic_msgs::DiagnosticArray>,
}

/// Runs the controller node until SIGINT/SIGTERM (rosrust's handler) and then sends
/// a zero command. `default_name` is the node name unless `__name:=` is given. A
/// configuration error (parameters, robot model) is reported once and the node stays
/// up without commanding until its parameters change or it is shut down
/// ([`super::failed_state`]); it exits non-zero when the ROS master is lost (for a
/// launch file's `respawn`).
///
/// # Errors
/// [`NodeError`]: no master, ROS set-up failures, the master lost, or
/// [`NodeError::ShutDownUnconfigured`] after a configuration error.
pub fn run(default_name: &str) -> Result<(), NodeError> {
    rosrust::try_init(default_name).map_err(|e| NodeError::Init(e.to_string()))?;
    let status = StatusPublishers {
        event_out: rosrust::publish("~event_out", 10).map_err(|e| ros_err("~event_out", e))?,
        diagnostics_out: rosrust::publish("~diagnostics", 10)
            .map_err(|e| ros_err("~diagnostics", e))?,
    };
    let master_lost = start_master_watchdog()?;
    loop {
        let private = private_params_as_yaml()?;
        match configure(&private) {
            Ok((settings, core)) => return serve(&private, settings, core, &status, &master_lost),
            Err(e) if e.is_configuration_error() => {
                super::failed_state::hold(&e, &private, &status, &master_lost)?;
            }
            Err(e) => return Err(e),
        }
    }
}

/// The node settings and core from the private parameters and the robot model.
fn configure(private: &serde_norway::Value) -> Result<(NodeSettings, NodeCore), NodeError> {
    let (settings, config) = NodeSettings::from_private_params(private)?;
    let model = load_model(&settings)?;
    let chain = config
        .chain_in(&model)
        .map_err(|e| NodeError::Model(e.to_string()))?;
    let (params, warnings) = config.params_with_warnings(&chain)?;
    for w in &warnings {
        rosrust::ros_warn!("{w}");
    }
    let core = NodeCore::with_robot_model(&model, chain, params, settings.clone(), now())?;
    Ok((settings, core))
}

/// The master watchdog: rosrust keeps running (and publishing peer to peer) when the
/// master dies, but cannot re-register; the flag tells the node to stop.
fn start_master_watchdog() -> Result<Arc<std::sync::atomic::AtomicBool>, NodeError> {
    let master_lost = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let flag = Arc::clone(&master_lost);
    std::thread::Builder::new()
        .name("master watchdog".into())
        .spawn(move || {
            let mut failing_since: Option<Instant> = None;
            while rosrust::is_ok() {
                std::thread::sleep(MASTER_CHECK_PERIOD);
                match rosrust::state() {
                    Ok(_) => failing_since = None,
                    Err(_) => {
                        let since = *failing_since.get_or_insert_with(Instant::now);
                        if since.elapsed() >= MASTER_TIMEOUT {
                            flag.store(true, std::sync::atomic::Ordering::SeqCst);
                            break;
                        }
                    }
                }
            }
        })
        .map_err(|e| NodeError::Ros(format!("master watchdog thread: {e}")))?;
    Ok(master_lost)
}

/// The configured node: subscribes, ticks and publishes until shutdown or the master
/// is lost.
fn serve(
    private: &serde_norway::Value,
    settings: NodeSettings,
    core: NodeCore,
    status: &StatusPublishers,
    master_lost: &std::sync::atomic::AtomicBool,
) -> Result<(), NodeError> {
    if !core.avoids_collisions() {
        rosrust::ros_warn!(
            "the robot model has no collision geometry: no self-collision or obstacle \
             avoidance (~obstacles markers are rejected)"
        );
    }
    let n = core.joint_names().len();
    let base_frame = core.params().base_frame.clone();
    let node_name = rosrust::name();

    let commands = Commands {
        cmd_vel: match core.params().mode {
            Mode::ArmBase => Some(publish_one("cmd_vel")?),
            Mode::Arm => None,
        },
        per_joint: match settings.joint_command {
            JointCommand::PerJoint => core
                .joint_names()
                .iter()
                .map(|j| publish_one(&format!("{j}_velocity_controller/command")))
                .collect::<Result<_, _>>()?,
            _ => Vec::new(),
        },
        group: match settings.joint_command {
            JointCommand::Group => Some(publish_one(settings.group_command_topic())?),
            _ => None,
        },
        trajectory: match settings.joint_command {
            JointCommand::Trajectory => Some(publish_one(&settings.joint_trajectory_topic)?),
            _ => None,
        },
        positions: match settings.joint_command {
            JointCommand::PositionGroup => Some(publish_one(settings.group_command_topic())?),
            _ => None,
        },
        joint_names: core.joint_names().to_vec(),
        time_from_start: settings.trajectory_duration(core.params().dt()),
        head: if settings.gaze.enabled {
            settings
                .gaze
                .command_topics()
                .iter()
                .map(|topic| publish_one(topic))
                .collect::<Result<_, _>>()?
        } else {
            Vec::new()
        },
    };
    let out = Arc::new(Outputs {
        commands,
        event_out: status.event_out.clone(),
        diagnostics_out: status.diagnostics_out.clone(),
        markers_out: rosrust::publish("~markers", 1).map_err(|e| ros_err("~markers", e))?,
        node_name,
        base_frame,
    });
    // The private parameters the node runs with, latched: a bag that records them
    // replays with them (`whole_body_servo replay`).
    let mut parameters_out = rosrust::publish::<std_msgs::String>("~parameters", 1)
        .map_err(|e| ros_err("~parameters", e))?;
    parameters_out.set_latching(true);
    let _ = parameters_out.send(std_msgs::String {
        data: serde_norway::to_string(private).unwrap_or_default(),
    });

    let cache = Arc::new(Mutex::new(JointStateCache::new()));
    let tf = Arc::new(Mutex::new(TfBuffer::default()));
    let (wake, woken) = mpsc::channel::<Wake>();
    let js_trigger = settings.trigger == Trigger::JointStates;
    let period = crate::servo::saturating_duration(core.params().dt());
    let ticker = Arc::new(Mutex::new(Ticker {
        core,
        period,
        next: Instant::now() + period,
        js_trigger,
        shut_down: false,
        last_now: None,
    }));
    let _joint_states = {
        let (cache, tf, ticker, out) = (
            Arc::clone(&cache),
            Arc::clone(&tf),
            Arc::clone(&ticker),
            Arc::clone(&out),
        );
        let throttle = Throttle::default();
        rosrust::subscribe("joint_states", 20, move |msg: sensor_msgs::JointState| {
            let result = lock(&cache).update_from_msg(&msg, now());
            match result {
                // Ticks here, in rosrust's callback thread: handing the message to the
                // loop thread would add a thread wake-up to every command's latency.
                Ok(()) if js_trigger => lock(&ticker).tick(&cache, &tf, &out),
                Ok(()) => {}
                Err(e) => {
                    let text = format!("joint_states ignored: {e}");
                    lock(&ticker)
                        .core
                        .input_rejected(InputKind::JointStates, &text);
                    if throttle.due() {
                        rosrust::ros_warn!("{text}");
                    }
                }
            }
        })
        .map_err(|e| ros_err("joint_states", e))?
    };
    let _tf_subscribers = [("/tf", false), ("/tf_static", true)]
        .into_iter()
        .map(|(topic, is_static)| {
            let tf = Arc::clone(&tf);
            let ticker = Arc::clone(&ticker);
            let throttle = Throttle::default();
            rosrust::subscribe(topic, 100, move |msg: tf2_msgs::TFMessage| {
                let errors = lock(&tf).insert_tf_message(&msg, is_static);
                if errors.is_empty() {
                    return;
                }
                let mut ticker = lock(&ticker);
                for e in errors {
                    let text = format!("{topic}: {e}");
                    ticker.core.input_rejected(InputKind::Tf, &text);
                    if throttle.due() {
                        rosrust::ros_warn!("{text}");
                    }
                }
            })
            .map_err(|e| ros_err(topic, e))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let _event_in = {
        let wake = wake.clone();
        rosrust::subscribe("~event_in", 10, move |msg: std_msgs::String| {
            let _ = wake.send(Wake::Event(msg.data));
        })
        .map_err(|e| ros_err("~event_in", e))?
    };
    let _goal_pose = {
        let wake = wake.clone();
        let topic = settings.goal_pose_topic.clone();
        rosrust::subscribe(&topic.clone(), 1, move |msg: geometry_msgs::PoseStamped| {
            match isometry_from_pose_msg(&msg.pose, &msg.header.frame_id, "goal_pose") {
                Ok(frame_t_goal) => {
                    let stamp = match Stamp::from_ros(msg.header.stamp) {
                        s if s.is_zero() => now(),
                        s => s,
                    };
                    let _ = wake.send(Wake::Pose(PoseGoal {
                        frame: msg.header.frame_id.trim_start_matches('/').to_owned(),
                        frame_t_goal,
                        stamp,
                    }));
                }
                Err(e) => {
                    rosrust::ros_warn!("{topic}: ignored: {e}");
                }
            }
        })
        .map_err(|e| ros_err(&settings.goal_pose_topic, e))?
    };
    let _delta_twist_cmds = {
        let ticker = Arc::clone(&ticker);
        let throttle = Throttle::default();
        rosrust::subscribe(
            "~delta_twist_cmds",
            10,
            move |msg: geometry_msgs::TwistStamped| {
                let (l, a) = (&msg.twist.linear, &msg.twist.angular);
                let command = JogCommand {
                    frame: msg.header.frame_id.clone(),
                    twist: [l.x, l.y, l.z, a.x, a.y, a.z],
                    received: now(),
                };
                let result = lock(&ticker).core.receive_twist(command);
                if let Err(e) = result {
                    if throttle.due() {
                        rosrust::ros_warn!("{e}");
                    }
                }
            },
        )
        .map_err(|e| ros_err("~delta_twist_cmds", e))?
    };
    let _obstacles = {
        let ticker = Arc::clone(&ticker);
        let base_frame = out.base_frame.clone();
        let throttle = Throttle::default();
        rosrust::subscribe(
            "~obstacles",
            10,
            move |msg: visualization_msgs::MarkerArray| {
                let (updates, errors) = updates_from_markers(&msg, &base_frame);
                let mut ticker = lock(&ticker);
                let before = ticker.core.report().obstacles_rejected;
                ticker.core.update_obstacles(updates, errors, now());
                let report = ticker.core.report();
                if report.obstacles_rejected > before && throttle.due() {
                    rosrust::ros_warn!("~obstacles: {}", report.obstacles_last_error);
                }
            },
        )
        .map_err(|e| ros_err("~obstacles", e))?
    };
    drop(wake);
    {
        let ticker = lock(&ticker);
        let params = ticker.core.params();
        rosrust::ros_info!(
            "{}: {n} joints, mode {}, {} Hz ({}), goal frame '{}' in '{}', {}",
            out.node_name,
            params.mode.as_str(),
            params.rate,
            if js_trigger {
                "ticking on each /joint_states"
            } else {
                "timer"
            },
            settings.goal_frame,
            out.base_frame,
            if settings.autostart {
                "running (autostart)"
            } else {
                "idle until e_start"
            }
        );
        match ticker.core.collision_model() {
            Some(model) => {
                rosrust::ros_info!("{}: collision model: {}", out.node_name, model.summary());
                for w in model.warnings() {
                    rosrust::ros_warn!("{}: collision model: {w}", out.node_name);
                }
            }
            None => {
                rosrust::ros_info!(
                    "{}: no collision geometry (the URDF has no <collision> elements)",
                    out.node_name
                );
            }
        }
    }

    while rosrust::is_ok() {
        if master_lost.load(std::sync::atomic::Ordering::SeqCst) {
            break;
        }
        let wait = lock(&ticker)
            .next
            .saturating_duration_since(Instant::now())
            .min(Duration::from_millis(100));
        match woken.recv_timeout(wait) {
            Ok(Wake::Event(text)) => {
                let mut ticker = lock(&ticker);
                match ticker.core.handle_event(&text, now()) {
                    Ok(Some(EventOut::Stopped)) => {
                        out.event(EventOut::Stopped);
                        // From the next tick on the robot brakes to rest within its
                        // acceleration limits, every safety row active (a fault still
                        // zeroes at once); an extra tick now would double the rate of change.
                        rosrust::ros_info!("e_stopped: braking to rest");
                    }
                    Ok(_) => {
                        rosrust::ros_info!("{text}: {}", ticker.core.phase().as_str());
                    }
                    Err(e) => {
                        rosrust::ros_warn!("{e}");
                    }
                }
            }
            Ok(Wake::Pose(goal)) => lock(&ticker).core.set_pose_goal(goal),
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => break,
        }
        // The timer tick (with `trigger: joint_states`, only when they stop coming: the
        // stale-input check still runs and commands zero).
        let mut ticker = lock(&ticker);
        if Instant::now() >= ticker.next {
            ticker.tick(&cache, &tf, &out);
        }
    }
    // Shutdown (SIGINT/SIGTERM, or the master lost): publishers still work; no tick
    // publishes any more; command zero a few times.
    let stop = {
        let mut ticker = lock(&ticker);
        ticker.shut_down = true;
        ticker.core.shutdown_command().clone()
    };
    for _ in 0..3 {
        out.commands.send(&stop);
        std::thread::sleep(Duration::from_millis(30));
    }
    std::thread::sleep(Duration::from_millis(150));
    if master_lost.load(std::sync::atomic::Ordering::SeqCst) {
        let e = NodeError::MasterLost(MASTER_TIMEOUT.as_secs_f64());
        rosrust::ros_err!("{e}");
        return Err(e);
    }
    Ok(())
}
