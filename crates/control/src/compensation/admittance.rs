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
            let clamped = n0.clamp(x[0] - lim, x[0] + lim);
            // A slipping model moves with the joint, so its velocity cannot run away either.
            self.reference = if clamped == n0 {
                [n0, n1]
            } else {
                [clamped, x[1]]
            };
            let z = self.integral + DT * x[0] - dxi_ref;
            self.integral = z.clamp(-c.integral_limit, c.integral_limit);
        }
        let k = &c.lq_gain;
        let e0 = x[0] - self.reference[0];
        let e1 = x[1] - self.reference[1];
        let u = -(k[0] * e0 + k[1] * e1 + k[2] * self.integral);
        TrackerOutput {
            torque: u.clamp(-c.torque_limit, c.torque_limit),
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
