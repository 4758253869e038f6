//! Private ROS parameters (`~name`) as one YAML mapping, so the controller's YAML
//! loader validates parameter-server values with the same code as a config file.
//!
//! rosrust fetches a parameter as an XML-RPC value and deserialises it with serde
//! (`rosrust::param(name)?.get::<T>()`). Asking the master for the private namespace
//! `~` itself returns all private parameters as one nested struct, which deserialises
//! into a `serde_norway::Value` mapping directly. XML-RPC knows only 32-bit integers,
//! doubles, booleans, strings, lists and structs; a whole-number double set from YAML
//! (`1.0`) stays a double, and struct key order is not kept.

/// Why the private parameters could not be read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ParamError {
    /// rosrust is not initialised (`rosrust::init` has not run in this process).
    #[error("ROS is not initialised: cannot read parameters")]
    NotInitialized,
    /// The name could not be resolved (invalid characters).
    #[error("cannot resolve parameter name '{0}'")]
    BadName(String),
    /// The master refused or the value could not be converted.
    #[error("reading parameter '{name}' from the ROS master: {reason}")]
    Master {
        /// Resolved parameter name.
        name: String,
        /// The master's or the conversion's message.
        reason: String,
    },
}

/// All parameters under `namespace` (`"~"` for the node's private ones, or e.g.
/// `"/whole_body_servo"`) as a YAML value: a mapping, empty when none are set.
///
/// # Errors
/// [`ParamError`] when ROS is not initialised, the name is invalid or the master fails.
pub fn params_as_yaml(namespace: &str) -> Result<serde_norway::Value, ParamError> {
    if !rosrust::is_initialized() {
        return Err(ParamError::NotInitialized);
    }
    let param = rosrust::param(namespace).ok_or_else(|| ParamError::BadName(namespace.into()))?;
    let master = |reason: String| ParamError::Master {
        name: param.name().to_owned(),
        reason,
    };
    if !param.exists().map_err(|e| master(e.to_string()))? {
        return Ok(serde_norway::Value::Mapping(serde_norway::Mapping::new()));
    }
    param
        .get::<serde_norway::Value>()
        .map_err(|e| master(e.to_string()))
}

/// The node's private parameters (`~…`) as a YAML mapping; see [`params_as_yaml`].
///
/// # Errors
/// As [`params_as_yaml`].
pub fn private_params_as_yaml() -> Result<serde_norway::Value, ParamError> {
    params_as_yaml("~")
}
