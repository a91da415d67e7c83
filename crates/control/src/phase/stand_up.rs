//! HAL-3 standing up: four phases, both legs together (Kawamoto & Sankai 2005, §3.3.2,
//! Fig. 6b, 7b), with the re-arm and abort rules of docs/safety/hazards.md (H-STAND-*).
//!
//! The paper times the whole motion from the right foot's rear FRF `f_r` and the right hip
//! angle `a_th`; both legs share the phase:
//!
//! | from | to | condition |
//! |---|---|---|
//! | idle, 4 | 1 | **seated posture** for `rearm_ticks`: right hip > `seated_hip_threshold`, right knee > `seated_knee_threshold`, `f_r < V_r` (re-arm) |
//! | 1 | 2 | `f_r > V_r` (60 N) with the seated posture's hip and knee: the trunk bends forward from sitting |
//! | 1 | idle | the knee leaves the seated range (the wearer stood up some other way) |
//! | 2 | 3 | `f_r ≥ 0.8 · V_max` (350 N): "attains 80 % of the maximum" |
//! | 3 | 4 | `a_th < V_th` (0.1 rad), or the right knee straighter than `standing_knee_threshold`: standing |
//! | 2, 3 | idle | **sit-back abort**: `f_r` back below `V_r` (phase 2, 3), or the hip back in the seated range (phase 3) |
//! | 2, 3 | idle | the phase lasted [`StandUpConfig::phase_timeout_ticks`] |
//!
//! The paper ends the rise only when the hip falls below V_th; a wearer who stands with the hip
//! at or above it (a normal standing posture) kept phase 3's extension until the timeout, so
//! the straight knee ends the rise too. The paper returns from a timeout to phase 1. Phase 1's exit `f_r > V_r` holds for anyone
//! standing, so that return re-applied phase 2's hip *flexion* to a standing wearer (the hazard
//! of H-STAND-1); here every timeout, abort, reset and task entry goes to `idle`, and only a
//! seated posture held for `rearm_ticks` arms phase 1 again. Phase 2's hip flexion acts only
//! while the hip is in the seated range (H-STAND-2), so it can never act on a standing posture.
//!
//! Interpretation of "attains" for the hip: sitting puts the hip at ≈ 1.5 rad of flexion and
//! standing brings it toward 0, so the hip angle *falls* to the threshold: phase 3 → 4 fires
//! when it is below V_th.
//!
//! Modes (Fig. 6b): phases 1 and 4 static (posture held by the wearer: no assist, §4.1 assists
//! active modes only); phase 2 hip active in flexion (+24 N m), knee active in extension
//! (−24 N m); phase 3 hip and knee active in extension (−24 N m each); idle free. The paper's
//! text says the 24 N m acted "on Phases 1 and 2"; phase 1 is static in Fig. 6b, so the active
//! phases 2 and 3 are meant.

use super::{JointCommand, PhaseClock, SensorView};
use crate::config::{Config, StandUpConfig};
use crate::debounce::{Arming, Condition};
use crate::sequence::{Sequence, SequenceInput};
use exo_frames::{Joint, JointMode, Leg, Phase};

/// The standing-up phase sequence (one phase for both legs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct StandUp {
    clock: PhaseClock,
}

/// The seated posture of the right leg: hip and knee both in their seated ranges.
fn seated_joints(u: &StandUpConfig, s: &SensorView, hysteresis: f32) -> Condition {
    let hip = s.angle[Joint::RightHip as usize];
    let knee = s.angle[Joint::RightKnee as usize];
    Condition::above(hip, u.seated_hip_threshold, hysteresis).and(Condition::above(
        knee,
        u.seated_knee_threshold,
        hysteresis,
    ))
}

impl StandUp {
    /// The machine in `phase`, its triggers armed for that phase: in phase 3 the return into
    /// the seated range is a crossing (the hip must have left it since seat-off).
    fn at(phase: Phase) -> PhaseClock {
        let guard = if phase == Phase::P3 {
            Arming::Rising
        } else {
            Arming::Level
        };
        PhaseClock::new(phase, Arming::Level, guard)
    }

    /// The phase (the same for both legs).
    pub fn current(&self) -> Phase {
        self.clock.phase
    }

    /// A copy with its counters clamped at `limit` (state-space exploration).
    pub fn clamped(self, limit: u32) -> Self {
        Self {
            clock: self.clock.clamped(limit),
        }
    }
}

impl Sequence for StandUp {
    /// Phase 4 when standing (right hip below V_th), else idle: never an armed phase, so a
    /// seated wearer is assisted only after `rearm_ticks` of seated posture.
    fn enter(config: &Config, input: &SequenceInput) -> Self {
        let hip = input.view.angle[Joint::RightHip as usize];
        let phase = if hip < config.stand_up.hip_threshold {
            Phase::P4
        } else {
            Phase::Idle
        };
        Self {
            clock: Self::at(phase),
        }
    }

    fn step(&mut self, config: &Config, input: &SequenceInput) {
        let u = &config.stand_up;
        let d = config.debounce;
        let s = &input.view;
        let f_r = s.frf_heel[Leg::Right as usize];
        let a_th = s.angle[Joint::RightHip as usize];
        let joints = seated_joints(u, s, d.angle_hysteresis);
        // The rear FRF back at the seated level (weight on the chair).
        let unloaded = Condition::below(f_r, u.rear_threshold, d.frf_hysteresis);
        let clock = &mut self.clock;
        clock.tick();
        let next = match clock.phase {
            Phase::Idle | Phase::P4 => clock
                .fires(joints.and(unloaded), u.rearm_ticks)
                .then_some(Phase::P1),
            Phase::P1 => {
                let rise = Condition::above(f_r, u.rear_threshold, d.frf_hysteresis);
                let knee = s.angle[Joint::RightKnee as usize];
                let stood = Condition::below(knee, u.seated_knee_threshold, d.angle_hysteresis);
                if clock.fires(rise.and(joints), d.ticks) {
                    Some(Phase::P2)
                } else if clock.guard_fires(stood, d.ticks) {
                    Some(Phase::Idle)
                } else {
                    None
                }
            }
            Phase::P2 | Phase::P3 => {
                let (exit, to) = if clock.phase == Phase::P2 {
                    // "attains": ≥, i.e. not below.
                    let peak = Condition {
                        active: f_r >= u.peak_threshold(),
                        released: f_r < u.peak_threshold() - d.frf_hysteresis,
                    };
                    (peak, Phase::P3)
                } else {
                    let knee = s.angle[Joint::RightKnee as usize];
                    let standing = Condition::below(a_th, u.hip_threshold, d.angle_hysteresis).or(
                        Condition::below(knee, u.standing_knee_threshold, d.angle_hysteresis),
                    );
                    (standing, Phase::P4)
                };
                // Sitting back: the rear FRF back at the seated level (phases 2, 3), or the hip
                // back into the seated range after it left it (phase 3).
                let hip_back = Condition::above(a_th, u.seated_hip_threshold, d.angle_hysteresis);
                let returned = clock.phase == Phase::P3 && clock.guard_fires(hip_back, d.ticks);
                if clock.ticks >= u.phase_timeout_ticks
                    || clock.abort_fires(unloaded, d.ticks)
                    || returned
                {
                    Some(Phase::Idle)
                } else if clock.fires(exit, d.ticks) {
                    Some(to)
                } else {
                    None
                }
            }
            _ => Some(Phase::Idle),
        };
        if let Some(phase) = next {
            *clock = Self::at(phase);
        }
    }

    /// True in the non-assisting phases: idle, 1 (seated) and 4 (standing).
    fn is_safe(&self) -> bool {
        matches!(self.clock.phase, Phase::Idle | Phase::P1 | Phase::P4)
    }

    fn phase(&self, _: Leg) -> Phase {
        self.clock.phase
    }

    fn phase_ticks(&self, _: Leg) -> u32 {
        self.clock.ticks
    }

    /// Mode and assist target of a joint (Fig. 6b, §4.2.2). Phase 2's hip flexion acts only
    /// while that hip is in the seated range (H-STAND-2).
    fn command(&self, config: &Config, input: &SequenceInput, joint: Joint) -> JointCommand {
        let u = &config.stand_up;
        match (self.clock.phase, joint.is_hip()) {
            (Phase::P2, true) => {
                if input.view.angle[joint as usize] > u.seated_hip_threshold {
                    JointCommand::active(u.hip_assist)
                } else {
                    JointCommand::active(0.0)
                }
            }
            (Phase::P2, false) => JointCommand::active(-u.knee_assist),
            (Phase::P3, true) => JointCommand::active(-u.hip_assist),
            (Phase::P3, false) => JointCommand::active(-u.knee_assist),
            (Phase::Idle, _) => JointCommand::without_assist(JointMode::Free),
            _ => JointCommand::without_assist(JointMode::Static),
        }
    }
}
