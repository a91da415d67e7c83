//! Joint-level compensation: velocity/acceleration estimation, virtual impedance compensation
//! (seed 000 eq (10)), admittance control with an LQ tracker and Kalman observer, and emulated
//! inertia compensation (seed 002).

/// Compensation parameters (produced off-line by exo-design).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct CompensationConfig {}

/// A compensation parameter that is out of range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CompensationConfigError {}

impl CompensationConfig {
    /// Checks every value.
    pub fn validate(&self) -> Result<(), CompensationConfigError> {
        Ok(())
    }
}
