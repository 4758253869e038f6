//! Servo model tables: protocol, control-table addresses and unit conversions, from the
//! Robotis e-manual pages of each model.
//!
//! Servo angles are in rad from the model's centre tick, counter-clockwise positive
//! (seen from the horn), as the servos count ticks.

use super::packet::Protocol;
use std::f64::consts::PI;

/// Radians per second in one rpm.
const RPM: f64 = 2.0 * PI / 60.0;

/// A supported servo model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ServoModel {
    /// AX-12A (protocol 1.0; 1024 ticks over 300°).
    Ax12a,
    /// MX-28 with protocol 1.0 firmware (4096 ticks over 360°).
    Mx28,
    /// MX-64 with protocol 1.0 firmware.
    Mx64,
    /// MX-106 with protocol 1.0 firmware.
    Mx106,
    /// XM430-W350 (protocol 2.0, current sensing).
    Xm430W350,
    /// XL430-W250 (protocol 2.0, load in 0.1 %).
    Xl430W250,
}

/// How a servo reports effort.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EffortSource {
    /// Present load in 0.1 % of the maximum torque (sign-magnitude, bit 10 = CW, in 1.0;
    /// signed 16-bit in 2.0). Effort = load fraction × `max_torque` (N·m).
    Load {
        /// Torque at 100 % load (stall torque at 12 V), N·m.
        max_torque: f64,
    },
    /// Present current, signed 16-bit. Effort = current × `torque_per_amp`.
    Current {
        /// Amperes per unit.
        amps_per_unit: f64,
        /// N·m per ampere (stall torque / stall current at 12 V; a linear approximation).
        torque_per_amp: f64,
    },
}

/// Control-table addresses (bytes) used by the driver.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ControlTable {
    /// Model number (2 bytes).
    pub model_number: u16,
    /// Protocol 1.0: CW angle limit (2 bytes; CCW limit follows). 2.0: operating mode (1 byte).
    pub mode: u16,
    /// Torque enable (1 byte).
    pub torque_enable: u16,
    /// Protocol 1.0: goal position (2 bytes, moving speed follows). 2.0: goal velocity (4 bytes).
    pub goal: u16,
    /// Start of the present load/current, velocity and position block.
    pub present: u16,
    /// Length of that block.
    pub present_len: u16,
    /// Protocol 2.0 hardware error status (1 byte); unused in 1.0.
    pub hardware_error: u16,
}

/// Protocol 1.0 control table of AX and MX series.
const TABLE_V1: ControlTable = ControlTable {
    model_number: 0,
    mode: 6,
    torque_enable: 24,
    goal: 30,
    present: 36, // position 36 (2), speed 38 (2), load 40 (2)
    present_len: 6,
    hardware_error: 0,
};

/// Protocol 2.0 control table of X series.
const TABLE_X: ControlTable = ControlTable {
    model_number: 0,
    mode: 11,
    torque_enable: 64,
    goal: 104,
    present: 126, // current/load 126 (2), velocity 128 (4), position 132 (4)
    present_len: 10,
    hardware_error: 70,
};

/// Everything the driver needs to know about one model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelSpec {
    /// Name as written in the joint table (e.g. `MX-64`).
    pub name: &'static str,
    /// Model number the servo reports.
    pub model_number: u16,
    /// Protocol the model speaks.
    pub protocol: Protocol,
    /// Ticks per radian of position.
    pub ticks_per_rad: f64,
    /// Tick at servo angle 0.
    pub centre_tick: i32,
    /// Lowest and highest position tick in joint mode (protocol 1.0 goal range).
    pub tick_range: (i32, i32),
    /// rad/s per velocity unit.
    pub rad_per_s_per_unit: f64,
    /// Largest velocity command in units (1023 in 1.0 moving speed; the velocity limit
    /// register's default in 2.0).
    pub max_velocity_units: i32,
    /// Effort reporting.
    pub effort: EffortSource,
    /// Control-table addresses.
    pub table: ControlTable,
}

impl ServoModel {
    /// All supported models.
    pub const ALL: [ServoModel; 6] = [
        Self::Ax12a,
        Self::Mx28,
        Self::Mx64,
        Self::Mx106,
        Self::Xm430W350,
        Self::Xl430W250,
    ];

    /// The model's table.
    pub fn spec(self) -> ModelSpec {
        let mx = |name, model_number, max_torque| ModelSpec {
            name,
            model_number,
            protocol: Protocol::V1,
            ticks_per_rad: 4096.0 / (2.0 * PI),
            centre_tick: 2048,
            tick_range: (0, 4095),
            rad_per_s_per_unit: 0.114 * RPM,
            max_velocity_units: 1023,
            effort: EffortSource::Load { max_torque },
            table: TABLE_V1,
        };
        match self {
            Self::Ax12a => ModelSpec {
                name: "AX-12A",
                model_number: 12,
                protocol: Protocol::V1,
                ticks_per_rad: 1024.0 / (300f64.to_radians()),
                centre_tick: 512,
                tick_range: (0, 1023),
                rad_per_s_per_unit: 0.111 * RPM,
                max_velocity_units: 1023,
                effort: EffortSource::Load { max_torque: 1.5 },
                table: TABLE_V1,
            },
            Self::Mx28 => mx("MX-28", 29, 2.5),
            Self::Mx64 => mx("MX-64", 310, 6.0),
            Self::Mx106 => mx("MX-106", 320, 8.4),
            Self::Xm430W350 => ModelSpec {
                name: "XM430-W350",
                model_number: 1020,
                protocol: Protocol::V2,
                ticks_per_rad: 4096.0 / (2.0 * PI),
                centre_tick: 2048,
                tick_range: (0, 4095),
                rad_per_s_per_unit: 0.229 * RPM,
                max_velocity_units: 265,
                effort: EffortSource::Current {
                    amps_per_unit: 2.69e-3,
                    torque_per_amp: 4.1 / 2.3,
                },
                table: TABLE_X,
            },
            Self::Xl430W250 => ModelSpec {
                name: "XL430-W250",
                model_number: 1060,
                protocol: Protocol::V2,
                ticks_per_rad: 4096.0 / (2.0 * PI),
                centre_tick: 2048,
                tick_range: (0, 4095),
                rad_per_s_per_unit: 0.229 * RPM,
                max_velocity_units: 265,
                effort: EffortSource::Load { max_torque: 1.5 },
                table: TABLE_X,
            },
        }
    }

    /// Look a model up by its e-manual name (case-insensitive, `-` optional).
    pub fn from_name(name: &str) -> Option<Self> {
        let norm = |s: &str| s.to_ascii_uppercase().replace(['-', '_', ' '], "");
        let wanted = norm(name);
        Self::ALL
            .into_iter()
            .find(|m| norm(m.spec().name) == wanted)
    }

    /// The model that reports `model_number` in `protocol`.
    pub fn from_number(protocol: Protocol, model_number: u16) -> Option<Self> {
        Self::ALL.into_iter().find(|m| {
            let s = m.spec();
            s.protocol == protocol && s.model_number == model_number
        })
    }
}

impl std::fmt::Display for ServoModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.spec().name)
    }
}

/// Sign-magnitude decoding of 1.0 speed/load words: bits 0–9 magnitude, bit 10 = CW.
fn sign_magnitude(word: u16) -> f64 {
    let magnitude = f64::from(word & 0x3FF);
    if word & 0x400 != 0 {
        -magnitude
    } else {
        magnitude
    }
}

impl ModelSpec {
    /// Servo angle (rad from centre, CCW positive) of position tick `tick`.
    pub fn ticks_to_rad(&self, tick: i32) -> f64 {
        f64::from(tick - self.centre_tick) / self.ticks_per_rad
    }

    /// Nearest position tick of servo angle `rad` (not clamped).
    pub fn rad_to_ticks(&self, rad: f64) -> i32 {
        (rad * self.ticks_per_rad).round() as i32 + self.centre_tick
    }

    /// Servo angles (rad) of the joint-mode tick range ends.
    pub fn angle_range(&self) -> (f64, f64) {
        (
            self.ticks_to_rad(self.tick_range.0),
            self.ticks_to_rad(self.tick_range.1),
        )
    }

    /// rad/s of a signed velocity in units.
    pub fn units_to_rad_s(&self, units: f64) -> f64 {
        units * self.rad_per_s_per_unit
    }

    /// Velocity units (signed, rounded, clamped to ±`max_velocity_units`) of `rad_s`.
    pub fn rad_s_to_units(&self, rad_s: f64) -> i32 {
        let max = f64::from(self.max_velocity_units);
        (rad_s / self.rad_per_s_per_unit).round().clamp(-max, max) as i32
    }

    /// Decode the present block read from `table.present` into
    /// (servo angle rad, servo velocity rad/s, effort N·m), or `None` if it is too short.
    pub fn decode_present(&self, data: &[u8]) -> Option<(f64, f64, f64)> {
        if data.len() < self.table.present_len as usize {
            return None;
        }
        let u16_at = |i: usize| u16::from_le_bytes([data[i], data[i + 1]]);
        let i32_at =
            |i: usize| i32::from_le_bytes([data[i], data[i + 1], data[i + 2], data[i + 3]]);
        match self.protocol {
            Protocol::V1 => {
                let position = self.ticks_to_rad(i32::from(u16_at(0)));
                let velocity = self.units_to_rad_s(sign_magnitude(u16_at(2)));
                let effort = self.effort_from(sign_magnitude(u16_at(4)));
                Some((position, velocity, effort))
            }
            Protocol::V2 => {
                let effort = self.effort_from(f64::from(u16_at(0) as i16));
                let velocity = self.units_to_rad_s(f64::from(i32_at(2)));
                let position = self.ticks_to_rad(i32_at(6));
                Some((position, velocity, effort))
            }
        }
    }

    /// N·m of a raw signed load/current value.
    pub fn effort_from(&self, raw: f64) -> f64 {
        match self.effort {
            EffortSource::Load { max_torque } => raw * 1e-3 * max_torque,
            EffortSource::Current {
                amps_per_unit,
                torque_per_amp,
            } => raw * amps_per_unit * torque_per_amp,
        }
    }
}

/// Hardware faults a servo reports, in one layout for both protocols
/// (bit 0 input voltage, 2 overheating, 3 motor encoder, 4 electrical shock, 5 overload).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct HardwareFaults(pub u8);

impl HardwareFaults {
    /// Input voltage out of the operating range.
    pub const INPUT_VOLTAGE: u8 = 0x01;
    /// Internal temperature over the limit.
    pub const OVERHEATING: u8 = 0x04;
    /// Motor encoder malfunction (2.0).
    pub const MOTOR_ENCODER: u8 = 0x08;
    /// Electrical shock or circuit fault (2.0).
    pub const ELECTRICAL_SHOCK: u8 = 0x10;
    /// Load over the maximum torque.
    pub const OVERLOAD: u8 = 0x20;

    /// From a protocol 1.0 status error byte (the instruction/range/checksum bits are
    /// rejections, not hardware faults; angle-limit is a command error and is left out).
    pub fn from_v1_error(error: u8) -> Self {
        Self(error & (Self::INPUT_VOLTAGE | Self::OVERHEATING | Self::OVERLOAD))
    }

    /// From the protocol 2.0 hardware error status register (address 70).
    pub fn from_v2_register(value: u8) -> Self {
        Self(value & 0x3D)
    }

    /// No fault.
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }
}

impl std::fmt::Display for HardwareFaults {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let names = [
            (Self::INPUT_VOLTAGE, "input voltage"),
            (Self::OVERHEATING, "overheating"),
            (Self::MOTOR_ENCODER, "motor encoder"),
            (Self::ELECTRICAL_SHOCK, "electrical shock"),
            (Self::OVERLOAD, "overload"),
        ];
        let set: Vec<&str> = names
            .iter()
            .filter(|(bit, _)| self.0 & bit != 0)
            .map(|(_, n)| *n)
            .collect();
        if set.is_empty() {
            f.write_str("none")
        } else {
            f.write_str(&set.join(", "))
        }
    }
}
