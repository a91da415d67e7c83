//! Controller configuration: plain data, seed values by default, validated once.

use crate::compensation::{CompensationConfig, CompensationConfigError};
use exo_frames::SensorLimits;

/// Everything the controller needs to know, as plain data.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct Config {
    /// Sensor ranges beyond which a reading is invalid.
    pub sensors: SensorLimits,
    /// Joint-level compensation (impedance, admittance, inertia compensation).
    pub compensation: CompensationConfig,
}

/// A configuration value that is out of range or inconsistent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ConfigError {
    /// A compensation parameter is bad.
    Compensation(CompensationConfigError),
}

impl Config {
    /// Checks every value; a [`crate::Controller`] is only built from a valid configuration.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.compensation
            .validate()
            .map_err(ConfigError::Compensation)
    }
}
