//! [`JogInput`]: MoveIt Servo's teleoperation input (`~delta_twist_cmds`,
//! `geometry_msgs/TwistStamped` in `speed_units`), done whole-body: the end effector's
//! commanded twist, expressed in any tf frame, turned into a twist in the base frame
//! for [`crate::control::Controller::tick_twist`] — limits, collision dampers,
//! acceleration limits and the L1 weights apply as to a goal, so the base joins in
//! only when the arm needs it.
//!
//! Middleware-free: the adapter hands over the message's frame, twist and receipt time.

use std::time::Duration;

use nalgebra::{UnitQuaternion, Vector3};

use crate::servo::Stamp;
use crate::servo::tf::TfBuffer;

/// One twist command as received.
#[derive(Debug, Clone, PartialEq)]
pub struct JogCommand {
    /// The frame the twist is expressed in (empty: the base frame).
    pub frame: String,
    /// `[vx, vy, vz, wx, wy, wz]` of the end effector (m/s, rad/s) in `frame`.
    pub twist: [f64; 6],
    /// When it was received (ROS clock).
    pub received: Stamp,
}

/// The jog settings (`~jog_*` parameters).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JogSettings {
    /// `~jog_enabled`.
    pub enabled: bool,
    /// `~jog_timeout` (s): a command older than this no longer drives the robot (it
    /// brakes to rest within its acceleration limits).
    pub timeout: f64,
    /// `~jog_max_linear_speed` (m/s).
    pub max_linear_speed: f64,
    /// `~jog_max_angular_speed` (rad/s).
    pub max_angular_speed: f64,
}

impl Default for JogSettings {
    fn default() -> Self {
        Self {
            enabled: true,
            timeout: 0.2,
            max_linear_speed: 0.3,
            max_angular_speed: 0.8,
        }
    }
}

/// A twist ready for the controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResolvedJog {
    /// `[v; ω]` in the base frame (m/s, rad/s), after scaling.
    pub twist: [f64; 6],
    /// Whether the command was faster than the jog limits and scaled down (direction
    /// kept).
    pub scaled: bool,
}

/// The latest twist command and the count of rejected ones.
#[derive(Debug, Clone, Default)]
pub struct JogInput {
    latest: Option<JogCommand>,
    /// Commands rejected since start (NaN or infinite values).
    pub rejected: u64,
    /// Why the last one was rejected.
    pub last_rejection: String,
}

impl JogInput {
    /// Takes a received command; a non-finite one is rejected, counted and never used
    /// (`Err` says why).
    ///
    /// # Errors
    /// The rejection's reason.
    pub fn receive(&mut self, command: JogCommand) -> Result<(), String> {
        if let Some(k) = command.twist.iter().position(|v| !v.is_finite()) {
            let names = [
                "linear.x",
                "linear.y",
                "linear.z",
                "angular.x",
                "angular.y",
                "angular.z",
            ];
            let reason = format!(
                "delta_twist_cmds: {} is {}: the twist is ignored",
                names[k], command.twist[k]
            );
            self.rejected += 1;
            self.last_rejection.clone_from(&reason);
            return Err(reason);
        }
        self.latest = Some(command);
        Ok(())
    }

    /// Forgets the current command (`e_stop`, a goal run starting, time going back):
    /// jogging resumes only with a new one.
    pub fn clear(&mut self) {
        self.latest = None;
    }

    /// The command if it is fresh at `now` (received at most `timeout` before).
    #[must_use]
    pub fn fresh(&self, now: Stamp, timeout: Duration) -> Option<&JogCommand> {
        self.latest.as_ref().filter(|c| {
            now.checked_since(c.received)
                .is_none_or(|age| age <= timeout)
        })
    }
}

/// Why a twist could not be expressed in the base frame.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("delta_twist_cmds in frame '{frame}': {reason}")]
pub struct JogFrameError {
    /// The twist's frame.
    pub frame: String,
    /// The tf error.
    pub reason: String,
}

/// Expresses `command`'s twist in `base_frame` (rotating both vectors by
/// `base_R_frame`; `ee_frame` and its rotation `base_R_ee` from forward kinematics are
/// used for the end-effector frame, whether or not tf has it) and scales it down to the
/// jog limits, keeping its direction.
///
/// # Errors
/// [`JogFrameError`] when tf cannot relate the frame to the base frame.
pub fn resolve(
    command: &JogCommand,
    settings: &JogSettings,
    base_frame: &str,
    ee: (&str, &UnitQuaternion<f64>),
    tf: &TfBuffer,
) -> Result<ResolvedJog, JogFrameError> {
    let frame = command.frame.trim().trim_start_matches('/');
    let rotation = if frame.is_empty() || frame == base_frame.trim_start_matches('/') {
        UnitQuaternion::identity()
    } else if frame == ee.0.trim_start_matches('/') {
        *ee.1
    } else {
        tf.lookup(base_frame, frame, Stamp::ZERO)
            .map_err(|e| JogFrameError {
                frame: frame.to_owned(),
                reason: e.to_string(),
            })?
            .rotation
    };
    let t = &command.twist;
    let v = rotation * Vector3::new(t[0], t[1], t[2]);
    let w = rotation * Vector3::new(t[3], t[4], t[5]);
    let factor = [
        (v.norm(), settings.max_linear_speed),
        (w.norm(), settings.max_angular_speed),
    ]
    .iter()
    .map(|(speed, max)| if *speed > *max { max / speed } else { 1.0 })
    .fold(1.0_f64, f64::min);
    Ok(ResolvedJog {
        twist: [
            v.x * factor,
            v.y * factor,
            v.z * factor,
            w.x * factor,
            w.y * factor,
            w.z * factor,
        ],
        scaled: factor < 1.0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Isometry3, Translation3};

    fn command(frame: &str, twist: [f64; 6]) -> JogCommand {
        JogCommand {
            frame: frame.into(),
            twist,
            received: Stamp::from_sec_nsec(10, 0),
        }
    }

    #[test]
    fn twists_are_rotated_into_the_base_frame_and_scaled_keeping_direction() {
        let mut tf = TfBuffer::default();
        let yaw = UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        tf.insert_static(
            "base_link",
            "odom_like",
            &Isometry3::from_parts(Translation3::new(1.0, 2.0, 0.0), yaw),
        )
        .unwrap();
        let s = JogSettings::default();
        let ee = ("tool", &UnitQuaternion::identity());
        let r = resolve(
            &command("odom_like", [0.1, 0.0, 0.0, 0.0, 0.0, 0.0]),
            &s,
            "base_link",
            ee,
            &tf,
        )
        .unwrap();
        assert!((r.twist[1] - 0.1).abs() < 1e-12 && r.twist[0].abs() < 1e-12);
        assert!(!r.scaled);
        let r = resolve(
            &command("", [0.6, 0.0, 0.0, 0.0, 0.0, 0.4]),
            &s,
            "base_link",
            ee,
            &tf,
        )
        .unwrap();
        assert!(r.scaled);
        assert!((r.twist[0] - 0.3).abs() < 1e-12 && (r.twist[5] - 0.2).abs() < 1e-12);
        let e = resolve(&command("nowhere", [0.1; 6]), &s, "base_link", ee, &tf).unwrap_err();
        assert_eq!(e.frame, "nowhere");
    }

    #[test]
    fn non_finite_twists_are_rejected_and_old_ones_expire() {
        let mut input = JogInput::default();
        let err = input
            .receive(command("", [0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0]))
            .unwrap_err();
        assert!(err.contains("linear.y"), "{err}");
        assert_eq!(input.rejected, 1);
        input
            .receive(command("", [0.1, 0.0, 0.0, 0.0, 0.0, 0.0]))
            .unwrap();
        let timeout = Duration::from_millis(200);
        assert!(
            input
                .fresh(Stamp::from_sec_nsec(10, 100_000_000), timeout)
                .is_some()
        );
        assert!(
            input
                .fresh(Stamp::from_sec_nsec(10, 300_000_000), timeout)
                .is_none()
        );
        input.clear();
        assert!(input.fresh(Stamp::from_sec_nsec(10, 0), timeout).is_none());
    }
}
