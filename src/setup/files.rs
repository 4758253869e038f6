//! The files `setup` writes: the robot config (`robot.yaml`: URDF, chain, base, named
//! configurations, head and camera, disabled collision pairs with their reasons) and
//! the controller parameters (`controller.yaml`: the node's private parameters,
//! only what differs from the built-in defaults, commented like `config/mbot.yaml`,
//! with what a user must review marked `REVIEW`).
//!
//! YAML is written as text rather than serialised so that every line can carry its
//! comment (serde's YAML writers drop comments); the text is read back by the loaders
//! it is for in the tests, so it cannot drift from them.

use std::fmt::Write as _;

use super::home::Home;
use super::inspect::RobotSummary;
use super::self_collision::SelfCollisionMatrix;
use crate::model::{BaseKind, DisableReason};

/// What `setup` was asked for and found.
#[derive(Debug, Clone)]
pub struct SetupFiles<'a> {
    /// The robot's name (`--name`, default the URDF's).
    pub name: &'a str,
    /// The URDF as the robot config refers to it (a path relative to the output
    /// folder, an absolute path, or a `package://` URI).
    pub urdf: &'a str,
    /// The robot, as inspected.
    pub summary: &'a RobotSummary,
    /// Whether the base kind was given (`--base`) rather than guessed.
    pub base_given: bool,
    /// The home configuration.
    pub home: &'a Home,
    /// The sampled self-collision matrix.
    pub matrix: &'a SelfCollisionMatrix,
    /// The command line that wrote the files (for their headers).
    pub command: &'a str,
}

impl SetupFiles<'_> {
    /// `robot.yaml`: the robot config ([`crate::model::RobotConfig`]).
    #[must_use]
    pub fn robot_yaml(&self) -> String {
        let s = self.summary;
        let mut out = String::new();
        let _ = writeln!(
            out,
            "# Robot config of {}, written by `{}`.\n\
             # Read by the node (~robot_config), the simulator and `experiment --robot`;\n\
             # `whole_body_servo check` validates it. Lines marked REVIEW are guesses.",
            self.name, self.command
        );
        let _ = writeln!(out, "robot: {}", yaml_str(self.name));
        let _ = writeln!(out, "urdf: {}", yaml_str(self.urdf));
        let _ = writeln!(
            out,
            "{}",
            commented(
                &format!("base_link: {}", yaml_str(&s.root)),
                "chain root: the frame goals are given in"
            )
        );
        let _ = writeln!(
            out,
            "{}",
            commented(
                &format!("tip_link: {}", yaml_str(&s.tip)),
                "chain tip: the end effector"
            )
        );
        let note = if self.base_given {
            "none | omnidirectional | differential"
        } else {
            "REVIEW: guessed from the URDF's wheels (none | omnidirectional | differential)"
        };
        let _ = writeln!(
            out,
            "{}",
            commented(&format!("base: {}", s.base.as_str()), note)
        );
        let _ = writeln!(out, "configurations:");
        let origin = if self.home.is_zero_pose {
            "every joint at 0 (clamped into its limits)"
        } else {
            "the zero pose is too close to the robot's own body,\n  # so a clear pose near it"
        };
        let _ = writeln!(
            out,
            "  # The start of the simulator and the experiments: {origin},\n  \
             # {:.1} cm from the robot's own body. REVIEW: add your own (a tucked arm, a\n  \
             # pregrasp) and name the one to start from in the launch file.",
            100.0 * self.home.clearance.min(9.99)
        );
        let _ = writeln!(out, "  home:");
        for (j, q) in s.joints.iter().zip(&self.home.q) {
            let _ = writeln!(out, "    {}: {}", yaml_str(&j.name), round(*q, 4));
        }
        if let Some(camera) = s.camera_frames.first() {
            let _ = writeln!(
                out,
                "# The head camera (the simulator's detector, `experiment`'s real-like rows) and\n\
                 # the joints that aim it. REVIEW: found by name (*optical_frame) and by the tree."
            );
            let _ = writeln!(out, "camera_frame: {}", yaml_str(camera));
            let _ = writeln!(out, "head_joints: [{}]", list(&s.head_joints));
        }
        let _ = writeln!(
            out,
            "# Self-collision pairs never checked, sampled as MoveIt Setup Assistant does\n\
             # ({} random configurations of every movable joint, seed {}): adjacent (joined by\n\
             # one joint), always (closer than {} m, the safety distance, in >= 95 % of the\n\
             # samples), default (in collision at home), never (never closer than {} m).\n\
             # min_distance (m) and close_share are what the samples showed. {} link pairs\n\
             # stay checked.",
            self.matrix.options.samples,
            self.matrix.options.seed,
            self.matrix.options.safety_distance,
            self.matrix.options.margin,
            self.matrix.checked()
        );
        if self.matrix.disabled.is_empty() {
            let _ = writeln!(out, "disabled_collision_pairs: []");
        } else {
            let _ = writeln!(out, "disabled_collision_pairs:");
        }
        for p in &self.matrix.disabled {
            let mut line = format!(
                "  - {{links: [{}, {}], reason: {}",
                yaml_str(&p.links[0]),
                yaml_str(&p.links[1]),
                p.reason.as_str()
            );
            if let Some(d) = p.min_distance {
                let _ = write!(line, ", min_distance: {}", yaml_f64(d));
            }
            if let Some(c) = p.close_share {
                let _ = write!(line, ", close_share: {c}");
            }
            line.push('}');
            let _ = writeln!(out, "{line}");
        }
        out
    }

    /// `controller.yaml`: the node's private parameters that differ from the built-in
    /// defaults ([`crate::control::ControlConfig`] and the node's settings).
    #[must_use]
    pub fn controller_yaml(&self) -> String {
        let s = self.summary;
        let mut out = String::new();
        let _ = writeln!(
            out,
            "# whole_body_servo parameters for {}, written by `{}`.\n\
             # Flat keys = the node's private ROS parameters (servo.launch loads this file);\n\
             # units SI: m, rad, s (a prismatic joint's values in m, m/s, m/s²). Only what\n\
             # differs from the built-in defaults is set: every other parameter and its\n\
             # default is in docs/parameters.md. `whole_body_servo check` validates the file.\n\
             # Lines marked REVIEW are values setup could not know: check each before\n\
             # running the robot.",
            self.name, self.command
        );
        let _ = writeln!(out, "\n# --- robot ---");
        let _ = writeln!(
            out,
            "{}",
            commented(
                &format!("base_frame: {}", yaml_str(&s.root)),
                "chain root; goals are expressed in this frame"
            )
        );
        let _ = writeln!(
            out,
            "{}",
            commented(
                &format!("ee_frame: {}", yaml_str(&s.tip)),
                "chain tip (end effector)"
            )
        );
        let _ = writeln!(out, "\n# --- loop ---");
        match s.base {
            BaseKind::None => {
                let _ = writeln!(
                    out,
                    "mode: arm                     # a fixed base: the arm alone moves"
                );
            }
            kind => {
                let _ = writeln!(
                    out,
                    "{}",
                    commented(
                        "mode: arm_base",
                        "arm and base together (arm: the base stays still)"
                    )
                );
                let _ = writeln!(
                    out,
                    "{}",
                    commented(
                        &format!("base_kind: {}", kind.as_str()),
                        if self.base_given {
                            "as the robot config's base"
                        } else {
                            "REVIEW: how the base drives (omnidirectional | differential)"
                        }
                    )
                );
                let _ = writeln!(
                    out,
                    "# REVIEW: the base's limits, cautious values (the built-in defaults are MBot's\n\
                     # base controller's, 1.1 m/s and 2 rad/s): x, y (m/s, m/s²), yaw (rad/s,\n\
                     # rad/s²); y is unused on a differential base.\n\
                     base_velocity_min: [-0.5, -0.5, -1.0]\n\
                     base_velocity_max: [0.5, 0.5, 1.0]\n\
                     base_acceleration_limits: [1.0, 1.0, 1.0]"
                );
            }
        }
        let _ = writeln!(out, "\n# --- joints ---");
        let _ = writeln!(
            out,
            "# Velocity bounds come from the URDF's <limit velocity>; acceleration limits\n\
             # default to twice them per second (full speed in 0.5 s). REVIEW: set\n\
             # joint_limits_file to your MoveIt joint_limits.yaml, or give values by name\n\
             # (units by joint type), e.g. joint_acceleration_limits: {{{}: {}}}",
            s.joints.last().map_or("joint", |j| j.name.as_str()),
            s.joints
                .last()
                .and_then(|j| j.velocity)
                .map_or("2.0".to_owned(), |v| round(2.0 * v, 3))
        );
        let _ = writeln!(out, "\n# --- commands ---");
        let _ = writeln!(
            out,
            "# REVIEW: how your arm is driven. per_joint: Float64 on <joint>_velocity_controller/command;\n\
             # group: Float64MultiArray velocities; trajectory: trajectory_msgs/JointTrajectory\n\
             # (a JointTrajectoryController); position_group: Float64MultiArray positions.\n\
             joint_command: trajectory\n\
             {}",
            commented("joint_trajectory_topic: arm_controller/command", "REVIEW")
        );
        let _ = writeln!(out, "\n# --- goal ---");
        let _ = writeln!(
            out,
            "{}",
            commented(
                "goal_frame: ar_marker_0",
                "REVIEW: the tf frame perception publishes the target as"
            )
        );
        if !s.head_joints.is_empty() {
            if let Some(camera) = s.camera_frames.first() {
                let _ = writeln!(out, "\n# --- active gaze (off by default) ---");
                let _ = writeln!(out, "head_joints: [{}]", list(&s.head_joints));
                let _ = writeln!(out, "gaze_camera_frame: {}", yaml_str(camera));
            }
        }
        out
    }

    /// The lines `setup` prints after the summary: what it wrote and what to review.
    #[must_use]
    pub fn report(&self) -> String {
        let m = self.matrix;
        format!(
            "home: {} ({:.1} cm clear)\nself-collision matrix: {} samples, {} pairs disabled \
             (adjacent {}, always {}, default {}, never {}), {} checked",
            if self.home.is_zero_pose {
                "the zero pose"
            } else {
                "a clear pose near zero"
            },
            100.0 * self.home.clearance.min(9.99),
            m.options.samples,
            m.disabled.len(),
            m.count(DisableReason::Adjacent),
            m.count(DisableReason::Always),
            m.count(DisableReason::Default),
            m.count(DisableReason::Never),
            m.checked(),
        )
    }
}

/// `line` with `# comment` aligned at column 40.
fn commented(line: &str, comment: &str) -> String {
    format!("{line:<39} # {comment}")
}

fn list(items: &[String]) -> String {
    items
        .iter()
        .map(|s| yaml_str(s))
        .collect::<Vec<_>>()
        .join(", ")
}

/// `v` rounded to `digits` decimals, written without a trailing `.0` loss.
fn round(v: f64, digits: i32) -> String {
    let k = 10_f64.powi(digits);
    let r = (v * k).round() / k;
    if r == 0.0 {
        "0.0".into()
    } else {
        format!("{r}")
    }
}

fn yaml_f64(v: f64) -> String {
    if v == f64::INFINITY {
        ".inf".into()
    } else if v == f64::NEG_INFINITY {
        "-.inf".into()
    } else {
        format!("{v}")
    }
}

/// A YAML scalar for a name: plain when safe, else double-quoted.
fn yaml_str(s: &str) -> String {
    let plain = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "_-./+".contains(c))
        && !s.starts_with(['-', '.'])
        && !matches!(
            s.to_ascii_lowercase().as_str(),
            "true" | "false" | "yes" | "no" | "on" | "off" | "null" | "~"
        )
        && s.parse::<f64>().is_err();
    if plain {
        s.to_owned()
    } else {
        format!("{s:?}")
    }
}
