//! Velocity and acceleration by smoothed differences (Lee & Sankai 2005 §2.2: "angular acceleration and
//! angular velocity were calculated from the smoothed difference values of angle data").
//!
//! velocity = LP(Δθ / dt), acceleration = LP(Δv / dt), each LP one second-order section
//! (default 2nd-order Butterworth at 25 Hz, ≈ 9 ms group delay at low frequency). Where a velocity
//! sensor exists its reading replaces the first stage. After a gap (invalid input) the difference
//! restarts from the next angle instead of dividing a multi-tick step by one tick.

use super::biquad::{Biquad, Sos};
use crate::DT;

/// The smoothed-difference estimator of one joint.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DifferenceEstimator {
    /// The last tick's angle, while the differences run (not after a gap or at the start).
    last_angle: Option<f32>,
    /// Whether `velocity` is the last tick's estimate, from which the acceleration differences
    /// (not after a gap or at the start).
    velocity_fresh: bool,
    velocity_lp: Biquad,
    acceleration_lp: Biquad,
    velocity: f32,
    acceleration: f32,
}

impl DifferenceEstimator {
    /// One tick with a valid angle (and the measured velocity, if any). Returns
    /// `(velocity, acceleration)`.
    pub fn step(
        &mut self,
        velocity_sos: &Sos,
        acceleration_sos: &Sos,
        angle: f32,
        measured_velocity: Option<f32>,
    ) -> (f32, f32) {
        let velocity = match (measured_velocity, self.last_angle) {
            (Some(v), _) => v,
            (None, Some(last)) => self.velocity_lp.step(velocity_sos, (angle - last) / DT),
            // First sample: no difference yet; hold the last estimate.
            (None, None) => self.velocity,
        };
        if self.velocity_fresh {
            self.acceleration = self
                .acceleration_lp
                .step(acceleration_sos, (velocity - self.velocity) / DT);
        }
        self.velocity_fresh = measured_velocity.is_some() || self.last_angle.is_some();
        self.last_angle = Some(angle);
        self.velocity = velocity;
        (self.velocity, self.acceleration)
    }

    /// The input was invalid this tick: keep the filters and estimates, restart the differences.
    pub fn skip(&mut self) {
        self.last_angle = None;
        self.velocity_fresh = false;
    }

    /// Last velocity estimate, rad/s.
    pub fn velocity(&self) -> f32 {
        self.velocity
    }

    /// Last acceleration estimate, rad/s².
    pub fn acceleration(&self) -> f32 {
        self.acceleration
    }

    /// True if every state is finite.
    pub fn is_finite(&self) -> bool {
        self.velocity.is_finite()
            && self.acceleration.is_finite()
            && self.velocity_lp.is_finite()
            && self.acceleration_lp.is_finite()
    }

    /// The sum of every state [`Self::is_finite`] checks: finite only if each of them is (an
    /// infinite or NaN term makes the sum infinite or NaN), so one comparison clears the
    /// common case; a non-finite sum may still be an overflow of finite states.
    pub fn state_sum(&self) -> f32 {
        self.velocity
            + self.acceleration
            + self.velocity_lp.state_sum()
            + self.acceleration_lp.state_sum()
    }
}
