//! ROS messages built from a [`TickReport`]: commands (`geometry_msgs/Twist`,
//! `std_msgs/Float64`, `std_msgs/Float64MultiArray`, `trajectory_msgs/JointTrajectory`),
//! `~diagnostics` (`diagnostic_msgs/DiagnosticArray`) and `~markers`
//! (`visualization_msgs/MarkerArray`).
//!
//! ## Diagnostics
//! One `DiagnosticStatus` named `whole_body_servo`, `hardware_id` = the node name,
//! level OK while moving or idle, WARN for a zero command, ERROR after `e_failure`;
//! `message` = phase (and the reason). Key/values (numbers printed with Rust's shortest
//! round-trip formatting, so they parse back to the same `f64`; stamps as
//! `sec.nanosec`; absent inputs as empty strings):
//!
//! | key | value |
//! |---|---|
//! | `phase` | idle / running / succeeded / failed / stopped |
//! | `command` | nothing / zero / move |
//! | `event` | e_success / e_failure / e_stopped or empty |
//! | `reason` | why zero / why the run ended |
//! | `stamp` | the tick's time |
//! | `joint_states_stamp` | oldest `/joint_states` stamp of the chain's joints |
//! | `joint_states_stamp_newest` | newest of them |
//! | `q` | joint positions used, chain order, comma-separated (rad) |
//! | `goal_stamp` | tf stamp of the goal used (marker path's latest common time) |
//! | `goal_source` | tf / topic / held |
//! | `goal` | goal in the base frame: x,y,z,qx,qy,qz,qw |
//! | `goal_spread` | the goal filter's spread per axis of its anchor frame (m): x,y,z; zeros with `goal_filter: latest` |
//! | `end_effector` | end effector used, same layout |
//! | `ee_marker_stamp` | end-effector marker detection in use |
//! | `ee_marker_spread` | the filtered marker correction's spread: RMS distance (m), angle (rad) |
//! | `solver_status` | the controller's `TickStatus` (`solved`, …) |
//! | `position_error` / `orientation_error` | m / rad |
//! | `pose_error` | 6 values `[m; rad]`, base frame |
//! | `joint_velocities` / `base_velocity` | the command published (rad/s; m/s, rad/s) |
//! | `tick_time` / `solve_time` | controller tick / Clarabel solve (s) |
//! | `iterations` | Clarabel iterations |
//! | `input_status` | the supervisor branch the inputs took: not_used / joints_unavailable / goal_waiting / goal_lost / kinematics_failed / used |
//! | `position_command` | position outputs: nothing / point / stop |
//! | `joint_positions` | the positions published (point, or `position_group`'s hold), chain order (rad or m) |
//! | `q_measured` | position outputs: the measured positions when `q` holds the commanded ones the controller ran on |
//! | `position_lag` / `position_reseeds` | largest commanded − measured (rad or m) / re-seeds since start |
//! | `input_reason` | why the inputs were not usable (before the supervisor's wording) |
//! | `end_effector_source` | fk (forward kinematics on `q`) / marker, when `end_effector` is set |
//! | `events_in` | the `~event_in` texts handled since the previous tick and when: JSON `[["e_start","sec.nanosec"],…]` |
//! | `passive_q` | the passive joints' positions the collision bodies were placed at (rad or m, the controller's passive-joint order) |
//! | `passive_joints_unknown` | passive joints with no position on `joint_states` yet (at their default) |
//! | `collision_bodies` | the collision bodies by kind: `box n, cylinder n, sphere n, mesh hull n, decomposition part n` |
//!
//! With `stamp`, `input_status`, `q`, `goal`, `end_effector(_source)`, `events_in` and
//! `passive_q`,
//! a bag of the diagnostics replays the node's ticks exactly (`bag::replay`).

use nalgebra::Isometry3;

use crate::msgs::{diagnostic_msgs, geometry_msgs, std_msgs, trajectory_msgs, visualization_msgs};
use crate::servo::Stamp;
use crate::servo::node_core::TickReport;
use crate::servo::position_output::PositionCommand;
use crate::servo::supervisor::{CommandKind, EventOut};

/// The base twist as `geometry_msgs/Twist` (base frame, REP 103).
#[must_use]
pub fn twist(base_velocity: [f64; 3]) -> geometry_msgs::Twist {
    geometry_msgs::Twist {
        linear: geometry_msgs::Vector3 {
            x: base_velocity[0],
            y: base_velocity[1],
            z: 0.0,
        },
        angular: geometry_msgs::Vector3 {
            x: 0.0,
            y: 0.0,
            z: base_velocity[2],
        },
    }
}

/// The joint velocities (chain order) as one `std_msgs/Float64MultiArray`.
#[must_use]
pub fn group_command(joint_velocities: &[f64]) -> std_msgs::Float64MultiArray {
    let n = u32::try_from(joint_velocities.len()).unwrap_or(u32::MAX);
    std_msgs::Float64MultiArray {
        layout: std_msgs::MultiArrayLayout {
            dim: vec![std_msgs::MultiArrayDimension {
                label: "joints".into(),
                size: n,
                stride: n,
            }],
            data_offset: 0,
        },
        data: joint_velocities.to_vec(),
    }
}

/// `trajectory_msgs/JointTrajectory` as the node publishes it, with a zero
/// `header.stamp` ("start when received", as MoveIt Servo sends it): rosrust's
/// `Publisher::send` stamps every message whose header stamp is zero with the current
/// time, so the message travels in this wrapper, which has the same type name, MD5 sum,
/// definition and wire format and no header for rosrust to fill.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StartWhenReceived(pub trajectory_msgs::JointTrajectory);

impl rosrust::RosMsg for StartWhenReceived {
    fn encode<W: std::io::Write>(&self, w: W) -> std::io::Result<()> {
        self.0.encode(w)
    }

    fn decode<R: std::io::Read>(r: R) -> std::io::Result<Self> {
        trajectory_msgs::JointTrajectory::decode(r).map(Self)
    }
}

impl rosrust::Message for StartWhenReceived {
    fn msg_definition() -> String {
        trajectory_msgs::JointTrajectory::msg_definition()
    }

    fn md5sum() -> String {
        trajectory_msgs::JointTrajectory::md5sum()
    }

    fn msg_type() -> String {
        trajectory_msgs::JointTrajectory::msg_type()
    }
}

/// The `trajectory` output's message for a tick's position command (`None` for
/// `Nothing`): the chain's joints (`joint_names`, chain order) and one point with the
/// commanded positions, the velocities and `time_from_start` (s) for `Point`; no point
/// for `Stop` (a `JointTrajectoryController` stops and holds its current position).
/// Header stamp zero: start when received.
#[must_use]
pub fn joint_trajectory(
    command: PositionCommand,
    joint_names: &[String],
    positions: &[f64],
    velocities: &[f64],
    time_from_start: f64,
) -> Option<StartWhenReceived> {
    let points = match command {
        PositionCommand::Nothing => return None,
        PositionCommand::Stop => Vec::new(),
        PositionCommand::Point => vec![trajectory_msgs::JointTrajectoryPoint {
            positions: positions.to_vec(),
            velocities: velocities.to_vec(),
            time_from_start: rosrust::Duration::from_nanos(
                crate::servo::saturating_duration(time_from_start)
                    .as_nanos()
                    .try_into()
                    .unwrap_or(i64::MAX),
            ),
            ..Default::default()
        }],
    };
    Some(StartWhenReceived(trajectory_msgs::JointTrajectory {
        header: std_msgs::Header::default(),
        joint_names: joint_names.to_vec(),
        points,
    }))
}

fn list(values: &[f64]) -> String {
    values
        .iter()
        .map(f64::to_string)
        .collect::<Vec<_>>()
        .join(",")
}

fn pose_text(pose: &Isometry3<f64>) -> String {
    let t = pose.translation.vector;
    let q = pose.rotation.coords;
    list(&[t.x, t.y, t.z, q.x, q.y, q.z, q.w])
}

/// `[["text","sec.nanosec"],…]` (JSON, so any event text survives).
fn events_text(events: &[(String, Stamp)]) -> String {
    let list: Vec<[String; 2]> = events
        .iter()
        .map(|(text, stamp)| [text.clone(), stamp.to_string()])
        .collect();
    serde_json::to_string(&list).unwrap_or_default()
}

/// The obstacles as JSON, `[[name, shape, [sizes], [x, y, z], [r00, r01, …, r22]], …]`
/// (base frame, m; the rotation row-major), exact for replay; empty when there are none.
pub fn obstacles_text(obstacles: &[crate::model::Obstacle]) -> String {
    if obstacles.is_empty() {
        return String::new();
    }
    let rows: Vec<serde_json::Value> = obstacles
        .iter()
        .map(|o| {
            let sizes: Vec<f64> = match *o.shape() {
                crate::model::CollisionShape::Box { size } => size.to_vec(),
                crate::model::CollisionShape::Cylinder { radius, length } => vec![radius, length],
                crate::model::CollisionShape::Sphere { radius } => vec![radius],
                // `Obstacle::new` refuses meshes: no sizes to write.
                crate::model::CollisionShape::Plane
                | crate::model::CollisionShape::ConvexMesh(_)
                | crate::model::CollisionShape::ExactMesh(_) => Vec::new(),
            };
            let p = o.pose();
            let r = p.rotation.matrix();
            let rotation: Vec<f64> = (0..3)
                .flat_map(|i| (0..3).map(move |j| r[(i, j)]))
                .collect();
            serde_json::json!([
                o.name(),
                o.shape().kind().as_str(),
                sizes,
                p.translation.vector.as_slice(),
                rotation
            ])
        })
        .collect();
    serde_json::Value::Array(rows).to_string()
}

fn stamp_text(stamp: Option<Stamp>) -> String {
    stamp.map(|s| s.to_string()).unwrap_or_default()
}

/// `~diagnostics` for one tick (see the module docs for the keys).
#[must_use]
pub fn diagnostics(report: &TickReport, node_name: &str) -> diagnostic_msgs::DiagnosticArray {
    let kv = |key: &str, value: String| diagnostic_msgs::KeyValue {
        key: key.into(),
        value,
    };
    let command = match report.command {
        CommandKind::Nothing => "nothing",
        CommandKind::Zero => "zero",
        CommandKind::Move => "move",
    };
    let mut values = vec![
        kv("phase", report.phase.as_str().into()),
        kv("command", command.into()),
        kv(
            "event",
            report
                .event
                .map(|e| e.as_str().to_owned())
                .unwrap_or_default(),
        ),
        kv("reason", report.reason.clone()),
        kv("stamp", report.now.to_string()),
        kv(
            "joint_states_stamp",
            stamp_text(report.joint_stamps.map(|s| s.0)),
        ),
        kv(
            "joint_states_stamp_newest",
            stamp_text(report.joint_stamps.map(|s| s.1)),
        ),
        kv("q", report.q.as_deref().map(list).unwrap_or_default()),
        kv("goal_stamp", stamp_text(report.goal.map(|g| g.stamp))),
        kv(
            "goal_source",
            report
                .goal
                .map(|g| g.source.as_str().to_owned())
                .unwrap_or_default(),
        ),
        kv(
            "goal",
            report
                .goal
                .map(|g| pose_text(&g.base_t_goal))
                .unwrap_or_default(),
        ),
        kv(
            "goal_spread",
            report.goal.map(|g| list(&g.spread)).unwrap_or_default(),
        ),
        kv(
            "end_effector",
            report
                .end_effector
                .as_ref()
                .map(pose_text)
                .unwrap_or_default(),
        ),
        kv("ee_marker_stamp", stamp_text(report.ee_marker_stamp)),
        kv(
            "ee_marker_spread",
            report
                .ee_marker_spread
                .map(|s| list(&s))
                .unwrap_or_default(),
        ),
        kv("joint_velocities", list(&report.joint_velocities)),
        kv("base_velocity", list(&report.base_velocity)),
        kv("input_status", report.input_status.as_str().into()),
        kv("position_command", report.position_command.as_str().into()),
        kv("joint_positions", list(&report.joint_positions)),
        kv("q_measured", list(&report.q_measured)),
        kv("position_lag", report.position_lag.to_string()),
        kv("position_reseeds", report.position_reseeds.to_string()),
        kv("input_reason", report.input_reason.clone()),
        kv(
            "end_effector_source",
            match (&report.end_effector, report.end_effector_from_marker) {
                (None, _) => String::new(),
                (Some(_), false) => "fk".into(),
                (Some(_), true) => "marker".into(),
            },
        ),
        kv("events_in", events_text(&report.events_in)),
        kv("obstacles", obstacles_text(&report.obstacles)),
        kv("obstacles_rejected", report.obstacles_rejected.to_string()),
        kv("obstacles_last_error", report.obstacles_last_error.clone()),
        kv(
            "rejected_joint_states",
            report.rejected.joint_states.to_string(),
        ),
        kv("rejected_tf", report.rejected.tf.to_string()),
        kv("last_rejected_input", report.rejected.last.clone()),
        kv("time_jumps", report.time_jumps.to_string()),
        kv("last_time_jump", report.last_time_jump.to_string()),
        kv(
            "jog_twist",
            report
                .jog_twist
                .as_ref()
                .map(|t| list(t))
                .unwrap_or_default(),
        ),
        kv("jog_scaled", report.jog_scaled.to_string()),
        kv("jog_rejected", report.jog_rejected.to_string()),
        kv("jog_limited_by", report.jog_limited_by.clone()),
        kv("head_command", list(&report.head_command)),
        kv("passive_q", list(&report.passive_q)),
        kv(
            "passive_joints_unknown",
            report.passive_joints_unknown.to_string(),
        ),
        kv(
            "collision_bodies",
            report
                .collision_bodies
                .map(|c| c.to_string())
                .unwrap_or_default(),
        ),
    ];
    if let Some(out) = &report.controller {
        values.extend([
            kv("solver_status", out.status.as_str().into()),
            kv("position_error", out.position_error_norm.to_string()),
            kv("orientation_error", out.orientation_error_norm.to_string()),
            kv("pose_error", list(&out.pose_error)),
            kv("rest_position_error", out.rest_position_error.to_string()),
            kv(
                "rest_orientation_error",
                out.rest_orientation_error.to_string(),
            ),
            kv("tick_time", out.tick_time.as_secs_f64().to_string()),
            kv("solve_time", out.solve_time.as_secs_f64().to_string()),
            kv("iterations", out.iterations.to_string()),
            kv("sigma_min", out.sigma_min.to_string()),
            kv("manipulability", out.manipulability.to_string()),
            kv("damping", out.damping.to_string()),
            kv(
                "acceleration_conflict",
                out.acceleration_conflict.to_string(),
            ),
            kv(
                "acceleration_relaxation",
                out.acceleration_relaxation.to_string(),
            ),
            kv("collision_rows", out.collision_rows.to_string()),
            kv(
                "collision_rows_dropped",
                out.collision_rows_dropped.to_string(),
            ),
            kv(
                "collision_rows_yielded",
                out.collision_rows_yielded.to_string(),
            ),
            kv("closest_distance", out.closest_distance.to_string()),
            kv("closest_pair", report.closest_pair.clone()),
        ]);
    }
    let level = match (report.event, report.command) {
        (Some(EventOut::Failure), _) => 2,
        (_, CommandKind::Zero) if report.event.is_none() => 1,
        _ => 0,
    };
    let message = if report.reason.is_empty() {
        report.phase.as_str().to_owned()
    } else {
        format!("{}: {}", report.phase.as_str(), report.reason)
    };
    diagnostic_msgs::DiagnosticArray {
        header: std_msgs::Header {
            stamp: report.now.to_ros(),
            ..Default::default()
        },
        status: vec![diagnostic_msgs::DiagnosticStatus {
            level,
            name: "whole_body_servo".into(),
            message,
            hardware_id: node_name.into(),
            values,
        }],
    }
}

/// `~diagnostics` of a node in its configuration-error state (see
/// [`super::failed_state`]): one `whole_body_servo` status at level ERROR whose
/// message is the error, with `phase: configuration_error`, `command: nothing`,
/// `reason` (the error) and `stamp`.
#[must_use]
pub fn configuration_error_diagnostics(
    error: &str,
    now: Stamp,
    node_name: &str,
) -> diagnostic_msgs::DiagnosticArray {
    let kv = |key: &str, value: String| diagnostic_msgs::KeyValue {
        key: key.into(),
        value,
    };
    diagnostic_msgs::DiagnosticArray {
        header: std_msgs::Header {
            stamp: now.to_ros(),
            ..Default::default()
        },
        status: vec![diagnostic_msgs::DiagnosticStatus {
            level: 2,
            name: "whole_body_servo".into(),
            message: format!("configuration error: {error}"),
            hardware_id: node_name.into(),
            values: vec![
                kv("phase", "configuration_error".into()),
                kv("command", "nothing".into()),
                kv("reason", error.to_owned()),
                kv("stamp", now.to_string()),
            ],
        }],
    }
}

fn point(v: &nalgebra::Vector3<f64>) -> geometry_msgs::Point {
    geometry_msgs::Point {
        x: v.x,
        y: v.y,
        z: v.z,
    }
}

fn pose_msg(pose: &Isometry3<f64>) -> geometry_msgs::Pose {
    let q = pose.rotation.coords;
    geometry_msgs::Pose {
        position: point(&pose.translation.vector),
        orientation: geometry_msgs::Quaternion {
            x: q.x,
            y: q.y,
            z: q.z,
            w: q.w,
        },
    }
}

/// `~markers`: the goal (green arrow along the approach axis −z, and a sphere), the
/// end effector (blue), and the position error (red line), in the base frame. Markers
/// not available this tick are deleted.
#[must_use]
pub fn markers(report: &TickReport, base_frame: &str) -> visualization_msgs::MarkerArray {
    let marker = |id: i32, kind: u8, rgb: [f32; 3]| visualization_msgs::Marker {
        header: std_msgs::Header {
            stamp: report.now.to_ros(),
            frame_id: base_frame.into(),
            ..Default::default()
        },
        ns: "whole_body_servo".into(),
        id,
        type_: i32::from(kind),
        action: i32::from(visualization_msgs::Marker::ADD),
        pose: pose_msg(&Isometry3::identity()),
        scale: geometry_msgs::Vector3 {
            x: 0.03,
            y: 0.03,
            z: 0.03,
        },
        color: std_msgs::ColorRGBA {
            r: rgb[0],
            g: rgb[1],
            b: rgb[2],
            a: 0.9,
        },
        ..Default::default()
    };
    let delete = |id: i32| visualization_msgs::Marker {
        action: i32::from(visualization_msgs::Marker::DELETE),
        ..marker(id, visualization_msgs::Marker::SPHERE, [0.0; 3])
    };
    let mut out = Vec::with_capacity(4);
    let approach = |pose: &Isometry3<f64>, id: i32, rgb: [f32; 3]| {
        let start = pose.translation.vector;
        let end = start + pose.rotation * nalgebra::Vector3::new(0.0, 0.0, -0.1);
        visualization_msgs::Marker {
            points: vec![point(&start), point(&end)],
            scale: geometry_msgs::Vector3 {
                x: 0.01,
                y: 0.02,
                z: 0.0,
            },
            ..marker(id, visualization_msgs::Marker::ARROW, rgb)
        }
    };
    match &report.goal {
        Some(goal) => {
            out.push(visualization_msgs::Marker {
                pose: pose_msg(&goal.base_t_goal),
                ..marker(0, visualization_msgs::Marker::SPHERE, [0.1, 0.9, 0.1])
            });
            out.push(approach(&goal.base_t_goal, 1, [0.1, 0.9, 0.1]));
        }
        None => out.extend([delete(0), delete(1)]),
    }
    match &report.end_effector {
        Some(ee) => {
            out.push(visualization_msgs::Marker {
                pose: pose_msg(ee),
                ..marker(2, visualization_msgs::Marker::SPHERE, [0.1, 0.3, 1.0])
            });
            out.push(approach(ee, 3, [0.1, 0.3, 1.0]));
        }
        None => out.extend([delete(2), delete(3)]),
    }
    match (&report.goal, &report.end_effector) {
        (Some(goal), Some(ee)) => out.push(visualization_msgs::Marker {
            points: vec![
                point(&ee.translation.vector),
                point(&goal.base_t_goal.translation.vector),
            ],
            scale: geometry_msgs::Vector3 {
                x: 0.005,
                y: 0.0,
                z: 0.0,
            },
            ..marker(4, visualization_msgs::Marker::LINE_LIST, [1.0, 0.1, 0.1])
        }),
        _ => out.push(delete(4)),
    }
    visualization_msgs::MarkerArray { markers: out }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rosrust::{Message, RosMsg};

    #[test]
    fn the_trajectory_has_one_point_or_none_and_a_zero_stamp() {
        let names = vec!["a".to_owned(), "b".to_owned()];
        let point = joint_trajectory(
            PositionCommand::Point,
            &names,
            &[0.1, 0.2],
            &[1.0, -1.0],
            0.05,
        )
        .unwrap()
        .0;
        assert_eq!(point.joint_names, names);
        assert_eq!(point.header.stamp.nanos(), 0);
        assert_eq!(point.points.len(), 1);
        let p = &point.points[0];
        assert_eq!(
            (p.positions.as_slice(), p.velocities.as_slice()),
            (&[0.1, 0.2][..], &[1.0, -1.0][..])
        );
        assert!(p.accelerations.is_empty() && p.effort.is_empty());
        assert_eq!(p.time_from_start.nanos(), 50_000_000);
        let stop = joint_trajectory(PositionCommand::Stop, &names, &[], &[0.0, 0.0], 0.05)
            .unwrap()
            .0;
        assert!(stop.points.is_empty());
        assert_eq!(stop.joint_names, names);
        assert!(joint_trajectory(PositionCommand::Nothing, &names, &[], &[0.0; 2], 0.05).is_none());
    }

    #[test]
    fn the_unstamped_wrapper_is_a_joint_trajectory_on_the_wire() {
        type Inner = trajectory_msgs::JointTrajectory;
        assert_eq!(StartWhenReceived::md5sum(), Inner::md5sum());
        assert_eq!(
            StartWhenReceived::msg_type(),
            "trajectory_msgs/JointTrajectory"
        );
        assert_eq!(StartWhenReceived::msg_definition(), Inner::msg_definition());
        let names = vec!["a".to_owned()];
        let message =
            joint_trajectory(PositionCommand::Point, &names, &[0.5], &[0.1], 0.2).unwrap();
        let bytes = message.encode_vec().unwrap();
        assert_eq!(bytes, message.0.encode_vec().unwrap());
        assert_eq!(StartWhenReceived::decode_slice(&bytes).unwrap(), message);
    }
}
