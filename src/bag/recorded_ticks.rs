//! [`RecordedTick`]: one tick of the live node as its `~diagnostics` recorded it (the
//! keys are documented in `ros::node::messages`): the tick's time, the `~event_in`
//! texts handled before it, its inputs, and the command it published.

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};

use crate::msgs::diagnostic_msgs::DiagnosticArray;
use crate::servo::Stamp;
use crate::servo::goal::{GoalSource, ResolvedGoal};
use crate::servo::{InputStatus, RecordedInputs};

/// One recorded tick.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedTick {
    /// When the recorder received the diagnostics.
    pub record_time: Stamp,
    /// The tick's time (ROS clock of the live node).
    pub stamp: Stamp,
    /// `~event_in` texts handled before the tick, with their times.
    pub events_in: Vec<(String, Stamp)>,
    /// The inputs the tick used.
    pub inputs: RecordedInputs,
    /// Newest `/joint_states` stamp of the chain's joints.
    pub joint_stamp: Option<Stamp>,
    /// Phase after the tick (`idle`, `running`, …).
    pub phase: String,
    /// `nothing` / `zero` / `move`.
    pub command: String,
    /// The arm command published (rad/s, chain order).
    pub joint_velocities: Vec<f64>,
    /// The base command published `[ẋ, ẏ, θ̇]` (m/s, rad/s).
    pub base_velocity: [f64; 3],
    /// The controller's status, when it ran.
    pub solver_status: Option<String>,
}

/// Seconds with nine decimals (`Stamp`'s text) back to a stamp.
pub(crate) fn parse_stamp(text: &str) -> Result<Stamp, String> {
    let (sec, nsec) = text.split_once('.').unwrap_or((text, "0"));
    let sec: u64 = sec.parse().map_err(|_| format!("bad stamp '{text}'"))?;
    if nsec.is_empty() || nsec.len() > 9 || !nsec.bytes().all(|b| b.is_ascii_digit()) {
        return Err(format!("bad stamp '{text}'"));
    }
    let nsec: u64 = format!("{nsec:0<9}")
        .parse()
        .map_err(|_| format!("bad stamp '{text}'"))?;
    sec.checked_mul(1_000_000_000)
        .and_then(|n| n.checked_add(nsec))
        .map(Stamp::from_nanos)
        .ok_or_else(|| format!("stamp '{text}' out of range"))
}

fn numbers(key: &str, text: &str) -> Result<Vec<f64>, String> {
    if text.is_empty() {
        return Ok(Vec::new());
    }
    text.split(',')
        .map(|v| {
            v.trim()
                .parse::<f64>()
                .map_err(|_| format!("{key}: bad number '{v}'"))
        })
        .collect()
}

fn pose(key: &str, text: &str) -> Result<Option<Isometry3<f64>>, String> {
    let v = numbers(key, text)?;
    match v.len() {
        0 => Ok(None),
        7 => Ok(Some(Isometry3::from_parts(
            Translation3::new(v[0], v[1], v[2]),
            // The live node printed a unit quaternion's exact coordinates.
            UnitQuaternion::new_unchecked(Quaternion::new(v[6], v[3], v[4], v[5])),
        ))),
        n => Err(format!("{key}: {n} values, expected x,y,z,qx,qy,qz,qw")),
    }
}

/// The `obstacles` diagnostics value (see `ros::node::messages::obstacles_text`).
fn parse_obstacles(text: &str) -> Result<Vec<crate::model::Obstacle>, String> {
    use crate::model::{CollisionShape, Obstacle};
    if text.is_empty() {
        return Ok(Vec::new());
    }
    type Row = (String, String, Vec<f64>, [f64; 3], [f64; 9]);
    let rows: Vec<Row> = serde_json::from_str(text).map_err(|e| e.to_string())?;
    rows.into_iter()
        .map(|(name, kind, sizes, t, r)| {
            let shape = match (kind.as_str(), sizes.as_slice()) {
                ("box", &[x, y, z]) => CollisionShape::Box { size: [x, y, z] },
                ("cylinder", &[radius, length]) => CollisionShape::Cylinder { radius, length },
                ("sphere", &[radius]) => CollisionShape::Sphere { radius },
                ("plane", &[]) => CollisionShape::Plane,
                _ => {
                    return Err(format!(
                        "'{name}': shape '{kind}' with {} sizes",
                        sizes.len()
                    ));
                }
            };
            let rotation =
                nalgebra::Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_row_slice(&r));
            let pose = nalgebra::IsometryMatrix3::from_parts(
                Translation3::new(t[0], t[1], t[2]),
                rotation,
            );
            Obstacle::new(name, shape, pose).map_err(|e| e.to_string())
        })
        .collect()
}

impl RecordedTick {
    /// Parses the node's status in `message` (the first status named
    /// `whole_body_servo`).
    ///
    /// # Errors
    /// A missing key or a malformed value, named.
    pub fn parse(record_time: Stamp, message: &DiagnosticArray) -> Result<Self, String> {
        let status = message
            .status
            .iter()
            .find(|s| s.name == "whole_body_servo")
            .ok_or("no status named whole_body_servo")?;
        let get = |key: &str| -> Result<&str, String> {
            status
                .values
                .iter()
                .find(|kv| kv.key == key)
                .map(|kv| kv.value.as_str())
                .ok_or_else(|| format!("no key '{key}'"))
        };
        let optional_stamp = |key: &str| -> Result<Option<Stamp>, String> {
            match get(key)? {
                "" => Ok(None),
                text => parse_stamp(text)
                    .map(Some)
                    .map_err(|e| format!("{key}: {e}")),
            }
        };
        let stamp = parse_stamp(get("stamp")?)?;
        let input_status = InputStatus::parse(get("input_status")?).ok_or_else(|| {
            format!(
                "input_status: unknown '{}'",
                get("input_status").unwrap_or("")
            )
        })?;
        let events: Vec<[String; 2]> = match get("events_in")? {
            "" => Vec::new(),
            text => serde_json::from_str(text).map_err(|e| format!("events_in: {e}"))?,
        };
        let events_in = events
            .into_iter()
            .map(|[text, at]| parse_stamp(&at).map(|s| (text, s)))
            .collect::<Result<_, _>>()?;
        // Absent in bags recorded before the goal filter: no spread.
        let goal_spread = match get("goal_spread").map(|t| numbers("goal_spread", t)) {
            Err(_) => [0.0; 3],
            Ok(v) => match v?.as_slice() {
                [] => [0.0; 3],
                &[x, y, z] => [x, y, z],
                other => return Err(format!("goal_spread: {} values, expected 3", other.len())),
            },
        };
        let goal = match pose("goal", get("goal")?)? {
            None => None,
            Some(base_t_goal) => Some(ResolvedGoal {
                base_t_goal,
                stamp: optional_stamp("goal_stamp")?.unwrap_or(Stamp::ZERO),
                source: match get("goal_source")? {
                    "tf" => GoalSource::Tf,
                    "topic" => GoalSource::Topic,
                    "held" => GoalSource::Held,
                    other => return Err(format!("goal_source: unknown '{other}'")),
                },
                spread: goal_spread,
            }),
        };
        let end_effector = pose("end_effector", get("end_effector")?)?;
        let end_effector_override = match get("end_effector_source")? {
            "marker" => end_effector,
            _ => None,
        };
        let base = numbers("base_velocity", get("base_velocity")?)?;
        let base_velocity: [f64; 3] = base
            .try_into()
            .map_err(|v: Vec<f64>| format!("base_velocity: {} values, expected 3", v.len()))?;
        Ok(Self {
            record_time,
            stamp,
            events_in,
            inputs: RecordedInputs {
                status: input_status,
                reason: get("input_reason")?.to_owned(),
                q: numbers("q", get("q")?)?,
                goal,
                end_effector_override,
                jog_twist: match get("jog_twist") {
                    Err(_) | Ok("") => None,
                    Ok(text) => Some(numbers("jog_twist", text)?.try_into().map_err(
                        |v: Vec<f64>| format!("jog_twist: {} values, expected 6", v.len()),
                    )?),
                },
                obstacles: match get("obstacles") {
                    Err(_) => None,
                    Ok(text) => Some(parse_obstacles(text).map_err(|e| format!("obstacles: {e}"))?),
                },
                // Absent in bags recorded before passive joints: each at its default.
                passive_q: match get("passive_q") {
                    Err(_) | Ok("") => None,
                    Ok(text) => Some(numbers("passive_q", text)?),
                },
            },
            joint_stamp: optional_stamp("joint_states_stamp_newest")?,
            phase: get("phase")?.to_owned(),
            command: get("command")?.to_owned(),
            joint_velocities: numbers("joint_velocities", get("joint_velocities")?)?,
            base_velocity,
            solver_status: get("solver_status").ok().map(str::to_owned),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stamps_parse_back() {
        let s = Stamp::from_sec_nsec(1_700_000_000, 5);
        assert_eq!(parse_stamp(&s.to_string()), Ok(s));
        assert_eq!(parse_stamp("12"), Ok(Stamp::from_nanos(12_000_000_000)));
        assert_eq!(parse_stamp("1.5"), Ok(Stamp::from_nanos(1_500_000_000)));
        assert!(parse_stamp("1.").is_err());
        assert!(parse_stamp("x.1").is_err());
        assert!(parse_stamp("1.1234567890").is_err());
    }
}
