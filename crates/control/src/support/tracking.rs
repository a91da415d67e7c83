//! PD tracking of the reference gait and constant-value control (Suzuki et al. 2007 §4.3, eq (11)–(17)).
//!
//! Per leg, with the diagonal gains of eq (16)–(17) applied joint by joint:
//!
//! `τ = K (C θ_ref − θ) + K̂ (C θ̇_ref − θ̇)`        — eq (11) right leg, eq (12) left leg
//!
//! where `θ_ref`, `θ̇_ref` (eq (15)) come from the phase: in **swing**, the swing segment of the
//! [`crate::gait::GaitTable`] played over `swing_ticks` (0.9 s); in **landing**, the constant
//! last sample of that segment ("constant-value control until heel-on"); in **support** and
//! **standing**, the constant support posture ("the reference angles of all joints are almost
//! zero"). Each phase has its own gains (swing / landing / support), as §4.3 allows. On both
//! feet, the hold's flexion of an upright hip is limited (`limit_standing_hip_flexion`).
//!
//! The paper's `τ` are command voltages; here they are torques in N m, with gains in N m/rad and
//! N m s/rad designed for a damping ratio on the limb inertia ([`crate::config::PdGains`]).
//! `θ̇` is the compensation's velocity estimate (measured where a sensor exists).
//!
//! **Blend**: on entering a phase the reference starts at the previous phase's last reference
//! `r₀` with its velocity `v₀` (at task entry: the measured angle, at rest) and moves onto the
//! new phase's reference `r(t)` as `w r₀ + (1 − w) r(t) + v₀ h(t)`, with
//! `w = 1 − smoothstep(t / T)` and `h = T x (1 − x)²` over the blend time `T` (a cubic Hermite
//! blend); its exact derivative is `θ̇_ref`. The reference thus leaves `r₀` at `v₀` and arrives
//! on `r(t)` at `r(t)`'s velocity, so a change of phase steps neither the `K · Δθ` nor the
//! `K̂ · Δθ̇` term (the velocity gain is far from negligible since the gains are in N m: a step
//! of the table's toe-off velocity, ≈ 5 rad/s at the knee, would be ≈ 75 N m).

use crate::DT;
use crate::config::{Config, PdGains};
use crate::support::intention::Intention;
use exo_frames::{JOINTS, LEGS, Leg, Phase};

/// PD torque and reference of the tick, per joint.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrackingOutput {
    /// Eq (11)–(12) torque per joint, N m.
    pub torque: [f32; JOINTS],
    /// `C θ_ref` (blended) per joint, rad.
    pub reference_angle: [f32; JOINTS],
    /// `C θ̇_ref` (blended) per joint, rad/s.
    pub reference_velocity: [f32; JOINTS],
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct LegTracking {
    phase: Phase,
    /// The reference at the phase's entry, `r₀`, and its velocity `v₀`.
    start: [f32; 2],
    start_velocity: [f32; 2],
    reference: [f32; 2],
    reference_velocity: [f32; 2],
}

/// The reference state of both legs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tracking {
    legs: [LegTracking; LEGS],
}

impl Default for Tracking {
    fn default() -> Self {
        Self::new(&[0.0; JOINTS])
    }
}

impl TrackingOutput {
    /// No torque, a zero reference.
    pub const ZERO: Self = Self {
        torque: [0.0; JOINTS],
        reference_angle: [0.0; JOINTS],
        reference_velocity: [0.0; JOINTS],
    };
}

impl Tracking {
    /// Both legs idle at a zero reference: [`Self::new`] before its angles.
    pub const IDLE: Self = {
        let leg = LegTracking {
            phase: Phase::Idle,
            start: [0.0; 2],
            start_velocity: [0.0; 2],
            reference_velocity: [0.0; 2],
            reference: [0.0; 2],
        };
        Self { legs: [leg; LEGS] }
    };

    /// A fresh reference starting at the measured `angle` (the next phase blends from it).
    pub fn new(angle: &[f32; JOINTS]) -> Self {
        let mut t = Self::IDLE;
        t.start_at(angle);
        t
    }

    /// The reference of both (idle) legs set to the measured `angle`, in place.
    pub fn start_at(&mut self, angle: &[f32; JOINTS]) {
        for leg in Leg::ALL {
            self.legs[leg as usize].reference =
                [angle[leg.hip() as usize], angle[leg.knee() as usize]];
        }
    }

    /// Restarts from the measured `angle`.
    pub fn reset(&mut self, angle: &[f32; JOINTS]) {
        *self = Self::new(angle);
    }

    /// One tick: eq (11)–(12) for both legs, written into `out` (every field).
    pub fn step(
        &mut self,
        config: &Config,
        intention: &Intention,
        angle: &[f32; JOINTS],
        velocity: &[f32; JOINTS],
        out: &mut TrackingOutput,
    ) {
        // One body per leg, inlined with its leg known, so its joints' indices are constants.
        self.step_leg(Leg::Left, config, intention, angle, velocity, out);
        self.step_leg(Leg::Right, config, intention, angle, velocity, out);
        limit_standing_hip_flexion(config, intention, angle, &mut out.torque);
    }

    /// Eq (11) or (12) for one leg.
    #[inline(always)]
    fn step_leg(
        &mut self,
        leg: Leg,
        config: &Config,
        intention: &Intention,
        angle: &[f32; JOINTS],
        velocity: &[f32; JOINTS],
        out: &mut TrackingOutput,
    ) {
        let p = &config.walk_support;
        let phase = intention.phase(leg);
        let t = intention.phase_ticks(leg);
        let (target, target_velocity, gains): ([f32; 2], [f32; 2], &PdGains) = match phase {
            Phase::Swing => {
                let s = config.gait.swing(t, p.swing_ticks);
                (s.angle, s.velocity, &p.swing_gains)
            }
            Phase::Landing => {
                let s = config.gait.swing(p.swing_ticks, p.swing_ticks);
                (s.angle, [0.0; 2], &p.landing_gains)
            }
            _ => {
                let posture = [
                    p.support_posture[leg.hip() as usize],
                    p.support_posture[leg.knee() as usize],
                ];
                (posture, [0.0; 2], &p.support_gains)
            }
        };
        let joints = [leg.hip() as usize, leg.knee() as usize];
        let state = &mut self.legs[leg as usize];
        if state.phase != phase {
            // The new reference starts where, and as fast as, the previous one ended.
            state.phase = phase;
            state.start = state.reference;
            state.start_velocity = state.reference_velocity;
        }
        // w = 1 − smoothstep(x) fades the entry reference out; h = T x (1 − x)² carries the
        // entry velocity in (h(0) = 0, ḣ(0) = 1, h and ḣ zero at the end): a cubic Hermite
        // blend, continuous in angle and velocity at both ends. After the blend time the
        // reference is the phase's own (most ticks: no blend terms to compute).
        let blend = (t < p.blend_ticks).then(|| {
            let blend = p.blend_ticks as f32;
            let x = t as f32 / blend;
            let span = blend * DT;
            (
                1.0 - x * x * (3.0 - 2.0 * x),
                -6.0 * x * (1.0 - x) / span,
                span * x * (1.0 - x) * (1.0 - x),
                (1.0 - x) * (1.0 - 3.0 * x),
            )
        });
        for k in 0..2 {
            let j = joints[k];
            let c = p.c[j];
            let c_ref = c * target[k];
            let c_velocity = c * target_velocity[k];
            let (reference, reference_velocity) = match blend {
                Some((w, dw, h, dh)) => {
                    let gap = state.start[k] - c_ref;
                    let v0 = state.start_velocity[k];
                    (
                        c_ref + gap * w + v0 * h,
                        (1.0 - w) * c_velocity + gap * dw + v0 * dh,
                    )
                }
                None => (c_ref, c_velocity),
            };
            state.reference[k] = reference;
            state.reference_velocity[k] = reference_velocity;
            out.reference_angle[j] = reference;
            out.reference_velocity[j] = reference_velocity;
            out.torque[j] = gains.k[j] * (reference - angle[j])
                + gains.k_hat[j] * (reference_velocity - velocity[j]);
        }
    }
}

/// On both feet (both legs in support or standing), the hold flexes no hip that is upright or
/// flexed (at or beyond `monitor.upright_hip`) by more than `monitor.standing_torque_limit`
/// (H-SUPPORT-3, monitor M1).
///
/// With the support posture's hip at about zero, such a flexion torque is never the position
/// term: it is the damping term braking the wearer's own extension back to upright (at the
/// default hip gains, K = 100 N m/rad and K̂ ≈ 36 N m s/rad, a hip coming back from a bow at
/// 0.2 rad/s is braked with ≈ 7 N m less K θ), which pushes a standing wearer's trunk forward. Braking above the limit is given up there;
/// the trailing hip of a double support (extended beyond `upright_hip`) keeps its full PD.
fn limit_standing_hip_flexion(
    config: &Config,
    intention: &Intention,
    angle: &[f32; JOINTS],
    torque: &mut [f32; JOINTS],
) {
    let on_both_feet = Leg::ALL
        .iter()
        .all(|l| matches!(intention.phase(*l), Phase::Support | Phase::Standing));
    if !on_both_feet {
        return;
    }
    let m = &config.monitor;
    for leg in Leg::ALL {
        let j = leg.hip() as usize;
        if angle[j] >= m.upright_hip {
            torque[j] = torque[j].min(m.standing_torque_limit);
        }
    }
}
