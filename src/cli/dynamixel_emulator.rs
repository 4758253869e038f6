//! `whole_body_servo dynamixel-emulator` (hidden, for tests): emulated Dynamixel servos
//! for every joint of a joint table, on a pseudo-terminal reachable through a symlink,
//! moving in real time. Prints `ready <link>` once the link exists and runs until its
//! standard input reaches end of file (the harness closes the pipe), then removes the
//! link.
//!
//! Standard input also takes one command per line, each answered by one line on
//! standard output (`ok …`, or `error …` for a line it does not understand):
//! * `hardware <id> <bits>`: servo `id` reports hardware error bits (`HardwareFaults`
//!   layout, e.g. 32 = overload) and turns its torque off, as a real servo does;
//! * `silent <id>`: servo `id` stops answering;
//! * `clear <id>`: servo `id` answers normally again (torque stays as the driver left it);
//! * `position <id> <angle>`: moves servo `id` to servo angle `angle` (rad from the
//!   centre tick), as if pushed by hand (e.g. a start configuration before the driver
//!   runs);
//! * `state <id>`: answers `ok state <id> <angle> <velocity> <torque>`, the servo angle
//!   (rad from the centre tick), the velocity its registers command (rad/s) and whether
//!   torque is on (0/1).

use std::io::{BufRead, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use whole_body_servo::dynamixel::{DriverConfig, EmulatedBus, ServoFaults};

use super::UsageError;

/// Arguments of `dynamixel-emulator`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// Joint table (YAML) whose servos to emulate.
    #[arg(long)]
    config: PathBuf,
    /// Symlink to create for the pty (default: the table's `port`).
    #[arg(long)]
    link: Option<PathBuf>,
}

pub(crate) fn run(args: Args) -> anyhow::Result<ExitCode> {
    let config = DriverConfig::from_file(&args.config).map_err(|e| UsageError(e.to_string()))?;
    let link = args.link.unwrap_or_else(|| PathBuf::from(&config.port));
    let bus = EmulatedBus::for_config(&config, &link)
        .with_context(|| format!("cannot create the emulated bus at {}", link.display()))?;
    bus.use_wall_clock();
    let ids: Vec<u8> = config.joints.iter().map(|j| j.id).collect();
    let mut out = std::io::stdout().lock();
    writeln!(out, "ready {}", link.display())?;
    out.flush()?;
    let stdin = std::io::stdin();
    for line in stdin.lock().lines() {
        let Ok(line) = line else { break };
        if line.trim().is_empty() {
            continue;
        }
        let reply = match execute(&bus, &ids, &line) {
            Ok(answer) => format!("ok {answer}"),
            Err(reason) => format!("error {reason}"),
        };
        writeln!(out, "{reply}")?;
        out.flush()?;
    }
    drop(out);
    drop(bus);
    Ok(ExitCode::SUCCESS)
}

/// Runs one command line (see the module docs); returns the answer after `ok`.
fn execute(bus: &EmulatedBus, ids: &[u8], line: &str) -> Result<String, String> {
    let words: Vec<&str> = line.split_whitespace().collect();
    let id = |word: Option<&&str>| -> Result<u8, String> {
        let word = word.ok_or_else(|| format!("{line:?}: servo id missing"))?;
        let id: u8 = word
            .parse()
            .map_err(|_| format!("{line:?}: {word:?} is not a servo id"))?;
        if ids.contains(&id) {
            Ok(id)
        } else {
            Err(format!("{line:?}: no servo with id {id} on this bus"))
        }
    };
    match words.first().copied() {
        Some("hardware") => {
            let id = id(words.get(1))?;
            let bits: u8 = words
                .get(2)
                .and_then(|w| w.parse().ok())
                .ok_or_else(|| format!("{line:?}: hardware error bits (0–255) missing"))?;
            bus.set_faults(
                id,
                ServoFaults {
                    hardware: bits,
                    ..ServoFaults::default()
                },
            );
            Ok(line.trim().to_owned())
        }
        Some("silent") => {
            let id = id(words.get(1))?;
            bus.set_faults(
                id,
                ServoFaults {
                    silent: true,
                    ..ServoFaults::default()
                },
            );
            Ok(line.trim().to_owned())
        }
        Some("clear") => {
            let id = id(words.get(1))?;
            bus.set_faults(id, ServoFaults::default());
            Ok(line.trim().to_owned())
        }
        Some("position") => {
            let id = id(words.get(1))?;
            let angle: f64 = words
                .get(2)
                .and_then(|w| w.parse().ok())
                .filter(|a: &f64| a.is_finite())
                .ok_or_else(|| format!("{line:?}: servo angle (rad) missing"))?;
            bus.set_position(id, angle);
            Ok(line.trim().to_owned())
        }
        Some("state") => {
            let id = id(words.get(1))?;
            let snapshot = bus
                .snapshot(id)
                .ok_or_else(|| format!("{line:?}: no servo with id {id}"))?;
            Ok(format!(
                "state {id} {} {} {}",
                snapshot.position,
                snapshot.commanded_velocity,
                u8::from(snapshot.torque_enabled)
            ))
        }
        _ => Err(format!(
            "{line:?}: unknown command (hardware ID BITS | silent ID | clear ID | position ID RAD | state ID)"
        )),
    }
}
