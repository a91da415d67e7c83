//! Subject profiles: a TOML file holding a controller [`Config`] (any section or field left
//! out keeps its seed default). The host controller, the simulator, `exo design calibrate` and
//! the firmware build all read and write profiles through this crate, so there is one format.

use exo_control::{Config, ConfigError};
use std::path::{Path, PathBuf};

/// Why a profile could not be used.
#[derive(Debug, thiserror::Error)]
pub enum ProfileError {
    /// The file could not be read.
    #[error("cannot read profile {path}: {source}")]
    Read {
        /// The profile's path.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The TOML is malformed or names an unknown field.
    #[error("profile {origin} is not valid TOML for exo's Config: {message}")]
    Parse {
        /// Where the text came from (a path or `<string>`).
        origin: String,
        /// The parser's message, with line and column.
        message: String,
    },
    /// The values parse but are out of range or inconsistent.
    #[error("profile {origin} has a bad value: {error:?}")]
    Invalid {
        /// Where the text came from.
        origin: String,
        /// The first rule the configuration breaks.
        error: ConfigError,
    },
}

/// Parses and validates a profile from TOML text; `origin` names it in errors.
pub fn from_toml_str(text: &str, origin: &str) -> Result<Config, ProfileError> {
    let config: Config = toml::from_str(text).map_err(|e| ProfileError::Parse {
        origin: origin.to_owned(),
        message: e.to_string(),
    })?;
    config.validate().map_err(|error| ProfileError::Invalid {
        origin: origin.to_owned(),
        error,
    })?;
    Ok(config)
}

/// Reads, parses and validates a profile file.
pub fn load(path: &Path) -> Result<Config, ProfileError> {
    let text = std::fs::read_to_string(path).map_err(|source| ProfileError::Read {
        path: path.to_owned(),
        source,
    })?;
    from_toml_str(&text, &path.display().to_string())
}

/// Writes a configuration as profile TOML (every field, so the file documents the defaults).
pub fn to_toml_string(config: &Config) -> String {
    // Config is plain data of numbers, arrays and tables: serialising it cannot fail.
    toml::to_string_pretty(config).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_profile_round_trips() {
        let text = to_toml_string(&Config::default());
        let back = from_toml_str(&text, "<default>").expect("default profile is valid");
        assert_eq!(back, Config::default());
    }

    #[test]
    fn an_empty_profile_is_the_seed_defaults() {
        assert_eq!(
            from_toml_str("", "<empty>").expect("valid"),
            Config::default()
        );
    }

    #[test]
    fn malformed_and_unknown_fields_are_clear_errors() {
        let e = from_toml_str("sensors = 3", "x.toml").unwrap_err();
        assert!(matches!(e, ProfileError::Parse { .. }), "{e}");
        let e = from_toml_str("no_such_section = 1", "x.toml").unwrap_err();
        assert!(e.to_string().contains("x.toml"), "{e}");
    }
}
