//! Subject profiles: a TOML file holding a controller [`Config`] (any section or field left
//! out keeps its default). The host controller, the simulator, `exo design calibrate` and
//! the firmware build all read and write profiles through this crate, so there is one format.
//!
//! The defaults a profile leaves out are those of its wearer: a profile that gives
//! `wearer.body_mass` starts from [`Config::for_body_mass`] (the load-level FRF thresholds
//! scaled to that body weight), and the fields it gives explicitly override those.

use exo_control::config::params::{self, PathError};
use exo_control::frames::ParamValue;
use exo_control::{Config, ConfigError};
use std::path::{Path, PathBuf};

pub mod rust_literal;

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
    #[error("profile {origin}: {error}")]
    Invalid {
        /// Where the text came from.
        origin: String,
        /// The first rule the configuration breaks.
        error: ConfigError,
    },
}

/// Why a `PATH=VALUE` override could not be applied.
#[derive(Debug, thiserror::Error)]
pub enum OverrideError {
    /// Not of the form `PATH=VALUE`.
    #[error("{text:?} is not PATH=VALUE (e.g. walk.hip_assist=12)")]
    Syntax {
        /// What was given.
        text: String,
    },
    /// The value is neither `true`/`false` nor a number.
    #[error("{path} = {value:?}: not a number, true or false")]
    Value {
        /// The field's path.
        path: String,
        /// The value as given.
        value: String,
    },
    /// The path names no settable field, or the value does not fit it.
    #[error("{path}: {error}")]
    Path {
        /// The field's path.
        path: String,
        /// What is wrong with it.
        error: PathError,
    },
    /// The overrides apply, but the resulting configuration breaks a rule.
    #[error("with {overrides}: {error}")]
    Invalid {
        /// The overrides, as given.
        overrides: String,
        /// The first rule the configuration breaks.
        error: ConfigError,
    },
}

/// Splits `PATH=VALUE` into the path and the parsed value.
pub fn parse_override(text: &str) -> Result<(String, ParamValue), OverrideError> {
    let (path, value) = text
        .split_once('=')
        .map(|(p, v)| (p.trim(), v.trim()))
        .filter(|(p, v)| !p.is_empty() && !v.is_empty())
        .ok_or_else(|| OverrideError::Syntax {
            text: text.to_owned(),
        })?;
    let parsed = ParamValue::parse(value).ok_or_else(|| OverrideError::Value {
        path: path.to_owned(),
        value: value.to_owned(),
    })?;
    Ok((path.to_owned(), parsed))
}

/// Applies `path = value` overrides to a profile's configuration, all of them or none, and
/// validates the result as a whole (some rules couple fields). This is how `exo sim --set` and
/// `exo sweep --param` change a profile without editing its file.
pub fn with_overrides(
    config: &Config,
    overrides: &[(String, ParamValue)],
) -> Result<Config, OverrideError> {
    let mut changed = *config;
    for (path, value) in overrides {
        params::set(&mut changed, path, *value).map_err(|error| OverrideError::Path {
            path: path.clone(),
            error,
        })?;
    }
    changed.validate().map_err(|error| OverrideError::Invalid {
        overrides: overrides
            .iter()
            .map(|(p, v)| format!("{p}={v}"))
            .collect::<Vec<_>>()
            .join(" "),
        error,
    })?;
    Ok(changed)
}

/// Parses and validates a profile from TOML text; `origin` names it in errors.
pub fn from_toml_str(text: &str, origin: &str) -> Result<Config, ProfileError> {
    let parse_error = |message: String| ProfileError::Parse {
        origin: origin.to_owned(),
        message,
    };
    let given: toml::Table = toml::from_str(text).map_err(|e| parse_error(e.to_string()))?;
    // The defaults of this wearer, then what the profile gives on top of them.
    let body_mass = given
        .get("wearer")
        .and_then(|w| w.get("body_mass"))
        .and_then(|m| m.as_float().or_else(|| m.as_integer().map(|i| i as f64)));
    let base = match body_mass {
        Some(m) => Config::for_body_mass(m as f32),
        None => Config::default(),
    };
    let mut merged = toml::Table::try_from(base).map_err(|e| parse_error(e.to_string()))?;
    overlay(&mut merged, given);
    let config: Config = merged
        .try_into()
        .map_err(|e: toml::de::Error| parse_error(e.to_string()))?;
    config.validate().map_err(|error| ProfileError::Invalid {
        origin: origin.to_owned(),
        error,
    })?;
    Ok(config)
}

/// Writes every key of `over` into `base`, recursing into tables, so a profile that gives one
/// field of a section keeps the base's other fields. Keys `base` does not have are kept too,
/// so that deserialising reports them as unknown fields.
fn overlay(base: &mut toml::Table, over: toml::Table) {
    for (key, value) in over {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => overlay(b, o),
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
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
    fn a_body_mass_scales_the_thresholds_the_profile_leaves_out() {
        let c = from_toml_str(
            "[wearer]\nbody_mass = 52.5\n[walk]\nrear_threshold = 150.0\n",
            "light.toml",
        )
        .expect("valid");
        // 640 N for the 80 kg reference subject is 0.82 body weight; so it is for 52.5 kg.
        assert!((c.walk.front_threshold - 420.0).abs() < 1e-3);
        assert_eq!(c.walk.rear_threshold, 150.0, "given explicitly");
        assert!((c.stand_up.rear_threshold - 39.375).abs() < 1e-3);
        assert!((c.stairs.own_front_threshold - 105.0).abs() < 1e-3);
        assert_eq!(
            c.walk_support.alpha_heel, [50.0; 2],
            "contact thresholds do not scale"
        );
    }

    #[test]
    fn a_bad_value_is_named_with_its_field_and_range() {
        let e = from_toml_str(
            "[safety]\ntorque_limit = [40.0, 40.0, 1e30, 40.0]\n",
            "x.toml",
        )
        .unwrap_err();
        let text = e.to_string();
        assert!(
            text.starts_with("profile x.toml: safety.torque_limit[2] = 1e30 N m"),
            "{text}"
        );
        assert!(text.contains("allowed: (0, 150] N m"), "{text}");
        let e = from_toml_str("[wearer]\nbody_mass = 500\n", "x.toml").unwrap_err();
        assert!(e.to_string().contains("wearer.body_mass = 500 kg"), "{e}");
    }

    #[test]
    fn malformed_and_unknown_fields_are_clear_errors() {
        let e = from_toml_str("sensors = 3", "x.toml").unwrap_err();
        assert!(matches!(e, ProfileError::Parse { .. }), "{e}");
        let e = from_toml_str("no_such_section = 1", "x.toml").unwrap_err();
        assert!(e.to_string().contains("x.toml"), "{e}");
    }
}
