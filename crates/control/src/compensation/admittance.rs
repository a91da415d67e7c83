//! Admittance control, Aguirre-Ollinger et al. 2010 §7.1 and Fig. 10: a virtual admittance model generates the
//! reference state, an LQ tracker with error-integral action makes the joint follow it.
//!
//! Model, eq (15)–(17), `q = [θ, θ̇, ξ]`, `ξ = ∫θ`:
//!
//! ```text
//! q̇ = F q + G τ_net,   F = [[0, 1, 0], [−k̄/Ī, −b̄/Ī, 0], [1, 0, 0]],   G = [0, 1/Ī, 0]ᵀ
//! ```
//!
//! discretised exactly (zero-order hold) at 1 kHz off-line: `q⁺ = Φ q + Γ τ_net` (config
//! `phi`, `gamma`). `τ_net` is the measured interaction torque plus the inertia compensator's
//! torque. The tracker commands `u = −K [θ̂ − θ_ref, θ̂̇ − θ̇_ref, z]` where `z = ξ̂ − ξ_ref` is
//! the error integral (`ξ̂` integrates the observer angle by the rectangle rule of the LQ
//! design model, `ξ_ref` by the model's exact `Φ`/`Γ` third row).
//!
//! Only `ξ_ref`'s increment is ever needed (the model's ξ does not feed back into θ, θ̇), so ξ is
//! never stored as an absolute value and cannot grow without bound in `f32`.
//!
//! Seeding and safety: the model starts from the observer's state when the joint becomes
//! enabled and valid (bumpless start), the error integral is bounded (anti-windup), the
//! reference angle is kept within `tracking_limit` of the estimate (a blocked joint drags the
//! model along instead of winding it up), and the torque is bounded by `torque_limit`.

use super::config::AdmittanceConfig;
use crate::DT;
use crate::safety::{clamp, clamp_or};

/// The admittance model and tracker state of one joint.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AdmittanceTracker {
    reference: [f32; 2],
    integral: f32,
    active: bool,
}

/// What the tracker produced this tick.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrackerOutput {
    /// LQ torque, N m.
    pub torque: f32,
    /// Reference angle, rad.
    pub reference_angle: f32,
    /// Reference velocity, rad/s.
    pub reference_velocity: f32,
    /// Error integral `z`, rad s.
    pub integral: f32,
}

impl AdmittanceTracker {
    /// One tick with the observer estimate `x = [θ̂, θ̂̇]` and the model input `τ_net`.
    pub fn step(&mut self, c: &AdmittanceConfig, x: [f32; 2], tau_net: f32) -> TrackerOutput {
        if !self.active {
            self.reference = x;
            self.integral = 0.0;
            self.active = true;
        } else {
            let [r0, r1] = self.reference;
            let p = &c.phi;
            let g = &c.gamma;
            // ξ_ref increment over this tick; ξ_ref itself enters with Φ[2][2] = 1 (validated).
            let dxi_ref = p[2][0] * r0 + p[2][1] * r1 + g[2] * tau_net;
            let n0 = p[0][0] * r0 + p[0][1] * r1 + g[0] * tau_net;
            let n1 = p[1][0] * r0 + p[1][1] * r1 + g[1] * tau_net;
            let lim = c.tracking_limit;
            // `clamp_or`, not `f32::clamp`: the same value wherever that would not panic, and no
            // panic where it would (bounds that are NaN, from a non-finite estimate, which the
            // compensation's reset guard then clears; the firmware's no-panic proof,
            // firmware/no-panic, found this one). A NaN `n0` stays NaN, as before.
            let clamped = clamp(n0, x[0] - lim, x[0] + lim);
            // A slipping model moves with the joint, so its velocity cannot run away either.
            self.reference = if clamped == n0 {
                [n0, n1]
            } else {
                [clamped, x[1]]
            };
            let z = self.integral + DT * x[0] - dxi_ref;
            self.integral = clamp(z, -c.integral_limit, c.integral_limit);
        }
        let k = &c.lq_gain;
        let e0 = x[0] - self.reference[0];
        let e1 = x[1] - self.reference[1];
        let u = -(k[0] * e0 + k[1] * e1 + k[2] * self.integral);
        TrackerOutput {
            // A NaN torque (only from a non-finite state) is 0, the safe torque.
            torque: clamp_or(u, -c.torque_limit, c.torque_limit, 0.0),
            reference_angle: self.reference[0],
            reference_velocity: self.reference[1],
            integral: self.integral,
        }
    }

    /// Stops tracking: the next [`Self::step`] restarts the model from the estimate.
    pub fn release(&mut self, x: [f32; 2]) {
        self.reference = x;
        self.integral = 0.0;
        self.active = false;
    }

    /// Reference `[θ_ref, θ̇_ref]` (the estimate while released).
    pub fn reference(&self) -> [f32; 2] {
        self.reference
    }

    /// True if every state is finite.
    pub fn is_finite(&self) -> bool {
        self.reference.iter().all(|v| v.is_finite()) && self.integral.is_finite()
    }

    /// The sum of every state [`Self::is_finite`] checks: finite only if each of them is (an
    /// infinite or NaN term makes the sum infinite or NaN), so one comparison clears the
    /// common case; a non-finite sum may still be an overflow of finite states.
    pub fn state_sum(&self) -> f32 {
        self.reference[0] + self.reference[1] + self.integral
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A non-finite estimate (the compensation resets the joint's state after the tick) must
    /// not panic the tick on its way there: with `f32::clamp` the tracking bounds built from a
    /// NaN angle panicked ("min > max, or either was NaN").
    #[test]
    fn a_nan_estimate_gives_the_safe_torque_and_a_state_the_reset_guard_clears() {
        let c = AdmittanceConfig::default();
        let mut t = AdmittanceTracker::default();
        t.step(&c, [0.3, 0.0], 0.0);
        for x in [[f32::NAN, 0.0], [f32::INFINITY, 0.0], [0.3, f32::NAN]] {
            let mut s = t;
            let out = s.step(&c, x, 1.0);
            assert_eq!(out.torque, 0.0, "{x:?}: {out:?}");
            // A non-finite angle leaves the model non-finite (a NaN velocity enters only the
            // torque, which is 0).
            assert!(x[0].is_finite() || !s.is_finite(), "{x:?}: {s:?}");
        }
    }

    /// Where `f32::clamp` did not panic, the tracker is unchanged: the reference held within
    /// `tracking_limit` of the estimate, the integral and the torque within their limits.
    #[test]
    fn the_limits_hold_as_before() {
        let c = AdmittanceConfig::default();
        let mut t = AdmittanceTracker::default();
        t.step(&c, [0.0, 0.0], 0.0);
        let out = t.step(&c, [0.0, 0.0], 1e6);
        assert!((out.reference_angle).abs() <= c.tracking_limit, "{out:?}");
        assert!(out.integral.abs() <= c.integral_limit, "{out:?}");
        assert!(out.torque.abs() <= c.torque_limit, "{out:?}");
        assert_eq!(
            out.reference_angle.abs(),
            c.tracking_limit,
            "the model slipped: {out:?}"
        );
    }
}
