//! The HAL-3 phase sequences of Kawamoto & Sankai 2005, §3.2–3.3: walking, standing up, going
//! up stairs.
//!
//! Each task splits into phases (Fig. 7 flow charts); each phase gives every joint a mode
//! (Fig. 6) and, in active mode, a rectangular assist torque of §4.2 in the phase's direction
//! (flexion positive, `docs/conventions.md`). Phase shifts are timed by FRF and hip-angle
//! thresholds, each through a debounced [`Trigger`]. Where the paper's sequence would assist
//! against the posture (a standing wearer, a loaded leg, a straight knee), the sequences add
//! the exits and guards of docs/safety/hazards.md; each is marked there and in the module.

pub mod stairs;
pub mod stand_up;
pub mod walking;

use crate::debounce::{Arming, Condition, Trigger};
use exo_frames::{JOINTS, JointMode, LEGS, Leg, Phase};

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

impl SensorView {
    /// Total FRF under one foot (heel + toe), N.
    pub fn foot_load(&self, leg: Leg) -> f32 {
        self.frf_heel[leg as usize] + self.frf_toe[leg as usize]
    }
}

/// What the phase asks of one joint: its mode, the rectangular assist target (before the
/// ramp), and the tracking torque of walking support, N m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointCommand {
    /// The joint mode of Fig. 6 (or walking support's tracking / hold).
    pub mode: JointMode,
    /// Signed rectangular assist target, N m (0 unless the mode is active); the controller
    /// ramps it.
    pub assist: f32,
    /// PD tracking or constant-value control torque (walking support), N m; not ramped.
    pub tracking: f32,
}

impl JointCommand {
    /// Free, passive or static mode: no assist (Kawamoto & Sankai 2005, §4.1: only active modes
    /// are assisted).
    pub const fn without_assist(mode: JointMode) -> Self {
        Self {
            mode,
            assist: 0.0,
            tracking: 0.0,
        }
    }

    /// Active mode with a signed rectangular assist.
    pub const fn active(assist: f32) -> Self {
        Self {
            mode: JointMode::Active,
            assist,
            tracking: 0.0,
        }
    }

    /// Walking support's PD torque in `mode` (tracking or hold).
    pub const fn tracking(mode: JointMode, torque: f32) -> Self {
        Self {
            mode,
            assist: 0.0,
            tracking: torque,
        }
    }
}

/// The phase of one state machine (one leg, or both legs in standing up), with the triggers of
/// its exits: `main` for the exit the paper names, `guard` and `abort` for the safety exits we
/// add (a landing, a return, an unloading), each armed on entering the phase (`abort` always
/// on the level).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PhaseClock {
    /// The current phase.
    pub phase: Phase,
    /// Ticks since the phase was entered (0 on the entering tick).
    pub ticks: u32,
    main: Trigger,
    guard: Trigger,
    abort: Trigger,
}

impl PhaseClock {
    /// A machine in `phase`, its main exit armed per `main`, its guard exit per `guard`.
    pub const fn new(phase: Phase, main: Arming, guard: Arming) -> Self {
        Self {
            phase,
            ticks: 0,
            main: Trigger::new(main),
            guard: Trigger::new(guard),
            abort: Trigger::new(Arming::Level),
        }
    }

    /// Feeds the condition of the abort exit; true when it fires.
    pub fn abort_fires(&mut self, condition: Condition, debounce_ticks: u16) -> bool {
        self.abort.update(condition, debounce_ticks)
    }

    /// Enters `phase` now: the tick count and both triggers restart.
    pub fn enter(&mut self, phase: Phase, main: Arming, guard: Arming) {
        *self = Self::new(phase, main, guard);
    }

    /// Counts one more tick in the current phase.
    pub fn tick(&mut self) {
        self.ticks = self.ticks.saturating_add(1);
    }

    /// Feeds the condition of the main exit; true when it fires.
    pub fn fires(&mut self, condition: Condition, debounce_ticks: u16) -> bool {
        self.main.update(condition, debounce_ticks)
    }

    /// Feeds the condition of the guard exit; true when it fires.
    pub fn guard_fires(&mut self, condition: Condition, debounce_ticks: u16) -> bool {
        self.guard.update(condition, debounce_ticks)
    }

    /// True once the guard's signal has been released since the phase began (for a rising
    /// guard: the foot has lifted off).
    pub fn guard_armed(&self) -> bool {
        self.guard.armed()
    }

    /// True once the main exit's signal has been released since the phase began (for the other
    /// foot's heel strike or landing: that foot has left the floor).
    pub fn main_armed(&self) -> bool {
        self.main.armed()
    }

    /// A copy with every counter clamped at `limit` ticks: the same future behaviour when no
    /// threshold compared against the counters exceeds `limit` (used to explore the state space).
    pub fn clamped(mut self, limit: u32) -> Self {
        self.ticks = self.ticks.min(limit);
        self.main = self.main.clamped(limit);
        self.guard = self.guard.clamped(limit);
        self.abort = self.abort.clamped(limit);
        self
    }
}
