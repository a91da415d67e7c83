//! The wearer's muscles: per joint a pair of torque generators (Anderson et al. 2007's form),
//! each with first-order activation dynamics, plus the joint's passive tissue.
//!
//! - **Activation dynamics** (Zajac 1989; Thelen 2003 eq (1)–(2)): `da/dt = (u − a) / τ`, with
//!   `τ = τ_act (0.5 + 1.5 a)` while activating and `τ_deact / (0.5 + 1.5 a)` while
//!   deactivating, τ_act = 10 ms and τ_deact = 40 ms. `a ∈ [0, 1]` is what `/truth` logs as the
//!   muscle activation: the quantity Kawamoto & Sankai 2005 eq (1) estimate from calibrated EMG
//!   ("a quantitative value related to the joint torque generated during isometric contraction").
//! - **Torque–angle–velocity capacity** (Anderson, Madigan & Nussbaum 2007, *J. Biomech.*
//!   40:3105): `T_max(θ, ω) = T0 · cos(C2 (θ − θ_opt)) · f_v(ω)`, a cosine torque–angle relation
//!   times a Hill-type torque–velocity relation: concentric `f_v = (1 − v/v_max) / (1 + v/(k v_max))`
//!   with Hill's curvature k = 0.25 (Hill 1938), eccentric rising hyperbolically to 1.3× isometric
//!   (voluntary eccentric strength is 1.1–1.4× isometric, not the 1.8× of isolated muscle).
//!   The muscle's torque is `a · T_max`.
//! - **Passive tissue**: a weak linear stiffness about a relaxed angle, exponential stiffening
//!   near the ends of the range (the form of Davy & Audu 1987 and Riener & Edrich 1999), and
//!   viscous damping.
//!
//! The numbers are in `WearerSpec::healthy` and docs/simulator.md with their sources.

use crate::body::{DT, WJ};

/// One muscle group acting on one joint in one direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MuscleSpec {
    /// Peak isometric torque T0, N m.
    pub peak: f32,
    /// Joint angle of the peak, rad (conventions.md signs).
    pub optimal_angle: f32,
    /// Width C2 of the torque–angle cosine, 1/rad.
    pub width: f32,
    /// Joint velocity at which the concentric torque vanishes, rad/s.
    pub max_velocity: f32,
}

/// Hill's curvature a/F0 of the concentric torque–velocity relation (Hill 1938).
const HILL_K: f32 = 0.25;
/// Eccentric plateau of voluntary torque, × isometric.
const ECCENTRIC: f32 = 1.3;
/// Floor of the torque–angle relation (a muscle at the end of its range still pulls a little).
const MIN_LENGTH_FACTOR: f32 = 0.1;

impl MuscleSpec {
    /// Torque capacity at full activation, N m (≥ 0), for a joint at `angle` moving at
    /// `shortening` rad/s in the muscle's own direction (positive = concentric).
    pub fn capacity(&self, angle: f32, shortening: f32) -> f32 {
        let fl = (self.width * (angle - self.optimal_angle))
            .cos()
            .max(MIN_LENGTH_FACTOR);
        let v = shortening / self.max_velocity;
        let fv = if v >= 0.0 {
            ((1.0 - v) / (1.0 + v / HILL_K)).max(0.0)
        } else {
            // Lengthening: continuous with the concentric branch at 0 with twice its slope
            // (Katz 1939), saturating at the eccentric plateau.
            let u = -v;
            let c = (ECCENTRIC - 1.0) * HILL_K / (2.0 * (1.0 + HILL_K));
            1.0 + (ECCENTRIC - 1.0) * u / (u + c)
        };
        self.peak * fl * fv
    }
}

/// Activation time constants, s (Thelen 2003; the 10–40 ms range of Zajac 1989).
pub const TAU_ACTIVATION: f32 = 0.010;
/// Deactivation time constant, s.
pub const TAU_DEACTIVATION: f32 = 0.040;

/// One step of first-order activation dynamics (Thelen 2003 eq (1)–(2)), exact for the step's
/// time constant: `a ← a + (u − a)(1 − e^{−dt/τ})`.
pub fn activate(a: f32, u: f32, dt: f32) -> f32 {
    let u = u.clamp(0.0, 1.0);
    let tau = if u > a {
        TAU_ACTIVATION * (0.5 + 1.5 * a)
    } else {
        TAU_DEACTIVATION / (0.5 + 1.5 * a)
    };
    (a + (u - a) * (1.0 - (-dt / tau).exp())).clamp(0.0, 1.0)
}

/// Passive properties of one joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PassiveSpec {
    /// Linear stiffness about the relaxed angle, N m/rad.
    pub stiffness: f32,
    /// Relaxed angle, rad.
    pub rest: f32,
    /// Viscous damping, N m s/rad.
    pub damping: f32,
    /// Where the exponential stiffening starts at the low and the high end of the range, rad.
    pub range: [f32; 2],
    /// Moment at the start of the stiffening, N m.
    pub limit_moment: f32,
    /// Its exponential rate, 1/rad.
    pub limit_rate: f32,
}

impl PassiveSpec {
    /// The passive joint moment, N m.
    pub fn torque(&self, angle: f32, velocity: f32) -> f32 {
        let low = self.limit_moment * (-self.limit_rate * (angle - self.range[0])).exp();
        let high = self.limit_moment * (-self.limit_rate * (self.range[1] - angle)).exp();
        // The exponentials are capped so that a joint pushed far past its range by a fault
        // does not produce an unbounded (non-finite) moment.
        (-self.stiffness * (angle - self.rest) + low.min(500.0)
            - high.min(500.0)
            - self.damping * velocity)
            .clamp(-600.0, 600.0)
    }
}

/// The muscles of all [`WJ`] joints: for each a muscle pulling in the positive-angle direction
/// (hip and knee flexors, ankle dorsiflexors) and one pulling in the negative (extensors,
/// plantarflexors), and their activations.
#[derive(Clone, Debug, PartialEq)]
pub struct Muscles {
    /// Positive-direction muscle of each joint.
    pub positive: [MuscleSpec; WJ],
    /// Negative-direction muscle of each joint.
    pub negative: [MuscleSpec; WJ],
    /// Strength scale of each joint (1 = healthy).
    pub strength: [f32; WJ],
    /// Activation of the positive and negative muscle of each joint.
    pub activation: [[f32; 2]; WJ],
}

/// What the muscles produced in one step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MuscleOutput {
    /// Net muscle torque per joint, N m.
    pub torque: [f32; WJ],
    /// Activation of the positive and negative muscle of each joint, after this step.
    pub activation: [[f32; 2]; WJ],
    /// Whether either muscle of a joint was asked for more than its capacity.
    pub saturated: [bool; WJ],
}

impl Muscles {
    /// Muscles at rest (activation `tone` everywhere).
    pub fn new(
        positive: [MuscleSpec; WJ],
        negative: [MuscleSpec; WJ],
        strength: [f32; WJ],
        tone: f32,
    ) -> Self {
        Self {
            positive,
            negative,
            strength,
            activation: [[tone; 2]; WJ],
        }
    }

    /// Capacities of the positive and negative muscle of joint `k`, N m.
    pub fn capacity(&self, k: usize, angle: f32, velocity: f32) -> [f32; 2] {
        let s = self.strength[k].max(0.0);
        [
            s * self.positive[k].capacity(angle, velocity),
            s * self.negative[k].capacity(angle, -velocity),
        ]
    }

    /// One step: the neural drive asks for `desired` net torque per joint with a baseline
    /// co-contraction `cocontraction` (0–1); the excitations follow from the capacities, the
    /// activations from the excitations through the activation dynamics, the torque from the
    /// activations.
    pub fn step(
        &mut self,
        desired: &[f32; WJ],
        cocontraction: &[f32; WJ],
        angle: &[f32; WJ],
        velocity: &[f32; WJ],
    ) -> MuscleOutput {
        let mut out = MuscleOutput::default();
        for k in 0..WJ {
            let cap = self.capacity(k, angle[k], velocity[k]);
            let want = if desired[k].is_finite() {
                desired[k]
            } else {
                0.0
            };
            let c = cocontraction[k].clamp(0.0, 1.0);
            let need = [want.max(0.0), (-want).max(0.0)];
            for m in 0..2 {
                let u = if cap[m] > 1e-6 { need[m] / cap[m] } else { 1.0 } + c;
                out.saturated[k] |= u > 1.0;
                self.activation[k][m] = activate(self.activation[k][m], u, DT);
            }
            out.torque[k] = self.activation[k][0] * cap[0] - self.activation[k][1] * cap[1];
        }
        out.activation = self.activation;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn knee_extensors() -> MuscleSpec {
        MuscleSpec {
            peak: 260.0,
            optimal_angle: 1.1,
            width: 0.8,
            max_velocity: 16.0,
        }
    }

    #[test]
    fn the_capacity_peaks_at_the_optimal_angle_and_falls_with_shortening_speed() {
        let m = knee_extensors();
        assert_eq!(m.capacity(1.1, 0.0), 260.0);
        assert!(m.capacity(0.2, 0.0) < m.capacity(1.1, 0.0));
        // Hill: at a quarter of v_max the concentric torque is (0.75)/(2) = 37.5 % of isometric.
        assert!((m.capacity(1.1, 4.0) / 260.0 - 0.375).abs() < 1e-4);
        assert_eq!(m.capacity(1.1, 16.0), 0.0);
        // Eccentric: above isometric, below the 1.3 plateau.
        let e = m.capacity(1.1, -4.0) / 260.0;
        assert!(e > 1.0 && e < ECCENTRIC, "{e}");
    }

    #[test]
    fn activation_rises_with_a_10_ms_and_falls_with_a_40_ms_time_constant() {
        // From rest, a full excitation: the time constant at a = 0 is 0.5 × 10 ms = 5 ms, and it
        // lengthens as a rises; 63 % is reached within 10–20 ms.
        let mut a = 0.0;
        let mut t63 = None;
        for k in 1..=200 {
            a = activate(a, 1.0, 0.001);
            if t63.is_none() && a >= 0.632 {
                t63 = Some(k);
            }
        }
        let t63 = t63.unwrap();
        assert!((5..=20).contains(&t63), "rise to 63 % in {t63} ms");
        // Switching off from full activation: τ = 40 ms / 2 = 20 ms at a = 1, longer as a falls.
        let mut t37 = None;
        for k in 1..=400 {
            a = activate(a, 0.0, 0.001);
            if t37.is_none() && a <= 0.368 {
                t37 = Some(k);
            }
        }
        let t37 = t37.unwrap();
        assert!((20..=60).contains(&t37), "fall to 37 % in {t37} ms");
    }

    #[test]
    fn the_muscles_deliver_the_asked_torque_after_their_activation_delay() {
        let spec = [knee_extensors(); WJ];
        let mut m = Muscles::new(spec, spec, [1.0; WJ], 0.0);
        let want = [50.0; WJ];
        let mut out = MuscleOutput::default();
        for _ in 0..200 {
            out = m.step(&want, &[0.0; WJ], &[1.1; WJ], &[0.0; WJ]);
        }
        assert!((out.torque[0] - 50.0).abs() < 0.5, "{:?}", out.torque);
        assert!((out.activation[0][0] - 50.0 / 260.0).abs() < 1e-3);
        assert_eq!(out.activation[0][1], 0.0);
        // Asking for more than the muscle can give saturates it at full activation.
        for _ in 0..200 {
            out = m.step(&[1000.0; WJ], &[0.0; WJ], &[1.1; WJ], &[0.0; WJ]);
        }
        assert!(out.saturated[0] && (out.torque[0] - 260.0).abs() < 1.0);
    }
}
