//! HAL-3 standing up: four phases, both legs together (seed 000 §3.3.2, Fig. 6b, 7b).
//!
//! The seed times the whole motion from the right foot's rear FRF `f_r` and the right hip angle
//! `a_th`; both legs share the phase:
//!
//! | from | to | condition |
//! |---|---|---|
//! | 1 | 2 | `f_r > V_r` (60 N): the trunk bends forward from sitting |
//! | 2 | 3 | `f_r ≥ 0.8 · V_max` (350 N): "attains 80 % of the maximum" |
//! | 3 | 4 | `a_th < V_th` (0.1 rad) |
//! | 2, 3 | 1 | the phase lasted [`StandUpConfig::phase_timeout_ticks`] (the wearer sat back) |
//!
//! Interpretation of "attains" for the hip: sitting puts the hip at ≈ 1.5 rad of flexion and
//! standing brings it toward 0, so the hip angle *falls* to the threshold: phase 3 → 4 fires
//! when it is below V_th. The sequence runs one way, so all triggers are [`Arming::Level`].
//!
//! Modes (Fig. 6b): phases 1 and 4 static (posture held by the wearer: no assist, §4.1 assists
//! active modes only); phase 2 hip active in flexion (+24 N m), knee active in extension
//! (−24 N m); phase 3 hip and knee active in extension (−24 N m each). The seed text says the
//! 24 N m acted "on Phases 1 and 2"; phase 1 is static in Fig. 6b, so the active phases 2 and
//! 3 are meant.
//!
//! Entering the task (or returning after a fault) picks the static phase that matches the
//! posture: phase 4 when the right hip is already below V_th (standing), else phase 1.

use super::{JointCommand, PhaseClock, SensorView};
use crate::config::{Config, StandUpConfig};
use crate::debounce::{Arming, Condition};
use exo_frames::{Joint, JointMode, Leg, Phase};

/// The standing-up phase sequence (one phase for both legs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StandUp {
    clock: PhaseClock,
}

impl Default for StandUp {
    fn default() -> Self {
        Self {
            clock: PhaseClock::new(Phase::P1, Arming::Level),
        }
    }
}

impl StandUp {
    /// Enters the static phase matching the posture (phase 4 standing, else phase 1).
    pub fn reset(&mut self, config: &Config, s: &SensorView) {
        let hip = s.angle[Joint::RightHip as usize];
        let phase = if hip < config.stand_up.hip_threshold {
            Phase::P4
        } else {
            Phase::P1
        };
        self.clock.enter(phase, Arming::Level);
    }

    /// One tick.
    pub fn step(&mut self, config: &Config, s: &SensorView) {
        let u = &config.stand_up;
        let d = config.debounce;
        let right = Leg::Right as usize;
        let f_r = s.frf_heel[right];
        let a_th = s.angle[Joint::RightHip as usize];
        let clock = &mut self.clock;
        clock.tick();
        let transition = match clock.phase {
            Phase::P1 => Some((
                Condition::above(f_r, u.rear_threshold, d.frf_hysteresis),
                Phase::P2,
            )),
            Phase::P2 => Some((
                // "attains": ≥, i.e. not below.
                Condition {
                    active: f_r >= u.peak_threshold(),
                    released: f_r < u.peak_threshold() - d.frf_hysteresis,
                },
                Phase::P3,
            )),
            Phase::P3 => Some((
                Condition::below(a_th, u.hip_threshold, d.angle_hysteresis),
                Phase::P4,
            )),
            _ => None,
        };
        let Some((condition, next)) = transition else {
            return;
        };
        if matches!(clock.phase, Phase::P2 | Phase::P3) && clock.ticks >= u.phase_timeout_ticks {
            clock.enter(Phase::P1, Arming::Level);
        } else if clock.fires(condition, d.ticks) {
            clock.enter(next, Arming::Level);
        }
    }

    /// The phase (the same for both legs).
    pub fn phase(&self) -> Phase {
        self.clock.phase
    }

    /// Ticks spent in the phase.
    pub fn phase_ticks(&self) -> u32 {
        self.clock.ticks
    }

    /// True in the static phases 1 (sitting) and 4 (standing).
    pub fn is_safe(&self) -> bool {
        matches!(self.clock.phase, Phase::P1 | Phase::P4)
    }

    /// Mode and assist target of a joint (Fig. 6b, §4.2.2).
    pub fn command(&self, u: &StandUpConfig, joint: Joint) -> JointCommand {
        match (self.clock.phase, joint.is_hip()) {
            (Phase::P2, true) => JointCommand::active(u.hip_assist),
            (Phase::P2, false) => JointCommand::active(-u.knee_assist),
            (Phase::P3, true) => JointCommand::active(-u.hip_assist),
            (Phase::P3, false) => JointCommand::active(-u.knee_assist),
            _ => JointCommand::without_assist(JointMode::Static),
        }
    }
}
