//! HAL-3 walking: two phases per leg, timed by the other foot (seed 000 §3.3.1, Fig. 6a, 7a).
//!
//! For the right leg (the left is symmetric, timed by the right foot):
//!
//! | from | to | condition (seed §3.3.1) |
//! |---|---|---|
//! | idle | 1 | left rear FRF `f_lr` crosses above `V_lr` (180 N) — the first left heel contact |
//! | 1 | 2 | left front FRF `f_lf` crosses above `V_lf` (640 N) |
//! | 2 | 1 | left rear FRF `f_lr` crosses above `V_lr` (180 N) |
//! | 1, 2 | idle | the phase lasted [`WalkConfig::phase_timeout_ticks`] (the wearer stopped) |
//!
//! Modes (Fig. 6a): phase 1 hip active in flexion (+8 N m, §4.2.1), knee free; phase 2 hip
//! active in extension (−8 N m), knee passive; idle: both free. All crossings are
//! [`Arming::Rising`]: standing with a loaded heel does not start a step, and a foot that is
//! flat with both heel and toe above threshold cannot flip the other leg back and forth.

use super::{JointCommand, PhaseClock, SensorView};
use crate::config::{Config, WalkConfig};
use crate::debounce::{Arming, Condition};
use exo_frames::{Joint, JointMode, LEGS, Leg, Phase};

/// The walking phase sequence of both legs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Walking {
    legs: [PhaseClock; LEGS],
}

impl Default for Walking {
    fn default() -> Self {
        Self::new()
    }
}

impl Walking {
    /// Both legs idle, waiting for the other foot's first heel contact.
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
        let w = &config.walk;
        let d = config.debounce;
        for leg in Leg::ALL {
            let other = leg.other() as usize;
            let rear = Condition::above(s.frf_heel[other], w.rear_threshold, d.frf_hysteresis);
            let front = Condition::above(s.frf_toe[other], w.front_threshold, d.frf_hysteresis);
            let clock = &mut self.legs[leg as usize];
            clock.tick();
            let (condition, next) = match clock.phase {
                Phase::P1 => (front, Phase::P2),
                Phase::P2 => (rear, Phase::P1),
                _ => (rear, Phase::P1),
            };
            if clock.phase != Phase::Idle && clock.ticks >= w.phase_timeout_ticks {
                clock.enter(Phase::Idle, Arming::Rising);
            } else if clock.fires(condition, d.ticks) {
                clock.enter(next, Arming::Rising);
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

    /// Mode and assist target of a joint in its leg's phase (Fig. 6a, §4.2.1).
    pub fn command(&self, w: &WalkConfig, joint: Joint) -> JointCommand {
        match (self.phase(joint.leg()), joint.is_hip()) {
            (Phase::P1, true) => JointCommand::active(w.hip_assist),
            (Phase::P2, true) => JointCommand::active(-w.hip_assist),
            (Phase::P2, false) => JointCommand::without_assist(JointMode::Passive),
            _ => JointCommand::without_assist(JointMode::Free),
        }
    }
}
