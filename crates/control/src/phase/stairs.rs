//! HAL-3 going up stairs: three phases per leg (Kawamoto & Sankai 2005, §3.3.3, Fig. 6c, 7c),
//! with the landing exit and the unloaded-leg rule of docs/safety/hazards.md (H-STAIRS-*).
//!
//! For the right leg (the left is symmetric):
//!
//! | from | to | condition |
//! |---|---|---|
//! | idle, 3 | 1 | left front FRF `f_lf` crosses above `V_lf` (160 N): the left foot lands on its stair (from phase 3 also the left foot's whole load crossing above `V_lf`: a foot landing flat) |
//! | 1 | 2 | right hip angle `a_th ≥ V_th` (0.9 rad): the lifted leg "attains the maximum" |
//! | 1 | idle | **landing**: the right foot, lifted off since phase 1 began, touches down again (it landed before the hip reached V_th: a tread, the top landing) |
//! | 1 | idle | **no lift-off**: the right foot still carries weight `lift_window_ticks` after phase 1 began (the wearer stopped) |
//! | 2 | 3 | right front FRF `f_rf` crosses above `V_rf` (160 N): the right foot lands |
//! | 3 | idle | **stopped**: the left foot did not leave its stair within `lift_window_ticks` of phase 3 (standing on a tread or at the top: no extension push on a standing wearer, H-STAIRS-2) |
//! | 1–3 | idle | the phase lasted [`StairsConfig::phase_timeout_ticks`] |
//!
//! The paper only says phase 1 *starts* on `f_lf`; the cycle closes 3 → 1 on the same
//! condition, which recurs when the left foot lands on the next stair. The other foot's landing
//! is [`Arming::Rising`] (a foot standing on its stair does not restart the lift); the own
//! hip angle and the own foot's landing in phase 2 are [`Arming::Level`]: the own foot is in
//! the air in phase 2, so a foot that is already down when phase 2 begins shifts to phase 3 at
//! once instead of being missed.
//!
//! Modes: phase 1 hip active, knee free; phase 2 hip and knee free; phase 3 hip and knee
//! active in extension (−12 / −20 N m, §4.2.3). Phase 1's hip assist is **flexion** (+16 N m):
//! Fig. 6c as extracted lists "Extension" for the phase-1 hip, but the text lifts the leg
//! until the hip angle attains its maximum and §4.2.3 / Fig. 9c assist "the hip flexor in
//! Phase 1", so the text wins. It acts only while the own foot is in the air (below
//! `lift_off_threshold`): the paper's phase 1 begins while the trailing foot is still loaded,
//! and a wearer who stops on a tread or at the top must get no hip flexion on a loaded leg
//! (H-STAIRS-1).

use super::{JointCommand, PhaseClock};
use crate::config::Config;
use crate::debounce::{Arming, Condition};
use crate::sequence::{Sequence, SequenceInput};
use exo_frames::{Joint, JointMode, LEGS, Leg, Phase};

/// The stairs phase sequence of both legs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Stairs {
    legs: [PhaseClock; LEGS],
}

/// The machine of one leg in `phase`, its triggers armed for that phase: the other foot's
/// landing is a crossing (idle, 3), the own hip a level (1), the own landing in phase 1 a
/// crossing (the foot must lift off first), in phase 2 a level.
fn at(phase: Phase) -> PhaseClock {
    match phase {
        Phase::P1 => PhaseClock::new(phase, Arming::Level, Arming::Rising),
        Phase::P2 => PhaseClock::new(phase, Arming::Level, Arming::Level),
        _ => PhaseClock::new(phase, Arming::Rising, Arming::Rising),
    }
}

impl Stairs {
    /// A copy with its counters clamped at `limit` (state-space exploration).
    pub fn clamped(self, limit: u32) -> Self {
        Self {
            legs: self.legs.map(|c| c.clamped(limit)),
        }
    }

    /// A copy in which only `leg`'s machine is kept and the other leg is back at its entry
    /// state. The two legs' machines share no state (each reads only the sensor view), so the
    /// state space is explored one leg at a time.
    pub fn isolated(mut self, leg: Leg) -> Self {
        self.legs[leg.other() as usize] = at(Phase::Idle);
        self
    }
}

impl Sequence for Stairs {
    /// Both legs idle, waiting for the other foot to land on a stair.
    fn enter(_: &Config, _: &SequenceInput) -> Self {
        Self {
            legs: [at(Phase::Idle); LEGS],
        }
    }

    fn step(&mut self, config: &Config, input: &SequenceInput) {
        let t = &config.stairs;
        let d = config.debounce;
        let s = &input.view;
        for leg in Leg::ALL {
            let own = leg as usize;
            let other = leg.other() as usize;
            let other_front =
                Condition::above(s.frf_toe[other], t.other_front_threshold, d.frf_hysteresis);
            let hip = s.angle[leg.hip() as usize];
            let lifted = Condition {
                active: hip >= t.hip_threshold,
                released: hip < t.hip_threshold - d.angle_hysteresis,
            };
            let own_front =
                Condition::above(s.frf_toe[own], t.own_front_threshold, d.frf_hysteresis);
            // The own foot in contact (above the lift-off threshold): armed once it was in the
            // air since phase 1 began.
            let load = Condition::above(s.foot_load(leg), t.lift_off_threshold, d.frf_hysteresis);
            let clock = &mut self.legs[own];
            clock.tick();
            let next = if clock.phase != Phase::Idle && clock.ticks >= t.phase_timeout_ticks {
                Some(Phase::Idle)
            } else {
                match clock.phase {
                    Phase::P1 => {
                        if clock.fires(lifted, d.ticks) {
                            Some(Phase::P2)
                        } else if clock.guard_fires(load, d.ticks)
                            || (!clock.guard_armed() && clock.ticks >= t.lift_window_ticks)
                        {
                            Some(Phase::Idle)
                        } else {
                            None
                        }
                    }
                    Phase::P2 => clock.fires(own_front, d.ticks).then_some(Phase::P3),
                    Phase::P3 => {
                        // The other foot landing on its stair: by its front FRF as the paper
                        // says, or by its whole load (a foot that lands flat, or beside this one
                        // at the top, keeps its forefoot below V_lf).
                        let other_load = Condition::above(
                            s.foot_load(leg.other()),
                            t.other_front_threshold,
                            d.frf_hysteresis,
                        );
                        if clock.fires(other_front, d.ticks)
                            || clock.guard_fires(other_load, d.ticks)
                        {
                            Some(Phase::P1)
                        } else if !clock.main_armed() && clock.ticks >= t.lift_window_ticks {
                            // The other foot never left its stair: the wearer stopped.
                            Some(Phase::Idle)
                        } else {
                            None
                        }
                    }
                    _ => clock.fires(other_front, d.ticks).then_some(Phase::P1),
                }
            };
            if let Some(phase) = next {
                *clock = at(phase);
            }
        }
    }

    /// True when a task switch is safe: both legs idle.
    fn is_safe(&self) -> bool {
        self.legs.iter().all(|c| c.phase == Phase::Idle)
    }

    fn phase(&self, leg: Leg) -> Phase {
        self.legs[leg as usize].phase
    }

    fn phase_ticks(&self, leg: Leg) -> u32 {
        self.legs[leg as usize].ticks
    }

    /// Mode and assist target of a joint (Fig. 6c, §4.2.3); phase 1's hip flexion only on an
    /// unloaded leg.
    fn command(&self, config: &Config, input: &SequenceInput, joint: Joint) -> JointCommand {
        let t = &config.stairs;
        let leg = joint.leg();
        match (self.phase(leg), joint.is_hip()) {
            (Phase::P1, true) => {
                if input.view.foot_load(leg) < t.lift_off_threshold {
                    JointCommand::active(t.lift_hip_assist)
                } else {
                    JointCommand::active(0.0)
                }
            }
            (Phase::P3, true) => JointCommand::active(-t.push_hip_assist),
            (Phase::P3, false) => JointCommand::active(-t.push_knee_assist),
            _ => JointCommand::without_assist(JointMode::Free),
        }
    }
}
