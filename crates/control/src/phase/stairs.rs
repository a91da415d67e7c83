//! HAL-3 going up stairs: three phases per leg (seed 000 §3.3.3, Fig. 6c, 7c).
//!
//! For the right leg (the left is symmetric):
//!
//! | from | to | condition (seed §3.3.3) |
//! |---|---|---|
//! | idle, 3 | 1 | left front FRF `f_lf` crosses above `V_lf` (160 N): the left foot lands on its stair |
//! | 1 | 2 | right hip angle `a_th ≥ V_th` (0.9 rad): the lifted leg "attains the maximum" |
//! | 2 | 3 | right front FRF `f_rf` crosses above `V_rf` (160 N): the right foot lands |
//! | 1–3 | idle | the phase lasted [`StairsConfig::phase_timeout_ticks`] |
//!
//! Seed §3.3.3 only says phase 1 *starts* on `f_lf`; the cycle closes 3 → 1 on the same
//! condition, which recurs when the left foot lands on the next stair. The other foot's landing
//! is [`Arming::Rising`] (a foot standing on its stair does not restart the lift); the own
//! hip angle and the own foot's landing are [`Arming::Level`]: the hip only rises toward its
//! threshold during the lift, and the own foot is in the air in phase 2, so a foot that is
//! already down when phase 2 begins shifts to phase 3 at once instead of being missed.
//!
//! Modes: phase 1 hip active, knee free; phase 2 hip and knee free; phase 3 hip and knee
//! active in extension (−12 / −20 N m, §4.2.3). Phase 1's hip assist is **flexion** (+16 N m):
//! Fig. 6c as extracted lists "Extension" for the phase-1 hip, but the text lifts the leg
//! until the hip angle attains its maximum and §4.2.3 / Fig. 9c assist "the hip flexor in
//! Phase 1", so the text wins.

use super::{JointCommand, PhaseClock, SensorView};
use crate::config::{Config, StairsConfig};
use crate::debounce::{Arming, Condition};
use exo_frames::{Joint, JointMode, LEGS, Leg, Phase};

/// The stairs phase sequence of both legs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Stairs {
    legs: [PhaseClock; LEGS],
}

impl Default for Stairs {
    fn default() -> Self {
        Self::new()
    }
}

impl Stairs {
    /// Both legs idle, waiting for the other foot to land on a stair.
    pub const fn new() -> Self {
        Self {
            legs: [PhaseClock::new(Phase::Idle, Arming::Rising); LEGS],
        }
    }

    /// Back to the safe phase (both legs idle).
    pub fn reset(&mut self) {
        *self = Self::new();
    }

    /// One tick of both legs' sequences.
    pub fn step(&mut self, config: &Config, s: &SensorView) {
        let t = &config.stairs;
        let d = config.debounce;
        for leg in Leg::ALL {
            let own = leg as usize;
            let other = leg.other() as usize;
            let other_front =
                Condition::above(s.frf_toe[other], t.other_front_threshold, d.frf_hysteresis);
            let own_front =
                Condition::above(s.frf_toe[own], t.own_front_threshold, d.frf_hysteresis);
            let hip = s.angle[leg.hip() as usize];
            let lifted = Condition {
                active: hip >= t.hip_threshold,
                released: hip < t.hip_threshold - d.angle_hysteresis,
            };
            let clock = &mut self.legs[own];
            clock.tick();
            // (this phase's exit condition, the next phase, the arming of the next phase's
            // exit: the other foot's landing is a crossing, the own hip and own foot levels).
            let (condition, next, arming) = match clock.phase {
                Phase::P1 => (lifted, Phase::P2, Arming::Level),
                Phase::P2 => (own_front, Phase::P3, Arming::Rising),
                _ => (other_front, Phase::P1, Arming::Level),
            };
            if clock.phase != Phase::Idle && clock.ticks >= t.phase_timeout_ticks {
                clock.enter(Phase::Idle, Arming::Rising);
            } else if clock.fires(condition, d.ticks) {
                clock.enter(next, arming);
            }
        }
    }

    /// The phase of a leg.
    pub fn phase(&self, leg: Leg) -> Phase {
        self.legs[leg as usize].phase
    }

    /// Ticks a leg has spent in its phase.
    pub fn phase_ticks(&self, leg: Leg) -> u32 {
        self.legs[leg as usize].ticks
    }

    /// True when a task switch is safe: both legs idle.
    pub fn is_safe(&self) -> bool {
        self.legs.iter().all(|c| c.phase == Phase::Idle)
    }

    /// Mode and assist target of a joint (Fig. 6c, §4.2.3).
    pub fn command(&self, t: &StairsConfig, joint: Joint) -> JointCommand {
        match (self.phase(joint.leg()), joint.is_hip()) {
            (Phase::P1, true) => JointCommand::active(t.lift_hip_assist),
            (Phase::P3, true) => JointCommand::active(-t.push_hip_assist),
            (Phase::P3, false) => JointCommand::active(-t.push_knee_assist),
            _ => JointCommand::without_assist(JointMode::Free),
        }
    }
}
