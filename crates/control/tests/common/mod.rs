//! Shared helpers of the controller's integration tests: a rig that numbers frames and keeps
//! the history of outputs, and frame builders in the conventions of `docs/conventions.md`.
#![allow(dead_code)]

pub mod wearer;

use exo_control::frames::{DiagnosticsFrame, Leg, Phase, SensorFrame, TorqueFrame};
use exo_control::{Config, Controller};

/// A controller fed frames with consecutive `seq`, starting at 1.
#[derive(Debug)]
pub struct Rig {
    pub controller: Controller,
    pub seq: u64,
}

impl Rig {
    pub fn new(config: &Config) -> Self {
        Self {
            controller: Controller::new(config).expect("valid config"),
            seq: 0,
        }
    }

    pub fn default_config() -> Self {
        Self::new(&Config::default())
    }

    /// Steps one frame (its seq and tick are set here); returns the torque frame.
    pub fn step(&mut self, frame: &SensorFrame) -> TorqueFrame {
        self.seq += 1;
        let mut f = *frame;
        f.seq = self.seq;
        f.tick = self.seq;
        self.controller.step(&f)
    }

    /// Steps `n` copies of a frame; returns the last output.
    pub fn run(&mut self, n: usize, frame: &SensorFrame) -> TorqueFrame {
        let mut out = TorqueFrame::default();
        for _ in 0..n {
            out = self.step(frame);
        }
        out
    }

    pub fn diag(&self) -> &DiagnosticsFrame {
        self.controller.diagnostics()
    }

    /// The controller's tick of the last step (= the number of ticks so far).
    pub fn tick(&self) -> u64 {
        self.controller.tick()
    }
}

/// Phase of a leg in a torque frame.
pub fn phase(out: &TorqueFrame, leg: Leg) -> Phase {
    Phase::from_code(out.phase[leg as usize]).expect("valid phase code")
}

/// The envelope's rate rule for one joint, torque `last` then `t`: a change of at most
/// `allowed` (one tick's rate-limit step and the caller's rounding slack), or the one faster
/// change the envelope makes, an extension torque dropping to the extension cap (H-EXT-1),
/// where `capped` says how the caller knows the cap acts.
pub fn within_rate(last: f32, t: f32, allowed: f32, capped: bool) -> bool {
    (t - last).abs() <= allowed || (capped && last < t && t <= 0.0)
}

/// A frame with the given task, angles and FRF (heel, toe) per foot: the one synthetic frame
/// builder, `exo_runtime::synthetic`.
#[allow(unused_imports)] // not every test binary builds frames
pub use exo_runtime::synthetic::frame;
