//! The HAL-3 phase sequences of seed 000 §3.2–3.3: walking, standing up, going up stairs.
//!
//! Each task splits into phases (Fig. 7 flow charts); each phase gives every joint a mode
//! (Fig. 6) and, in active mode, a rectangular assist torque of §4.2 in the phase's direction
//! (flexion positive, `docs/conventions.md`). Phase shifts are timed by FRF and hip-angle
//! thresholds, each through a debounced [`Trigger`].

pub mod stairs;
pub mod stand_up;
pub mod walking;

use crate::debounce::{Arming, Condition, Trigger};
use exo_frames::{JOINTS, JointMode, LEGS, Phase};

/// The sensor readings the state machines read (from the last valid frame).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SensorView {
    /// Heel (rear) FRF per foot, N.
    pub frf_heel: [f32; LEGS],
    /// Toe (front) FRF per foot, N.
    pub frf_toe: [f32; LEGS],
    /// Joint angles, rad.
    pub angle: [f32; JOINTS],
}

/// What the phase asks of one joint: its mode and the rectangular assist target (before the
/// ramp), N m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointCommand {
    /// The joint mode of Fig. 6.
    pub mode: JointMode,
    /// Signed assist torque target, N m (0 unless the mode is active).
    pub assist: f32,
}

impl JointCommand {
    /// Free, passive or static mode: no assist (seed §4.1 assists active modes only).
    pub const fn without_assist(mode: JointMode) -> Self {
        Self { mode, assist: 0.0 }
    }

    /// Active mode with a signed rectangular assist.
    pub const fn active(assist: f32) -> Self {
        Self {
            mode: JointMode::Active,
            assist,
        }
    }
}

/// The phase of one state machine (one leg, or both legs in standing up).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PhaseClock {
    /// The current phase.
    pub phase: Phase,
    /// Ticks since the phase was entered (0 on the entering tick).
    pub ticks: u32,
    trigger: Trigger,
}

impl PhaseClock {
    /// A machine in `phase`, its next transition armed per `arming`.
    pub const fn new(phase: Phase, arming: Arming) -> Self {
        Self {
            phase,
            ticks: 0,
            trigger: Trigger::new(arming),
        }
    }

    /// Enters `phase` now: the tick count and the next trigger restart.
    pub fn enter(&mut self, phase: Phase, arming: Arming) {
        *self = Self::new(phase, arming);
    }

    /// Counts one more tick in the current phase.
    pub fn tick(&mut self) {
        self.ticks = self.ticks.saturating_add(1);
    }

    /// Feeds the condition of the current phase's transition; true when it fires.
    pub fn fires(&mut self, condition: Condition, debounce_ticks: u16) -> bool {
        self.trigger.update(condition, debounce_ticks)
    }
}
