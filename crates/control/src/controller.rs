//! The controller: the one entry point called every tick.

use crate::config::{Config, ConfigError};
use exo_frames::{DiagnosticsFrame, SensorFrame, TorqueFrame};

/// The exo controller for both legs.
#[derive(Clone, Debug)]
pub struct Controller {
    config: Config,
    tick: u64,
    diagnostics: DiagnosticsFrame,
}

impl Controller {
    /// Builds a controller from a configuration, which is validated first.
    pub fn new(config: &Config) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(Self {
            config: *config,
            tick: 0,
            diagnostics: DiagnosticsFrame::default(),
        })
    }

    /// One 1 ms tick: reads a sensor frame, returns the torque frame to command.
    pub fn step(&mut self, sensors: &SensorFrame) -> TorqueFrame {
        self.tick = self.tick.wrapping_add(1);
        let _ = &self.config;
        self.diagnostics.seq = sensors.seq;
        self.diagnostics.tick = self.tick;
        TorqueFrame {
            seq: sensors.seq,
            tick: self.tick,
            ..TorqueFrame::default()
        }
    }

    /// The internals of the last tick.
    pub fn diagnostics(&self) -> &DiagnosticsFrame {
        &self.diagnostics
    }
}
