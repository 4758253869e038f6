//! The node loop: rosrust subscriptions feed a channel, one thread owns the
//! [`Driver`], cycles it at the table's rate and publishes what it read.

use std::path::PathBuf;
use std::sync::mpsc::{Receiver, Sender, channel};
use std::time::{Duration, Instant};

use super::report::{Severity, event_report, state_report};
use super::settings::{DynamixelNodeError, NodeParams, TableOverrides, TableSource, load_table};
use crate::dynamixel::{CycleReport, Driver, DriverConfig, DriverState};
use crate::msgs::{sensor_msgs, std_msgs};
use crate::ros::params::private_params_as_yaml;

/// The default node name (roslaunch's `__name:=` replaces it).
const NODE_NAME: &str = "dynamixel";

/// What the subscription callbacks hand to the loop.
enum Input {
    /// A velocity command for joint `index` (table order), rad/s, received at `at`
    /// (since the node's start, monotonic).
    Velocity {
        index: usize,
        value: f64,
        at: Duration,
    },
    /// A string on `~event_in`.
    Event(String),
}

fn ros_error(what: &str, error: impl std::fmt::Display) -> DynamixelNodeError {
    DynamixelNodeError::Ros(format!("{what}: {error}"))
}

fn log(severity: Severity, line: &str) {
    match severity {
        Severity::Info => {
            rosrust::ros_info!("{line}");
        }
        Severity::Warn => {
            rosrust::ros_warn!("{line}");
        }
        Severity::Error => {
            rosrust::ros_err!("{line}");
        }
    }
}

/// Runs the driver node until SIGINT/SIGTERM (see the module docs of
/// [`super`]). `command_line_table` is `--config`; a table given there is loaded (and
/// a bad one rejected) before ROS starts.
///
/// # Errors
/// [`DynamixelNodeError`] for a bad table or parameter (before the servos are touched)
/// or a rosrust failure.
pub fn run(command_line_table: Option<PathBuf>) -> Result<(), DynamixelNodeError> {
    let early = command_line_table
        .as_ref()
        .map(|path| {
            load_table(
                &TableSource::CommandLine(path.clone()),
                &TableOverrides::default(),
            )
        })
        .transpose()?;
    rosrust::try_init(NODE_NAME).map_err(|e| ros_error("rosrust::init", e))?;
    let params = NodeParams::from_yaml(&private_params_as_yaml()?);
    for name in &params.unknown {
        rosrust::ros_warn!("unknown private parameter ~{name} ignored");
    }
    let config = match early {
        Some(mut config) => {
            params.overrides.apply(&mut config)?;
            config
        }
        None => load_table(&params.table_source(None)?, &params.overrides)?,
    };
    rosrust::ros_info!(
        "{} joints on {} at {} bit/s, {} Hz, command timeout {:.3} s",
        config.joints.len(),
        config.port,
        config.baud_rate,
        config.rate,
        config.command_timeout.as_secs_f64()
    );
    serve(config)
}

/// Subscribes, publishes and cycles the driver until ROS shuts down.
fn serve(config: DriverConfig) -> Result<(), DynamixelNodeError> {
    let start = Instant::now();
    let (sender, inputs) = channel::<Input>();
    let mut subscribers = Vec::with_capacity(config.joints.len() + 1);
    for (index, joint) in config.joints.iter().enumerate() {
        let topic = format!("{}_velocity_controller/command", joint.name);
        let sender: Sender<Input> = sender.clone();
        let subscriber = rosrust::subscribe(&topic, 1, move |message: std_msgs::Float64| {
            let _ = sender.send(Input::Velocity {
                index,
                value: message.data,
                at: start.elapsed(),
            });
        })
        .map_err(|e| ros_error(&format!("subscribe {topic}"), e))?;
        subscribers.push(subscriber);
    }
    {
        let sender = sender.clone();
        let subscriber = rosrust::subscribe("~event_in", 10, move |message: std_msgs::String| {
            let _ = sender.send(Input::Event(message.data));
        })
        .map_err(|e| ros_error("subscribe ~event_in", e))?;
        subscribers.push(subscriber);
    }
    drop(sender);
    let joint_states = rosrust::publish::<sensor_msgs::JointState>("joint_states", 10)
        .map_err(|e| ros_error("publish joint_states", e))?;
    let mut status = rosrust::publish::<std_msgs::String>("~status", 100)
        .map_err(|e| ros_error("publish ~status", e))?;
    status.set_latching(true);
    let say = |severity: Severity, line: String| {
        log(severity, &line);
        let _ = status.send(std_msgs::String { data: line });
    };

    let period = crate::servo::saturating_duration(1.0 / config.rate);
    let mut refused = vec![false; config.joints.len()];
    let mut driver = Driver::new(config);
    let mut last_state: Option<DriverState> = None;
    let mut next = Instant::now();
    while rosrust::is_ok() {
        let now = start.elapsed();
        apply_inputs(&mut driver, &inputs, &mut refused, &say);
        let report = driver.cycle(now);
        publish_report(&report, &mut last_state, &say);
        let states = driver.joint_states();
        if states.stamp == Some(now) {
            let message = sensor_msgs::JointState {
                name: states.names.clone(),
                position: states.position.clone(),
                velocity: states.velocity.clone(),
                effort: states.effort.clone(),
                ..sensor_msgs::JointState::default()
            };
            let _ = joint_states.send(message);
        }
        next += period;
        let wake = Instant::now();
        if next > wake {
            std::thread::sleep(next - wake);
        } else {
            next = wake; // overran: do not try to catch up
        }
    }
    driver.stop_all();
    say(
        Severity::Info,
        "state: stopped (shutdown): velocity 0 sent to every servo".to_owned(),
    );
    // Let the publisher threads deliver the last status before the process exits.
    std::thread::sleep(Duration::from_millis(200));
    drop(subscribers);
    Ok(())
}

/// Hands every received command and event to the driver.
/// `refused[i]`: joint `i`'s last command was refused (reported once per run of
/// refused commands, not at the command rate).
fn apply_inputs(
    driver: &mut Driver,
    inputs: &Receiver<Input>,
    refused: &mut [bool],
    say: &impl Fn(Severity, String),
) {
    while let Ok(input) = inputs.try_recv() {
        match input {
            Input::Velocity { index, value, at } => {
                let result = driver.set_velocity_at(index, value, at);
                let was_refused = refused.get(index).copied().unwrap_or(false);
                if let Err(e) = &result {
                    if !was_refused {
                        say(
                            Severity::Warn,
                            format!("event: command refused, joint stopped: {e}"),
                        );
                    }
                }
                if let Some(flag) = refused.get_mut(index) {
                    *flag = result.is_err();
                }
            }
            Input::Event(event) => match event.as_str() {
                "e_reset" => {
                    if matches!(driver.state(), DriverState::Faulted(_)) {
                        driver.reset();
                        say(
                            Severity::Info,
                            "event: e_reset: setting the servos up again; commands cleared"
                                .to_owned(),
                        );
                    } else {
                        say(
                            Severity::Info,
                            format!("event: e_reset ignored: not faulted ({})", driver.state()),
                        );
                    }
                }
                other => say(
                    Severity::Warn,
                    format!("event: unknown event {other:?} on ~event_in (known: e_reset)"),
                ),
            },
        }
    }
}

/// Reports the cycle's events, and its state when it changed.
fn publish_report(
    report: &CycleReport,
    last_state: &mut Option<DriverState>,
    say: &impl Fn(Severity, String),
) {
    for event in &report.events {
        let (severity, line) = event_report(event);
        say(severity, line);
    }
    let changed = match (last_state.as_ref(), &report.state) {
        (None, _) => true,
        // Reopen attempts move `retry_at`; that is not a new state worth a line.
        (Some(DriverState::PortLost { .. }), DriverState::PortLost { .. }) => false,
        (Some(previous), state) => previous != state,
    };
    if changed {
        let (severity, line) = state_report(&report.state);
        say(severity, line);
        *last_state = Some(report.state.clone());
    }
}
