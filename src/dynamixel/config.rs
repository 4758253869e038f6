//! The joint table: which servo drives which joint, loaded from YAML and validated.
//!
//! Joint angle `q` (rad, the URDF joint) and servo angle `s` (rad from the servo's
//! centre tick, CCW positive) are related by `q = direction · (s − zero_offset)`.

use super::models::ServoModel;
use super::packet::Protocol;
use serde::Deserialize;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// A joint-table error, naming the file, joint or field at fault.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read {path}: {source}")]
    Read {
        /// File.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// The YAML does not parse or does not match the schema.
    #[error("{origin}: {source}")]
    Yaml {
        /// File name, or `<string>` for text.
        origin: String,
        /// Cause (with line and column).
        source: serde_norway::Error,
    },
    /// No joint listed.
    #[error("the joint table lists no joints")]
    NoJoints,
    /// A bus-wide value is invalid.
    #[error("{field} = {value}: {rule}")]
    BadSetting {
        /// Field name.
        field: &'static str,
        /// Value given.
        value: String,
        /// Rule it breaks.
        rule: &'static str,
    },
    /// Two joints use one servo id.
    #[error("servo id {id} is used by both {first} and {second}")]
    DuplicateId {
        /// The id.
        id: u8,
        /// First joint.
        first: String,
        /// Second joint.
        second: String,
    },
    /// Two entries name the same joint.
    #[error("joint {0} is listed twice")]
    DuplicateJoint(String),
    /// Model name not in the model table.
    #[error("joint {joint}: unknown servo model {model:?} (known: {known})")]
    UnknownModel {
        /// Joint.
        joint: String,
        /// Model given.
        model: String,
        /// Known models.
        known: String,
    },
    /// The model does not speak the configured protocol.
    #[error("joint {joint}: model {model} speaks {model_protocol}, the table says {configured}")]
    ProtocolMismatch {
        /// Joint.
        joint: String,
        /// Model.
        model: ServoModel,
        /// Protocol of the model.
        model_protocol: Protocol,
        /// Protocol configured.
        configured: Protocol,
    },
    /// A per-joint value is invalid.
    #[error("joint {joint}: {field} = {value}: {rule}")]
    BadJointSetting {
        /// Joint.
        joint: String,
        /// Field.
        field: &'static str,
        /// Value given.
        value: String,
        /// Rule it breaks.
        rule: &'static str,
    },
    /// Lower limit not below upper limit.
    #[error("joint {joint}: position limits reversed (lower {lower} ≥ upper {upper})")]
    LimitsReversed {
        /// Joint.
        joint: String,
        /// Lower limit, rad.
        lower: f64,
        /// Upper limit, rad.
        upper: f64,
    },
    /// A joint limit maps outside the servo's position range.
    #[error(
        "joint {joint}: position limit {limit} rad is servo angle {servo_angle:.4} rad, \
         outside the {model}'s range [{min:.4}, {max:.4}] rad"
    )]
    LimitOutsideServoRange {
        /// Joint.
        joint: String,
        /// Joint limit, rad.
        limit: f64,
        /// Corresponding servo angle, rad.
        servo_angle: f64,
        /// Model.
        model: ServoModel,
        /// Servo range lower end, rad.
        min: f64,
        /// Servo range upper end, rad.
        max: f64,
    },
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawConfig {
    port: String,
    baud_rate: u32,
    #[serde(default)]
    protocol: Option<Protocol>,
    #[serde(default = "default_rate")]
    rate: f64,
    #[serde(default = "default_command_timeout")]
    command_timeout: f64,
    #[serde(default = "default_reply_timeout")]
    reply_timeout: f64,
    #[serde(default = "default_max_retries")]
    max_retries: u32,
    #[serde(default = "default_reopen_initial")]
    reopen_backoff_initial: f64,
    #[serde(default = "default_reopen_max")]
    reopen_backoff_max: f64,
    joints: Vec<RawJoint>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawJoint {
    name: String,
    id: u8,
    model: String,
    #[serde(default)]
    protocol: Option<Protocol>,
    #[serde(default)]
    zero_offset: f64,
    #[serde(default = "default_direction")]
    direction: i32,
    position_limits: [f64; 2],
    velocity_limit: f64,
}

fn default_rate() -> f64 {
    50.0
}
fn default_command_timeout() -> f64 {
    0.25
}
fn default_reply_timeout() -> f64 {
    0.02
}
fn default_max_retries() -> u32 {
    2
}
fn default_reopen_initial() -> f64 {
    0.1
}
fn default_reopen_max() -> f64 {
    2.0
}
fn default_direction() -> i32 {
    1
}

/// One joint of the table.
#[derive(Debug, Clone, PartialEq)]
pub struct JointConfig {
    /// Joint name (as in the URDF and `/joint_states`).
    pub name: String,
    /// Servo id (0–252).
    pub id: u8,
    /// Servo model.
    pub model: ServoModel,
    /// Protocol of this servo.
    pub protocol: Protocol,
    /// Servo angle (rad from the centre tick) at which the joint is at 0.
    pub zero_offset: f64,
    /// +1 or −1: sign between servo rotation and joint rotation.
    pub direction: f64,
    /// Joint position limits (lower, upper), rad.
    pub position_limits: (f64, f64),
    /// Largest joint speed commanded, rad/s.
    pub velocity_limit: f64,
}

impl JointConfig {
    /// Joint position (rad) of servo angle `servo` (rad).
    pub fn joint_position(&self, servo: f64) -> f64 {
        self.direction * (servo - self.zero_offset)
    }

    /// Servo angle (rad) of joint position `q` (rad).
    pub fn servo_angle(&self, q: f64) -> f64 {
        self.direction * q + self.zero_offset
    }
}

/// The validated joint table and bus settings.
#[derive(Debug, Clone, PartialEq)]
pub struct DriverConfig {
    /// Serial port path (e.g. `/dev/ttyUSB0` or a udev symlink).
    pub port: String,
    /// Baud rate, bit/s.
    pub baud_rate: u32,
    /// Cycle rate the ROS node runs the driver at, Hz.
    pub rate: f64,
    /// A velocity command older than this stops its joint.
    pub command_timeout: Duration,
    /// How long to wait for a status packet.
    pub reply_timeout: Duration,
    /// Retries of a failed exchange before the arm is stopped and the driver faults.
    pub max_retries: u32,
    /// First delay between attempts to reopen a lost port; doubles up to the maximum.
    pub reopen_backoff_initial: Duration,
    /// Longest delay between reopen attempts.
    pub reopen_backoff_max: Duration,
    /// Joints, in table order (the order of `/joint_states`).
    pub joints: Vec<JointConfig>,
}

fn positive(field: &'static str, value: f64, rule: &'static str) -> Result<Duration, ConfigError> {
    if value.is_finite() && value > 0.0 && value < 1e6 {
        Ok(Duration::from_secs_f64(value))
    } else {
        Err(ConfigError::BadSetting {
            field,
            value: value.to_string(),
            rule,
        })
    }
}

impl DriverConfig {
    /// Load and validate a joint table file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, ConfigError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, &path.display().to_string())
    }

    /// Parse and validate a joint table from YAML text.
    pub fn from_yaml_str(text: &str) -> Result<Self, ConfigError> {
        Self::parse(text, "<string>")
    }

    fn parse(text: &str, origin: &str) -> Result<Self, ConfigError> {
        let raw: RawConfig = serde_norway::from_str(text).map_err(|source| ConfigError::Yaml {
            origin: origin.to_string(),
            source,
        })?;
        Self::validate(raw)
    }

    fn validate(raw: RawConfig) -> Result<Self, ConfigError> {
        if raw.port.trim().is_empty() {
            return Err(ConfigError::BadSetting {
                field: "port",
                value: raw.port,
                rule: "must name a serial port",
            });
        }
        if raw.baud_rate == 0 {
            return Err(ConfigError::BadSetting {
                field: "baud_rate",
                value: "0".into(),
                rule: "must be positive",
            });
        }
        // Bounded below too: the node sleeps `1/rate` (a `Duration`) per cycle.
        if !(raw.rate.is_finite() && (0.1..=10_000.0).contains(&raw.rate)) {
            return Err(ConfigError::BadSetting {
                field: "rate",
                value: raw.rate.to_string(),
                rule: "must be in [0.1, 10000] Hz",
            });
        }
        let command_timeout = positive("command_timeout", raw.command_timeout, "must be > 0 s")?;
        let reply_timeout = positive("reply_timeout", raw.reply_timeout, "must be > 0 s")?;
        let reopen_backoff_initial = positive(
            "reopen_backoff_initial",
            raw.reopen_backoff_initial,
            "must be > 0 s",
        )?;
        let reopen_backoff_max = positive(
            "reopen_backoff_max",
            raw.reopen_backoff_max,
            "must be > 0 s",
        )?;
        if reopen_backoff_max < reopen_backoff_initial {
            return Err(ConfigError::BadSetting {
                field: "reopen_backoff_max",
                value: raw.reopen_backoff_max.to_string(),
                rule: "must be ≥ reopen_backoff_initial",
            });
        }
        if raw.max_retries > 100 {
            return Err(ConfigError::BadSetting {
                field: "max_retries",
                value: raw.max_retries.to_string(),
                rule: "must be ≤ 100",
            });
        }
        if raw.joints.is_empty() {
            return Err(ConfigError::NoJoints);
        }
        let mut ids: HashMap<u8, String> = HashMap::new();
        let mut joints = Vec::with_capacity(raw.joints.len());
        for j in raw.joints {
            joints.push(Self::validate_joint(j, raw.protocol, &mut ids, &joints)?);
        }
        Ok(Self {
            port: raw.port,
            baud_rate: raw.baud_rate,
            rate: raw.rate,
            command_timeout,
            reply_timeout,
            max_retries: raw.max_retries,
            reopen_backoff_initial,
            reopen_backoff_max,
            joints,
        })
    }

    fn validate_joint(
        j: RawJoint,
        bus_protocol: Option<Protocol>,
        ids: &mut HashMap<u8, String>,
        earlier: &[JointConfig],
    ) -> Result<JointConfig, ConfigError> {
        let bad = |field, value: String, rule| ConfigError::BadJointSetting {
            joint: j.name.clone(),
            field,
            value,
            rule,
        };
        if j.name.trim().is_empty() {
            return Err(ConfigError::BadSetting {
                field: "joints[].name",
                value: j.name.clone(),
                rule: "must not be empty",
            });
        }
        if earlier.iter().any(|e| e.name == j.name) {
            return Err(ConfigError::DuplicateJoint(j.name));
        }
        if j.id > 252 {
            return Err(bad(
                "id",
                j.id.to_string(),
                "must be 0–252 (253–255 are reserved)",
            ));
        }
        if let Some(first) = ids.insert(j.id, j.name.clone()) {
            return Err(ConfigError::DuplicateId {
                id: j.id,
                first,
                second: j.name,
            });
        }
        let model = ServoModel::from_name(&j.model).ok_or_else(|| ConfigError::UnknownModel {
            joint: j.name.clone(),
            model: j.model.clone(),
            known: ServoModel::ALL.map(|m| m.to_string()).join(", "),
        })?;
        let spec = model.spec();
        if let Some(configured) = j.protocol.or(bus_protocol) {
            if configured != spec.protocol {
                return Err(ConfigError::ProtocolMismatch {
                    joint: j.name,
                    model,
                    model_protocol: spec.protocol,
                    configured,
                });
            }
        }
        if j.direction != 1 && j.direction != -1 {
            return Err(bad("direction", j.direction.to_string(), "must be 1 or -1"));
        }
        if !j.zero_offset.is_finite() {
            return Err(bad(
                "zero_offset",
                j.zero_offset.to_string(),
                "must be finite",
            ));
        }
        let [lower, upper] = j.position_limits;
        if !(lower.is_finite() && upper.is_finite()) {
            return Err(bad(
                "position_limits",
                format!("[{lower}, {upper}]"),
                "must be finite",
            ));
        }
        if lower >= upper {
            return Err(ConfigError::LimitsReversed {
                joint: j.name,
                lower,
                upper,
            });
        }
        if !(j.velocity_limit.is_finite() && j.velocity_limit > 0.0) {
            return Err(bad(
                "velocity_limit",
                j.velocity_limit.to_string(),
                "must be > 0 rad/s",
            ));
        }
        let max_servo = spec.units_to_rad_s(f64::from(spec.max_velocity_units));
        if j.velocity_limit > max_servo {
            return Err(bad(
                "velocity_limit",
                j.velocity_limit.to_string(),
                "exceeds the servo's top speed",
            ));
        }
        let joint = JointConfig {
            name: j.name,
            id: j.id,
            model,
            protocol: spec.protocol,
            zero_offset: j.zero_offset,
            direction: f64::from(j.direction),
            position_limits: (lower, upper),
            velocity_limit: j.velocity_limit,
        };
        // Protocol 1.0 joint mode: the limits become the servo's goal range.
        if spec.protocol == Protocol::V1 {
            let (min, max) = spec.angle_range();
            for limit in [lower, upper] {
                let servo_angle = joint.servo_angle(limit);
                if !(min..=max).contains(&servo_angle) {
                    return Err(ConfigError::LimitOutsideServoRange {
                        joint: joint.name,
                        limit,
                        servo_angle,
                        model,
                        min,
                        max,
                    });
                }
            }
        }
        Ok(joint)
    }

    /// Index of joint `name` in the table.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }
}
