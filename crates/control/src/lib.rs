//! The exo controller: one `Controller::step` per 1 ms tick, the same code on the Cortex-M4F and
//! on the host.
//!
//! `no_std`, no heap, no `unsafe`, and no panic on any input: every value off the wire is
//! validated, and every configuration is checked once by [`Config::validate`] before a
//! [`Controller`] exists. Time is counted in ticks, never read from a clock.
//!
//! Floating point is `f32` (the Cortex-M4F FPU is single precision) and every transcendental
//! function goes through `libm`, so host and MCU compute bit-identical results.
#![no_std]
#![deny(unsafe_code)]

pub mod compensation;
pub mod config;
mod controller;
pub mod debounce;
pub mod derived;
pub mod gait;
pub mod input;
pub mod monitor;
pub mod param_change;
pub mod phase;
pub mod plausibility;
pub mod ramp;
pub mod safety;
pub mod sequence;
pub mod support;

pub use config::{Config, ConfigError};
pub use controller::Controller;
pub use exo_frames as frames;

/// The fixed control period, s (1 kHz).
pub const DT: f32 = 0.001;
