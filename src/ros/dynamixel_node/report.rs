//! What the node says about driver events and states: a severity for the ROS log and
//! one line of text for `~status` (ROS-free, so the wording is tested without a master).

use crate::dynamixel::{DriverEvent, DriverState};

/// ROS log level of a report.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Severity {
    /// `ros_info!`.
    Info,
    /// `ros_warn!`.
    Warn,
    /// `ros_err!`.
    Error,
}

/// Severity and `~status` line of a driver event. Lines start with `event: ` and name
/// the joint, and the servo id for bus problems.
#[must_use]
pub fn event_report(event: &DriverEvent) -> (Severity, String) {
    let (severity, text) = match event {
        DriverEvent::CommandTimedOut { joint } => (
            Severity::Warn,
            format!("joint {joint}: velocity command timed out, stopped"),
        ),
        DriverEvent::LimitStop {
            joint,
            position,
            limit,
        } => (
            Severity::Warn,
            format!(
                "joint {joint}: at position {position:.4} rad, limit {limit:.4} rad: stopped in that direction"
            ),
        ),
        DriverEvent::Retried { joint, id, error } => (
            Severity::Warn,
            format!("joint {joint} (servo {id}): retrying after: {error}"),
        ),
        DriverEvent::PortLost { error } => (Severity::Error, format!("serial port lost: {error}")),
        DriverEvent::ReopenFailed { error, retry_in } => (
            Severity::Warn,
            format!(
                "reopening the serial port failed: {error}; next attempt in {:.2} s",
                retry_in.as_secs_f64()
            ),
        ),
        DriverEvent::Connected => (
            Severity::Info,
            "port open, all servos set up for velocity control".to_owned(),
        ),
        DriverEvent::Faulted(fault) => (
            Severity::Error,
            format!("fault, all servos commanded 0: {fault}"),
        ),
    };
    (severity, format!("event: {text}"))
}

/// Severity and `~status` line of a driver state (sent when the state changes). Lines
/// start with `state: `; a faulted state says how to leave it.
#[must_use]
pub fn state_report(state: &DriverState) -> (Severity, String) {
    let severity = match state {
        DriverState::Connecting | DriverState::Running => Severity::Info,
        DriverState::PortLost { .. } => Severity::Warn,
        DriverState::Faulted(_) => Severity::Error,
    };
    let hint = if matches!(state, DriverState::Faulted(_)) {
        " (send e_reset on ~event_in to set the servos up again)"
    } else {
        ""
    };
    (severity, format!("state: {state}{hint}"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamixel::{Fault, HardwareFaults};
    use std::time::Duration;

    fn overload() -> Fault {
        Fault::Hardware {
            joint: "left_arm_joint3".into(),
            id: 4,
            faults: HardwareFaults(HardwareFaults::OVERLOAD),
            attempts: 3,
        }
    }

    #[test]
    fn faults_name_joint_and_servo_id() {
        let (severity, line) = event_report(&DriverEvent::Faulted(overload()));
        assert_eq!(severity, Severity::Error);
        assert_eq!(
            line,
            "event: fault, all servos commanded 0: joint left_arm_joint3 (servo 4): \
             hardware error: overload (after 3 attempts)"
        );
        let (severity, line) = state_report(&DriverState::Faulted(overload()));
        assert_eq!(severity, Severity::Error);
        assert!(
            line.starts_with("state: faulted: joint left_arm_joint3 (servo 4)"),
            "{line}"
        );
        assert!(line.ends_with("(send e_reset on ~event_in to set the servos up again)"));
        let (_, line) = event_report(&DriverEvent::Retried {
            joint: "left_arm_joint1".into(),
            id: 2,
            error: "no reply".into(),
        });
        assert_eq!(
            line,
            "event: joint left_arm_joint1 (servo 2): retrying after: no reply"
        );
    }

    #[test]
    fn other_events_and_states() {
        let cases = [
            (
                DriverEvent::CommandTimedOut { joint: "j".into() },
                Severity::Warn,
                "event: joint j: velocity command timed out, stopped",
            ),
            (
                DriverEvent::LimitStop {
                    joint: "j".into(),
                    position: 1.5,
                    limit: 1.4615,
                },
                Severity::Warn,
                "event: joint j: at position 1.5000 rad, limit 1.4615 rad: stopped in that direction",
            ),
            (
                DriverEvent::PortLost {
                    error: "gone".into(),
                },
                Severity::Error,
                "event: serial port lost: gone",
            ),
            (
                DriverEvent::ReopenFailed {
                    error: "gone".into(),
                    retry_in: Duration::from_millis(400),
                },
                Severity::Warn,
                "event: reopening the serial port failed: gone; next attempt in 0.40 s",
            ),
            (
                DriverEvent::Connected,
                Severity::Info,
                "event: port open, all servos set up for velocity control",
            ),
        ];
        for (event, severity, line) in cases {
            assert_eq!(event_report(&event), (severity, line.to_owned()));
        }
        assert_eq!(
            state_report(&DriverState::Running),
            (Severity::Info, "state: running".to_owned())
        );
        assert_eq!(state_report(&DriverState::Connecting).0, Severity::Info);
        let (severity, line) = state_report(&DriverState::PortLost {
            error: "gone".into(),
            retry_at: Duration::from_secs(1),
        });
        assert_eq!(severity, Severity::Warn);
        assert!(line.starts_with("state: port lost (gone)"), "{line}");
    }
}
