//! Where the joint table comes from and how the node's parameters change it (ROS-free:
//! the node passes in what it read from the parameter server).

use std::path::{Path, PathBuf};

use crate::dynamixel::{ConfigError, DriverConfig};
use crate::ros::params::ParamError;

/// The table used when neither `--config` nor `~config` names one (relative to the
/// working directory).
pub const DEFAULT_CONFIG: &str = "config/cyton_gamma_1500_dynamixel.yaml";

/// Why the driver node could not start or had to stop.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DynamixelNodeError {
    /// The joint table is invalid (file named in the message).
    #[error("joint table {path}: {source}")]
    Table {
        /// The table file.
        path: PathBuf,
        /// What is wrong with it.
        source: ConfigError,
    },
    /// A private parameter has a value the node cannot use.
    #[error("parameter ~{name} = {value}: {rule}")]
    BadParam {
        /// Parameter name without `~`.
        name: &'static str,
        /// The value as given.
        value: String,
        /// The rule it breaks.
        rule: &'static str,
    },
    /// The parameter server could not be read.
    #[error(transparent)]
    Params(#[from] ParamError),
    /// rosrust failed (init, publish, subscribe); the message says which call.
    #[error("ROS: {0}")]
    Ros(String),
}

impl DynamixelNodeError {
    /// Whether this is bad input from the user (table or parameter), as opposed to a
    /// failure of ROS.
    #[must_use]
    pub fn is_bad_input(&self) -> bool {
        matches!(self, Self::Table { .. } | Self::BadParam { .. })
    }
}

/// Which table file to load, in order of precedence.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum TableSource {
    /// `--config FILE` on the command line.
    CommandLine(PathBuf),
    /// The `~config` parameter.
    Param(String),
    /// Neither: [`DEFAULT_CONFIG`].
    Default,
}

impl TableSource {
    /// The file to read.
    #[must_use]
    pub fn path(&self) -> &Path {
        match self {
            Self::CommandLine(path) => path,
            Self::Param(path) => Path::new(path),
            Self::Default => Path::new(DEFAULT_CONFIG),
        }
    }
}

/// The private parameters that change the table (`None`: not set).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TableOverrides {
    /// `~port`: serial port path.
    pub port: Option<serde_norway::Value>,
    /// `~baud_rate`: bit/s.
    pub baud_rate: Option<serde_norway::Value>,
}

/// The node's private parameters, sorted out.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct NodeParams {
    /// `~port` and `~baud_rate`.
    pub overrides: TableOverrides,
    /// `~config`, if set.
    pub config: Option<serde_norway::Value>,
    /// Names of any other private parameters (probably typos; the node warns).
    pub unknown: Vec<String>,
}

impl NodeParams {
    /// Sorts a private-parameter mapping (as
    /// [`crate::ros::params::private_params_as_yaml`] returns it).
    #[must_use]
    pub fn from_yaml(params: &serde_norway::Value) -> Self {
        let mut out = Self::default();
        if let serde_norway::Value::Mapping(map) = params {
            for (key, value) in map {
                let name = key.as_str().map_or_else(|| show(key), str::to_owned);
                match name.as_str() {
                    "port" => out.overrides.port = Some(value.clone()),
                    "baud_rate" => out.overrides.baud_rate = Some(value.clone()),
                    "config" => out.config = Some(value.clone()),
                    _ => out.unknown.push(name),
                }
            }
        }
        out.unknown.sort();
        out
    }

    /// The table to load: `command_line` if given, else `~config`, else the default.
    ///
    /// # Errors
    /// [`DynamixelNodeError::BadParam`] when `~config` is not a non-empty string.
    pub fn table_source(
        &self,
        command_line: Option<PathBuf>,
    ) -> Result<TableSource, DynamixelNodeError> {
        if let Some(path) = command_line {
            return Ok(TableSource::CommandLine(path));
        }
        match &self.config {
            None => Ok(TableSource::Default),
            Some(value) => match value.as_str() {
                Some(path) if !path.trim().is_empty() => Ok(TableSource::Param(path.to_owned())),
                _ => Err(DynamixelNodeError::BadParam {
                    name: "config",
                    value: show(value),
                    rule: "must be a non-empty string naming the joint table file",
                }),
            },
        }
    }
}

impl TableOverrides {
    /// Applies the overrides to `config`.
    ///
    /// # Errors
    /// [`DynamixelNodeError::BadParam`] for a port that is not a non-empty string or a
    /// baud rate that is not a positive integer.
    pub fn apply(&self, config: &mut DriverConfig) -> Result<(), DynamixelNodeError> {
        if let Some(value) = &self.port {
            match value.as_str() {
                Some(port) if !port.trim().is_empty() => port.clone_into(&mut config.port),
                _ => {
                    return Err(DynamixelNodeError::BadParam {
                        name: "port",
                        value: show(value),
                        rule: "must be a non-empty string naming a serial port",
                    });
                }
            }
        }
        if let Some(value) = &self.baud_rate {
            match value.as_u64().and_then(|b| u32::try_from(b).ok()) {
                Some(baud) if baud > 0 => config.baud_rate = baud,
                _ => {
                    return Err(DynamixelNodeError::BadParam {
                        name: "baud_rate",
                        value: show(value),
                        rule: "must be a positive integer (bit/s)",
                    });
                }
            }
        }
        Ok(())
    }
}

fn show(value: &serde_norway::Value) -> String {
    serde_norway::to_string(value)
        .map_or_else(|_| format!("{value:?}"), |text| text.trim_end().to_owned())
}

/// Loads and validates the table from `source`, then applies `overrides`.
///
/// # Errors
/// [`DynamixelNodeError::Table`] naming the file for an unreadable or invalid table,
/// [`DynamixelNodeError::BadParam`] for a bad override.
pub fn load_table(
    source: &TableSource,
    overrides: &TableOverrides,
) -> Result<DriverConfig, DynamixelNodeError> {
    let path = source.path();
    let mut config = DriverConfig::from_file(path).map_err(|source| DynamixelNodeError::Table {
        path: path.to_path_buf(),
        source,
    })?;
    overrides.apply(&mut config)?;
    Ok(config)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join(DEFAULT_CONFIG)
    }

    fn yaml(text: &str) -> serde_norway::Value {
        serde_norway::from_str(text).unwrap()
    }

    #[test]
    fn overrides_replace_port_and_baud_rate() {
        let params = NodeParams::from_yaml(&yaml(
            "{port: /tmp/ttyX, baud_rate: 57600, config: a.yaml, prot: 2}",
        ));
        assert_eq!(params.unknown, ["prot"]);
        assert_eq!(
            params.table_source(None).unwrap(),
            TableSource::Param("a.yaml".into())
        );
        assert_eq!(
            params.table_source(Some(table())).unwrap(),
            TableSource::CommandLine(table())
        );
        let source = TableSource::CommandLine(table());
        let changed = load_table(&source, &params.overrides).unwrap();
        assert_eq!(changed.port, "/tmp/ttyX");
        assert_eq!(changed.baud_rate, 57600);
        let plain = load_table(&source, &TableOverrides::default()).unwrap();
        assert_eq!(plain.port, "/dev/ttyUSB0");
        assert_eq!(plain.baud_rate, 1_000_000);
        assert_eq!(
            NodeParams::from_yaml(&yaml("{}"))
                .table_source(None)
                .unwrap(),
            TableSource::Default
        );
        assert_eq!(TableSource::Default.path(), Path::new(DEFAULT_CONFIG));
    }

    #[test]
    fn bad_parameters_are_named() {
        let source = TableSource::CommandLine(table());
        for (params, name) in [
            ("{baud_rate: -1}", "~baud_rate"),
            ("{baud_rate: fast}", "~baud_rate"),
            ("{baud_rate: 0}", "~baud_rate"),
            ("{baud_rate: 5000000000}", "~baud_rate"),
            ("{port: ''}", "~port"),
            ("{port: 3}", "~port"),
        ] {
            let params = NodeParams::from_yaml(&yaml(params));
            let err = load_table(&source, &params.overrides).unwrap_err();
            assert!(err.is_bad_input(), "{err}");
            assert!(
                err.to_string().starts_with(&format!("parameter {name} = ")),
                "{err}"
            );
        }
        let err = NodeParams::from_yaml(&yaml("{config: 7}"))
            .table_source(None)
            .unwrap_err();
        assert_eq!(
            err.to_string(),
            "parameter ~config = 7: must be a non-empty string naming the joint table file"
        );
    }

    #[test]
    fn a_bad_table_names_the_file_and_the_fault() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("dup.yaml");
        let text = std::fs::read_to_string(table())
            .unwrap()
            .replace("id: 2,", "id: 1,");
        std::fs::write(&path, text).unwrap();
        let err = load_table(
            &TableSource::Param(path.display().to_string()),
            &TableOverrides::default(),
        )
        .unwrap_err();
        assert!(err.is_bad_input());
        let message = err.to_string();
        assert!(message.contains(&path.display().to_string()), "{message}");
        assert!(
            message.contains("servo id 1 is used by both left_arm_joint0 and left_arm_joint1"),
            "{message}"
        );
        let gone = dir.path().join("gone.yaml");
        let err = load_table(
            &TableSource::CommandLine(gone.clone()),
            &TableOverrides::default(),
        )
        .unwrap_err();
        assert!(err.to_string().contains("cannot read"), "{err}");
        assert!(
            err.to_string().contains(&gone.display().to_string()),
            "{err}"
        );
    }
}
