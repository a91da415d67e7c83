//! HAL-3 walking: two phases per leg, timed by the other foot (Kawamoto & Sankai 2005, §3.3.1,
//! Fig. 6a, 7a), with the step arming, landing exit and lift window of docs/safety/hazards.md
//! (H-WALK-*).
//!
//! For the right leg (the left is symmetric, timed by the right foot):
//!
//! | from | to | condition |
//! |---|---|---|
//! | idle, 2 | 1 | left rear FRF `f_lr` crosses above `V_lr` (180 N) **after the left foot was in the air** (a heel strike) |
//! | 1 | 2 | left front FRF `f_lf` crosses above `V_lf` (640 N) |
//! | 1 | 2 | **own heel strike**: the right foot, lifted off since phase 1 began, has its rear FRF above `V_rr` |
//! | 1 | idle | **no lift-off**: the right foot was not in the air within `lift_window_ticks` of phase 1 |
//! | 2 | idle | **stopped**: the left foot was not in the air within `lift_window_ticks` of phase 2 |
//! | 2 | idle | **new start**: the right foot, landed in phase 2, lifts off again before the left heel strike |
//! | 1, 2 | idle | the phase lasted [`WalkConfig::phase_timeout_ticks`] |
//!
//! The paper's two crossings assume a walker whose forefoot reaches 640 N. A lighter wearer
//! (or a heavier one's slow step) never reaches it, and phase 1's hip flexion then stayed on
//! through that leg's own stance until the timeout (H-WALK-2): the own heel strike ends the
//! swing phase 1 assists, whatever the other foot's load. A heel that reloads during a weight
//! shift while standing is not a step: the other foot must have left the floor first
//! (H-WALK-1). Phase 2's hip extension assists the stance; when the wearer stops, the other foot
//! stays down and phase 2 ends after the lift window instead of pushing a standing wearer's hip
//! into extension until the timeout, and a leg that starts a new step from phase 2 is not held
//! back by it (H-WALK-4). Phase 1's hip flexion acts only while the own foot carries less than `V_r`: in
//! the paper it begins at the other heel strike, when the trailing foot is still loaded, and
//! with this rule a loaded leg never gets hip flexion (H-WALK-3).
//!
//! Modes (Fig. 6a): phase 1 hip active in flexion (+8 N m, §4.2.1), knee free; phase 2 hip
//! active in extension (−8 N m), knee passive; idle: both free.

use super::{JointCommand, PhaseClock};
use crate::config::{Config, WalkConfig};
use crate::debounce::{Arming, Condition};
use crate::sequence::{Sequence, SequenceInput};
use exo_frames::{Joint, JointMode, LEGS, Leg, Phase};

/// The walking phase sequence of both legs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Walking {
    legs: [PhaseClock; LEGS],
}

/// Both exits of every phase are crossings: armed only once their signal was released.
fn at(phase: Phase) -> PhaseClock {
    PhaseClock::new(phase, Arming::Rising, Arming::Rising)
}

impl Walking {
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

/// A heel strike of foot `leg`: its heel above `V_r`, armed by the foot having been in the air.
fn heel_strike(w: &WalkConfig, input: &SequenceInput, leg: Leg) -> Condition {
    let s = &input.view;
    Condition {
        active: s.frf_heel[leg as usize] > w.rear_threshold,
        released: s.foot_load(leg) < w.lift_off_threshold,
    }
}

impl Sequence for Walking {
    /// Both legs idle, waiting for the other foot's first heel strike.
    fn enter(_: &Config, _: &SequenceInput) -> Self {
        Self {
            legs: [at(Phase::Idle); LEGS],
        }
    }

    fn step(&mut self, config: &Config, input: &SequenceInput) {
        let w = &config.walk;
        let d = config.debounce;
        let s = &input.view;
        for leg in Leg::ALL {
            let other = leg.other();
            let front = Condition::above(
                s.frf_toe[other as usize],
                w.front_threshold,
                d.frf_hysteresis,
            );
            let clock = &mut self.legs[leg as usize];
            clock.tick();
            let next = if clock.phase != Phase::Idle && clock.ticks >= w.phase_timeout_ticks {
                Some(Phase::Idle)
            } else {
                match clock.phase {
                    Phase::P1 => {
                        if clock.fires(front, d.ticks)
                            || clock.guard_fires(heel_strike(w, input, leg), d.ticks)
                        {
                            Some(Phase::P2)
                        } else if !clock.guard_armed() && clock.ticks >= w.lift_window_ticks {
                            Some(Phase::Idle)
                        } else {
                            None
                        }
                    }
                    Phase::P2 => {
                        // The own foot lifting off again after it landed: the wearer steps
                        // with this leg without the other's heel strike (a new start).
                        let own_lift = Condition {
                            active: s.foot_load(leg) < w.lift_off_threshold,
                            released: s.foot_load(leg) > w.rear_threshold,
                        };
                        if clock.fires(heel_strike(w, input, other), d.ticks) {
                            Some(Phase::P1)
                        } else if clock.guard_fires(own_lift, d.ticks)
                            || (!clock.main_armed() && clock.ticks >= w.lift_window_ticks)
                        {
                            Some(Phase::Idle)
                        } else {
                            None
                        }
                    }
                    _ => clock
                        .fires(heel_strike(w, input, other), d.ticks)
                        .then_some(Phase::P1),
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

    /// Mode and assist target of a joint in its leg's phase (Fig. 6a, §4.2.1); phase 1's hip
    /// flexion only on an unloaded leg.
    fn command(&self, config: &Config, input: &SequenceInput, joint: Joint) -> JointCommand {
        let w = &config.walk;
        let leg = joint.leg();
        match (self.phase(leg), joint.is_hip()) {
            (Phase::P1, true) => {
                if input.view.foot_load(leg) < w.lift_off_threshold {
                    JointCommand::active(w.hip_assist)
                } else {
                    JointCommand::active(0.0)
                }
            }
            (Phase::P2, true) => JointCommand::active(-w.hip_assist),
            (Phase::P2, false) => JointCommand::without_assist(JointMode::Passive),
            _ => JointCommand::without_assist(JointMode::Free),
        }
    }
}
