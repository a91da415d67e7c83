//! The human intention estimator (HIE) of Suzuki et al. 2007 §4.2: per leg standing → swing → landing →
//! support, from the FRF of the heel and toe of both feet.
//!
//! The paper's conditions (1)–(8) are missing from the text; they are reconstructed from §4.3,
//! §5.1 and the captions of Fig. 10–12 (see `docs/control/state-machines.md`). With `α` the
//! contact ("heel-on") thresholds and `β` the release ("toe-off") thresholds, all 50 N:
//!
//! - (1) `f_rh > α_rh`, (2) `f_rt > α_rt`: the right foot touches the floor (heel, or toe —
//!   the wearer of §5 leaned on a walking frame and barely loaded his heels);
//!   (3), (4) the same for the left foot. Landing → support on (1) ∨ (2) (right) or (3) ∨ (4).
//! - (5) `f_lh > α_lh ∨ f_lt > α_lt`: the left foot carries weight;
//!   (6) `f_rh < β_rh ∧ f_rt < β_rt`, after the right foot was loaded in its current phase:
//!   right toe-off. (5) ∧ (6) → right swing, left support. (7), (8) mirror them for a left swing.
//! - (9), (10) `t_cur − t_r > T_wait ∨ t_cur − t_l > T_wait` with `t_r`, `t_l` the ticks at
//!   which the right and left foot last began to support (heel-on, or the first swing of the
//!   other leg): with both legs in support, the walk has stopped → both legs standing. The
//!   estimator counts `t_cur − t_r` itself, in the ticks it is stepped.
//!
//! (6)/(8) fire through a [`Trigger`] with [`Arming::Rising`] (the "after having been loaded"
//! part) and the debounce; (1)–(4) with [`Arming::Level`], so a foot that touched down before
//! the swing span ended still lands at once. (5)/(7) are read on the tick (6)/(8) fires.
//! A swing never starts while the other leg swings or lands, so at most one leg is in the air.

use crate::config::{Config, WalkSupportConfig};
use crate::debounce::{Arming, Condition, Trigger};
use crate::phase::SensorView;
use exo_frames::{LEGS, Leg, Phase};

/// The intention estimator's state for both legs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Intention {
    phase: [Phase; LEGS],
    ticks: [u32; LEGS],
    toe_off: [Trigger; LEGS],
    heel_on: [Trigger; LEGS],
    /// Ticks since each foot last began to support (`t_cur − t_r`, `t_cur − t_l`).
    since_support: [u32; LEGS],
}

impl Default for Intention {
    fn default() -> Self {
        Self::new()
    }
}

/// (1)/(2) for the right foot, (3)/(4) for the left: the foot touches the floor.
fn contact(p: &WalkSupportConfig, s: &SensorView, leg: usize, hysteresis: f32) -> Condition {
    Condition::above(s.frf_heel[leg], p.alpha_heel[leg], hysteresis).or(Condition::above(
        s.frf_toe[leg],
        p.alpha_toe[leg],
        hysteresis,
    ))
}

/// (6) for the right foot, (8) for the left: the whole foot is unloaded.
fn unloaded(p: &WalkSupportConfig, s: &SensorView, leg: usize, hysteresis: f32) -> Condition {
    Condition::below(s.frf_heel[leg], p.beta_heel[leg], hysteresis).and(Condition::below(
        s.frf_toe[leg],
        p.beta_toe[leg],
        hysteresis,
    ))
}

impl Intention {
    /// Both legs standing.
    pub const fn new() -> Self {
        Self {
            phase: [Phase::Standing; LEGS],
            ticks: [0; LEGS],
            toe_off: [Trigger::new(Arming::Rising); LEGS],
            heel_on: [Trigger::new(Arming::Level); LEGS],
            since_support: [0; LEGS],
        }
    }

    /// A copy with its counters clamped at `limit` (state-space exploration).
    pub fn clamped(mut self, limit: u32) -> Self {
        self.ticks = self.ticks.map(|t| t.min(limit));
        self.since_support = self.since_support.map(|t| t.min(limit));
        self.toe_off = self.toe_off.map(|t| t.clamped(limit));
        self.heel_on = self.heel_on.map(|t| t.clamped(limit));
        self
    }

    fn enter(&mut self, leg: usize, phase: Phase) {
        self.phase[leg] = phase;
        self.ticks[leg] = 0;
        self.toe_off[leg].reset();
        self.heel_on[leg].reset();
    }

    /// One tick.
    pub fn step(&mut self, config: &Config, s: &SensorView) {
        let p = &config.walk_support;
        let d = config.debounce;
        let h = d.frf_hysteresis;
        for i in 0..LEGS {
            self.ticks[i] = self.ticks[i].saturating_add(1);
            self.since_support[i] = self.since_support[i].saturating_add(1);
        }
        // One body per leg, inlined with its leg known (left first, as the loop was). `h`
        // and `debounce`: the FRF hysteresis and the ticks a condition must hold.
        self.step_leg(Leg::Left, p, s, h, d.ticks);
        self.step_leg(Leg::Right, p, s, h, d.ticks);
        let both_support = self.phase.iter().all(|p| *p == Phase::Support);
        let waited = self.since_support.iter().any(|t| *t > p.t_wait_ticks);
        if both_support && waited {
            for i in 0..LEGS {
                self.enter(i, Phase::Standing);
            }
        }
    }

    /// The phase transitions of one leg.
    #[inline(always)]
    fn step_leg(&mut self, leg: Leg, p: &WalkSupportConfig, s: &SensorView, h: f32, debounce: u16) {
        let i = leg as usize;
        let o = leg.other() as usize;
        match self.phase[i] {
            Phase::Swing => {
                if self.ticks[i] >= p.swing_ticks {
                    self.enter(i, Phase::Landing);
                }
            }
            Phase::Landing => {
                if self.heel_on[i].update(contact(p, s, i, h), debounce) {
                    self.enter(i, Phase::Support);
                    self.since_support[i] = 0;
                }
            }
            Phase::Standing | Phase::Support => {
                let toe_off = self.toe_off[i].update(unloaded(p, s, i, h), debounce);
                let other_supports = matches!(self.phase[o], Phase::Standing | Phase::Support)
                    && contact(p, s, o, h).active;
                if toe_off && other_supports {
                    self.enter(i, Phase::Swing);
                    if self.phase[o] == Phase::Standing {
                        self.enter(o, Phase::Support);
                        self.since_support[o] = 0;
                    }
                }
            }
            _ => self.enter(i, Phase::Standing),
        }
    }

    /// The phase of a leg.
    pub fn phase(&self, leg: Leg) -> Phase {
        self.phase[leg as usize]
    }

    /// Ticks a leg has spent in its phase.
    pub fn phase_ticks(&self, leg: Leg) -> u32 {
        self.ticks[leg as usize]
    }

    /// True when a task switch is safe: both legs standing.
    pub fn is_safe(&self) -> bool {
        self.phase.iter().all(|p| *p == Phase::Standing)
    }
}
