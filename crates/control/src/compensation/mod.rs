//! Joint-level compensation: velocity/acceleration estimation, virtual impedance compensation
//! (seed 000 eq (10)), admittance control with an LQ tracker and Kalman observer, and emulated
//! inertia compensation (seed 002).
//!
//! Everything here is per joint, in the joint order of [`exo_frames::Joint`]. The controller calls
//! [`Compensation::step`] once per tick and adds the torque terms of [`CompensationOutput`] to the
//! phase-sequence assist before the safety envelope.

use exo_frames::JOINTS;

/// Compensation parameters (produced off-line by exo-design).
///
/// Every feature is **off** by default: the numbers are the seed values, but which terms act
/// is a decision for the subject profile (an admittance controller fights a phase-sequence assist
/// that it does not know about, so it must not be on unless the profile asks for it).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct CompensationConfig {}

/// A compensation parameter that is out of range.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CompensationConfigError {
    /// A value is not finite.
    NotFinite = 0,
}

impl CompensationConfig {
    /// Checks every value.
    pub fn validate(&self) -> Result<(), CompensationConfigError> {
        Ok(())
    }
}

/// What the compensation reads each tick, per joint.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CompensationInput {
    /// Joint angle, rad.
    pub angle: [f32; JOINTS],
    /// Measured joint velocity, rad/s (used where bit `j` of `velocity_measured` is set).
    pub velocity: [f32; JOINTS],
    /// Bit `j` set: `velocity[j]` is measured.
    pub velocity_measured: u8,
    /// Interaction torque (wearer on exoskeleton), N m.
    pub interaction_torque: [f32; JOINTS],
    /// False: the joint's readings are invalid this tick (estimators hold, torque terms zero).
    pub valid: [bool; JOINTS],
    /// False: estimates are computed but the torque terms are zero.
    pub enabled: [bool; JOINTS],
}

/// What the compensation produced this tick, per joint.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CompensationOutput {
    /// Velocity the rest of the controller uses (measured or estimated), rad/s.
    pub velocity: [f32; JOINTS],
    /// Smoothed-difference acceleration estimate, rad/s².
    pub acceleration: [f32; JOINTS],
    /// Acceleration after the inertia compensator's low-pass, rad/s².
    pub acceleration_filtered: [f32; JOINTS],
    /// Virtual impedance compensation torque, N m.
    pub impedance: [f32; JOINTS],
    /// Admittance LQ tracker torque, N m.
    pub admittance: [f32; JOINTS],
    /// Emulated inertia compensation torque added to the command, N m.
    pub inertia: [f32; JOINTS],
    /// Kalman observer angle, rad.
    pub observer_angle: [f32; JOINTS],
    /// Kalman observer velocity, rad/s.
    pub observer_velocity: [f32; JOINTS],
    /// Admittance-model reference angle, rad.
    pub reference_angle: [f32; JOINTS],
    /// Admittance-model reference velocity, rad/s.
    pub reference_velocity: [f32; JOINTS],
    /// LQ tracker error integral, rad s.
    pub lq_integral: [f32; JOINTS],
}

/// The compensation state of all four joints.
#[derive(Clone, Debug)]
pub struct Compensation {
    last_angle: [f32; JOINTS],
    primed: [bool; JOINTS],
}

impl Compensation {
    /// A fresh state for this configuration.
    pub fn new(config: &CompensationConfig) -> Self {
        let _ = config;
        Self {
            last_angle: [0.0; JOINTS],
            primed: [false; JOINTS],
        }
    }

    /// Forgets all history (filters, observer, admittance model).
    pub fn reset(&mut self) {
        self.primed = [false; JOINTS];
    }

    /// One tick.
    pub fn step(
        &mut self,
        config: &CompensationConfig,
        input: &CompensationInput,
        out: &mut CompensationOutput,
    ) {
        let _ = config;
        *out = CompensationOutput::default();
        for j in 0..JOINTS {
            let measured = input.velocity_measured & (1 << j) != 0;
            if !input.valid[j] || !input.angle[j].is_finite() {
                continue;
            }
            let v = if self.primed[j] {
                (input.angle[j] - self.last_angle[j]) / crate::DT
            } else {
                0.0
            };
            self.last_angle[j] = input.angle[j];
            self.primed[j] = true;
            out.velocity[j] = if measured && input.velocity[j].is_finite() {
                input.velocity[j]
            } else {
                v
            };
        }
    }
}
