//! The node after a configuration error (a bad parameter, a robot model that does not
//! load or does not fit the parameters): the error is logged once (`/rosout` and
//! stderr), and the node stays registered without any command topic — it never
//! commands — publishing on `~diagnostics`, once a second, a status at level ERROR
//! whose message is the error (`phase: configuration_error`), and answering `e_start`
//! on `~event_in` with `e_failure` on `~event_out`. Exiting instead would make a launch
//! file's `respawn="true"` (there for the lost master, [`NodeError::MasterLost`])
//! restart the node into the same error every second, printing it every time.
//!
//! Once a second the node also reads its private parameters and `/robot_description`
//! again; when either has changed (`rosparam set`, a bringup that loads the robot
//! description after the node started) it configures itself anew. A URDF file named by
//! `~urdf_file` is not watched: after fixing the file, restart the node. A lost master
//! ends this state as it ends a running node (exit non-zero, so that `respawn` starts it
//! again once the master is back); SIGINT/SIGTERM ends it with
//! [`NodeError::ShutDownUnconfigured`] (exit code 2).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::{Duration, Instant};

use super::adapter::{MASTER_TIMEOUT, NodeError, StatusPublishers, now, ros_err};
use super::messages::configuration_error_diagnostics;
use crate::msgs::std_msgs;
use crate::ros::params::private_params_as_yaml;
use crate::servo::supervisor::EventOut;

/// How often the error status is published and the parameters are read again.
const POLL_PERIOD: Duration = Duration::from_secs(1);

/// `/robot_description` as text, if it is set.
fn robot_description() -> Option<String> {
    rosrust::param("robot_description")?.get().ok()
}

/// Holds the node in its configuration-error state for `error` (found with the private
/// parameters `private`) until the parameters or `/robot_description` change
/// (`Ok`: configure again), shutdown or the master is lost (`Err`).
///
/// # Errors
/// [`NodeError::ShutDownUnconfigured`] at shutdown, [`NodeError::MasterLost`] when the
/// master stopped answering, [`NodeError::Ros`] when `~event_in` cannot be subscribed.
pub(super) fn hold(
    error: &NodeError,
    private: &serde_norway::Value,
    status: &StatusPublishers,
    master_lost: &AtomicBool,
) -> Result<(), NodeError> {
    let text = error.to_string();
    let node_name = rosrust::name();
    rosrust::ros_err!(
        "{node_name}: {text} — not commanding until the parameters change or shutdown"
    );
    let description = robot_description();
    let (wake, woken) = mpsc::channel::<()>();
    let _event_in = rosrust::subscribe("~event_in", 10, move |msg: std_msgs::String| {
        if msg.data == "e_start" {
            let _ = wake.send(());
        }
    })
    .map_err(|e| ros_err("~event_in", e))?;
    let mut next_poll = Instant::now();
    loop {
        if !rosrust::is_ok() {
            return Err(NodeError::ShutDownUnconfigured);
        }
        if master_lost.load(Ordering::SeqCst) {
            let e = NodeError::MasterLost(MASTER_TIMEOUT.as_secs_f64());
            rosrust::ros_err!("{e}");
            return Err(e);
        }
        let wait = next_poll
            .saturating_duration_since(Instant::now())
            .min(Duration::from_millis(100));
        match woken.recv_timeout(wait) {
            Ok(()) => {
                let _ = status.event_out.send(std_msgs::String {
                    data: EventOut::Failure.as_str().into(),
                });
                rosrust::ros_warn!("e_start: e_failure (the configuration error above)");
            }
            Err(RecvTimeoutError::Timeout | RecvTimeoutError::Disconnected) => {}
        }
        if Instant::now() < next_poll {
            continue;
        }
        next_poll += POLL_PERIOD;
        let _ =
            status
                .diagnostics_out
                .send(configuration_error_diagnostics(&text, now(), &node_name));
        // A master that does not answer is the watchdog's business, not a change.
        if let Ok(current) = private_params_as_yaml() {
            if current != *private || robot_description() != description {
                rosrust::ros_info!("{node_name}: parameters changed: configuring again");
                return Ok(());
            }
        }
    }
}
