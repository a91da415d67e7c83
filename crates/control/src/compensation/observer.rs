//! Steady-state Kalman state observer (Aguirre-Ollinger et al. 2010 §7.1, Fig. 10: "a state observer with a Kalman
//! filter computes an estimate of the full feedback state").
//!
//! Plant `x⁺ = A x + B u`, `x = [θ, θ̇]`, measurement `y = C x` with `C = [1 0]` (encoder angle)
//! or `C = I` (angle and a velocity sensor). Each tick, in the a-priori / a-posteriori form:
//!
//! ```text
//! x⁻ = A x̂ + B u_prev          (prediction with the torque commanded last tick)
//! x̂  = x⁻ + L (y − C x⁻)       (measurement update, L = P⁻ Cᵀ (C P⁻ Cᵀ + R)⁻¹)
//! ```
//!
//! `L` is the steady-state gain of `exo design kalman` (`docs/control/models/kalman_knee*.toml`):
//! nothing is solved here.

use super::config::ObserverConfig;

/// The observer state of one joint.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct KalmanObserver {
    x: [f32; 2],
    primed: bool,
    acceleration: f32,
}

impl KalmanObserver {
    /// One tick with a valid angle; `velocity` is the measured velocity if a sensor gives it,
    /// `seed_velocity` the velocity to start from on the first tick (the difference estimate).
    pub fn step(
        &mut self,
        c: &ObserverConfig,
        u_prev: f32,
        angle: f32,
        velocity: Option<f32>,
        seed_velocity: f32,
    ) -> [f32; 2] {
        if !self.primed {
            self.x = [angle, velocity.unwrap_or(seed_velocity)];
            self.primed = true;
            self.acceleration = 0.0;
            return self.x;
        }
        let [x0, x1] = self.x;
        let p0 = c.a[0][0] * x0 + c.a[0][1] * x1 + c.b[0] * u_prev;
        let p1 = c.a[1][0] * x0 + c.a[1][1] * x1 + c.b[1] * u_prev;
        let e0 = angle - p0;
        self.x = match velocity {
            Some(v) => {
                let e1 = v - p1;
                let l = &c.gain_angle_velocity;
                [
                    p0 + l[0][0] * e0 + l[0][1] * e1,
                    p1 + l[1][0] * e0 + l[1][1] * e1,
                ]
            }
            None => [p0 + c.gain_angle[0] * e0, p1 + c.gain_angle[1] * e0],
        };
        // The backward difference from the last estimate, `x1`.
        self.acceleration = (self.x[1] - x1) / crate::DT;
        self.x
    }

    /// The input was invalid: keep the estimate for display, restart from the next measurement.
    pub fn skip(&mut self) {
        self.primed = false;
        self.acceleration = 0.0;
    }

    /// `[θ̂, θ̂̇]`.
    pub fn state(&self) -> [f32; 2] {
        self.x
    }

    /// Backward difference of the estimated velocity, rad/s² (the inertia compensator's input
    /// when it uses the observer; its 4 Hz low-pass does the smoothing).
    pub fn acceleration(&self) -> f32 {
        self.acceleration
    }

    /// True if every state is finite.
    pub fn is_finite(&self) -> bool {
        self.x.iter().all(|v| v.is_finite()) && self.acceleration.is_finite()
    }

    /// The sum of every state [`Self::is_finite`] checks: finite only if each of them is (an
    /// infinite or NaN term makes the sum infinite or NaN), so one comparison clears the
    /// common case; a non-finite sum may still be an overflow of finite states.
    pub fn state_sum(&self) -> f32 {
        self.x[0] + self.x[1] + self.acceleration
    }
}
