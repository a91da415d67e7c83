//! The virtual wearer: muscle torques that make the body follow each task's standard motion.
//!
//! Per joint the muscles act as a PD tracker of the task's reference trajectory, scaled by the
//! joint's strength and saturated at its maximal torque:
//!
//! `τ_m = clamp(s_j · (K_p (θ_ref − θ) + K_d (θ̇_ref − θ̇)), −s_j τ_max, s_j τ_max)`
//!
//! The muscle torque is pure feedback that closes the loop on the reference: whatever the
//! motion needs and the exoskeleton does not give, the muscles give. So an assist torque in the
//! direction the motion needs lowers the muscle torque (seed 000 §4: the activation level of
//! the assisted muscles drops), and an assist in the wrong direction raises it. The passive
//! joint damping of seed 002 §7.3 (b_h = 2 N m s/rad) acts inside the multibody joint; a
//! passive spring (11 N m/rad, relaxed near standing) stands in for the tissues across each
//! joint in the upright tasks. Seated with the shank hanging (the knee-swing scenarios), seed
//! 002's limb stiffness k_h = 11 N m/rad is the shank pendulum's gravitational stiffness (with
//! I_h = 0.26 kg m² it gives the pendulum's ≈ 1 Hz), which the multibody model already produces
//! from the segment masses, so those scenarios take the knee spring out (scenario.rs): kept, it
//! counts gravity twice and, relaxed at 0.3 rad of flexion, holds the seated knee 0.68 rad above
//! hanging.
//!
//! For the race of seed 002 §8 the wearer is instead a self-excited oscillator: a bounded
//! muscle torque in phase with the knee's velocity, its amplitude adapted until the RMS angular
//! velocity reaches the race target, so the swing frequency is the natural frequency of the leg
//! with the exoskeleton, which inertia compensation raises (seed 002 §9).

use exo_frames::JOINTS;

/// Strength and passive properties of the wearer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WearerSpec {
    /// Strength scale per joint (1 = healthy adult; seed 001's paraplegic left leg is weak).
    pub strength: [f32; JOINTS],
    /// Maximal muscle torque per joint at strength 1, N m.
    pub max_torque: [f32; JOINTS],
    /// Proportional gain of the muscle tracker, N m/rad.
    pub kp: [f32; JOINTS],
    /// Derivative gain, N m s/rad.
    pub kd: [f32; JOINTS],
    /// Passive joint stiffness, N m/rad.
    pub passive_stiffness: [f32; JOINTS],
    /// Passive joint damping, N m s/rad (seed 002 §7.3: b_h = 2 at the knee).
    pub passive_damping: [f32; JOINTS],
    /// Angle at which the passive stiffness is relaxed, rad.
    pub passive_rest: [f32; JOINTS],
}

impl WearerSpec {
    /// A healthy adult. Maximal torques are round numbers below the isometric hip and knee
    /// strength of adults (≈ 150–250 N m); tracker gains make the motion follow the reference
    /// within a few degrees under body-weight loads.
    pub fn healthy() -> Self {
        Self {
            strength: [1.0; JOINTS],
            max_torque: [200.0; JOINTS],
            kp: [800.0, 800.0, 800.0, 800.0],
            kd: [30.0, 25.0, 30.0, 25.0],
            passive_stiffness: [11.0; JOINTS],
            passive_damping: [2.0; JOINTS],
            passive_rest: [0.0, 0.3, 0.0, 0.3],
        }
    }
}

/// One tick of the wearer's reference motion.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Reference {
    /// Joint angles, rad.
    pub angle: [f32; JOINTS],
    /// Joint velocities, rad/s.
    pub velocity: [f32; JOINTS],
}

/// The wearer's muscle torque of one tick from the tracking law above.
pub fn tracking_torque(
    spec: &WearerSpec,
    reference: &Reference,
    angle: &[f32; JOINTS],
    velocity: &[f32; JOINTS],
) -> [f32; JOINTS] {
    let mut t = [0.0; JOINTS];
    for j in 0..JOINTS {
        let s = spec.strength[j].max(0.0);
        let u = spec.kp[j] * (reference.angle[j] - angle[j])
            + spec.kd[j] * (reference.velocity[j] - velocity[j]);
        let limit = s * spec.max_torque[j];
        t[j] = (s * u).clamp(-limit, limit);
    }
    t
}

/// The passive joint stiffness torque, N m.
pub fn passive_torque(spec: &WearerSpec, angle: &[f32; JOINTS]) -> [f32; JOINTS] {
    let mut t = [0.0; JOINTS];
    for j in 0..JOINTS {
        t[j] = -spec.passive_stiffness[j] * (angle[j] - spec.passive_rest[j]);
    }
    t
}

/// The race wearer of seed 002 §8 for one knee: a self-excited swing whose drive torque is in
/// phase with the knee's velocity, `τ_m = a(t) · tanh(θ̇ / v_s)`, with the amplitude `a` adapted
/// until the RMS angular velocity (seed 002 eq (23)) reaches the race target.
///
/// Why this form: a bounded torque in phase with velocity makes the leg oscillate where its
/// velocity is in phase with the torque, i.e. at the natural frequency of the limb with whatever
/// is coupled to it (the exoskeleton's rendered inertia, the inertia compensator), and the
/// wearer only sets how hard to push. So the swing frequency is what the coupled physics gives
/// (seed 002 §8: the subject chooses frequency and amplitude freely, the exoskeleton's dynamics
/// decide which combination is easiest), not a frequency we prescribe. A bounded amplitude keeps
/// the swing away from the knee's stops (an unbounded negative damping grows until the leg hits
/// full extension, and the impacts then set the frequency).
#[derive(Clone, Debug)]
pub struct RaceSwinger {
    /// Target RMS angular velocity Ω_ref, rad/s.
    pub target: f32,
    amplitude: f32,
    /// Running mean of θ̇² over about one swing period (the wearer's own sense of speed).
    mean_square: f32,
    /// Amplitude adaptation rate, (N m) per (rad/s) per s.
    rate: f32,
    /// Velocity at which the drive is saturated, rad/s.
    velocity_scale: f32,
    /// Largest drive amplitude, N m.
    max_torque: f32,
}

impl RaceSwinger {
    /// A swinger aiming at `target` rad/s RMS.
    pub fn new(target: f32) -> Self {
        Self {
            target,
            amplitude: 2.0,
            mean_square: 0.0,
            rate: 2.0,
            velocity_scale: 0.2,
            max_torque: 30.0,
        }
    }

    /// Muscle torque for this tick from the knee's velocity. At rest the wearer starts the
    /// swing by flexing the knee.
    pub fn torque(&mut self, dt: f32, velocity: f32) -> f32 {
        let tau = 1.0; // s, averaging time of the wearer's speed estimate
        self.mean_square += (velocity * velocity - self.mean_square) * (dt / tau);
        let rms = self.mean_square.max(0.0).sqrt();
        self.amplitude =
            (self.amplitude + self.rate * (self.target - rms) * dt).clamp(0.0, self.max_torque);
        let drive = if velocity.abs() < 1e-3 && rms < 0.05 {
            1.0
        } else {
            (velocity / self.velocity_scale).tanh()
        };
        self.amplitude * drive
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn assist_in_the_needed_direction_lowers_the_muscle_torque() {
        // The same tracking error needs less muscle torque when the motion is closer to the
        // reference, which is what an assist torque in the right direction achieves.
        let spec = WearerSpec::healthy();
        let r = Reference {
            angle: [0.5; JOINTS],
            velocity: [0.0; JOINTS],
        };
        let far = tracking_torque(&spec, &r, &[0.4; JOINTS], &[0.0; JOINTS]);
        let near = tracking_torque(&spec, &r, &[0.45; JOINTS], &[0.0; JOINTS]);
        assert!(near[1].abs() < far[1].abs());
    }

    #[test]
    fn strength_scales_and_limits_the_muscles() {
        let mut spec = WearerSpec::healthy();
        spec.strength[0] = 0.2;
        let r = Reference {
            angle: [3.0; JOINTS],
            velocity: [0.0; JOINTS],
        };
        let t = tracking_torque(&spec, &r, &[0.0; JOINTS], &[0.0; JOINTS]);
        assert_eq!(t[0], 0.2 * 200.0);
        assert_eq!(t[1], 200.0);
    }
}
