//! Emulated inertia compensation, seed 002 eq (11) and Fig. 10.
//!
//! The acceleration estimate goes through the low-pass `H_lo` (default 4th-order Butterworth at
//! 4 Hz, two sections) and is multiplied by the negative gain `I_c`. In our torque convention
//! (torque positive in the positive-angle direction) the compensator torque is
//! `τ_ic = −I_c · H_lo(θ̈)`: for `I_c < 0` it pushes along the acceleration, so the wearer feels
//! the load inertia reduced by `|I_c|` below the filter's cutoff (eq (12): `H_i` adds to the load
//! impedance `Z_L`). Seed 002 eq (11) is the first-order version of the same filter.

use super::biquad::Cascade;
use super::config::InertiaConfig;

/// The compensator state of one joint.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct InertiaCompensator {
    lowpass: Cascade<2>,
    filtered: f32,
}

impl InertiaCompensator {
    /// One tick: returns `(H_lo(θ̈), τ_ic)`.
    pub fn step(&mut self, c: &InertiaConfig, acceleration: f32) -> (f32, f32) {
        self.filtered = self.lowpass.step(&c.sos, acceleration);
        (self.filtered, -c.gain * self.filtered)
    }

    /// Last filtered acceleration, rad/s².
    pub fn filtered(&self) -> f32 {
        self.filtered
    }

    /// True if every state is finite.
    pub fn is_finite(&self) -> bool {
        self.filtered.is_finite() && self.lowpass.is_finite()
    }
}
