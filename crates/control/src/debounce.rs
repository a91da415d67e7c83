//! The debounce and hysteresis rule for every threshold transition.
//!
//! FRF sensors are noisy, and a threshold crossed by noise would make a phase chatter. Every
//! transition therefore goes through a [`Trigger`]:
//!
//! 1. **Debounce**: the condition (for example `f_lf > V_lf`) must hold for
//!    [`crate::config::DebounceConfig::ticks`] consecutive ticks (default 5 = 5 ms). The
//!    transition fires on the last of them; a single tick where it fails restarts the count.
//! 2. **Arming** ([`Arming::Rising`], for cyclic sequences): the transition can only fire after
//!    the signal has been on the far side of the threshold by more than the hysteresis band
//!    (default 20 N, 0.02 rad) since the phase was entered. "Exceeds" thus means "crosses", so
//!    a foot that stays loaded cannot fire the same transition again on the next cycle, and
//!    noise smaller than the band cannot re-arm it.
//!
//! [`Arming::Level`] transitions (the one-way stand-up sequence, heel-on) are armed from the
//! start and fire on the level alone. Comparisons with NaN are false, so an invalid value can
//! neither fire nor arm a trigger.

/// When a [`Trigger`] may fire.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Arming {
    /// The condition alone fires (after the debounce).
    Level,
    /// The signal must first be released (beyond the hysteresis band) since the reset.
    Rising,
}

/// One debounced, optionally armed, threshold transition.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Trigger {
    arming: Arming,
    armed: bool,
    count: u16,
}

/// A threshold condition of one tick: whether it holds, and whether the signal is released
/// (beyond the hysteresis band on the other side).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Condition {
    /// The condition holds this tick.
    pub active: bool,
    /// The signal is beyond the hysteresis band on the inactive side.
    pub released: bool,
}

impl Condition {
    /// `x > threshold`, released below `threshold − hysteresis`.
    pub fn above(x: f32, threshold: f32, hysteresis: f32) -> Self {
        Self {
            active: x > threshold,
            released: x < threshold - hysteresis,
        }
    }

    /// `x < threshold`, released above `threshold + hysteresis`.
    pub fn below(x: f32, threshold: f32, hysteresis: f32) -> Self {
        Self {
            active: x < threshold,
            released: x > threshold + hysteresis,
        }
    }

    /// Both conditions hold; released when either is.
    pub fn and(self, other: Condition) -> Self {
        Self {
            active: self.active && other.active,
            released: self.released || other.released,
        }
    }

    /// Either condition holds; released when both are.
    pub fn or(self, other: Condition) -> Self {
        Self {
            active: self.active || other.active,
            released: self.released && other.released,
        }
    }
}

impl Trigger {
    /// A trigger just reset (as on entering a phase).
    pub const fn new(arming: Arming) -> Self {
        Self {
            arming,
            armed: matches!(arming, Arming::Level),
            count: 0,
        }
    }

    /// True once the signal has been released since the reset (always for [`Arming::Level`]).
    pub fn armed(&self) -> bool {
        self.armed
    }

    /// A copy with the debounce count clamped at `limit` (see `PhaseClock::clamped`).
    pub fn clamped(mut self, limit: u32) -> Self {
        self.count = self.count.min(u16::try_from(limit).unwrap_or(u16::MAX));
        self
    }

    /// Forgets the history (a phase was entered).
    pub fn reset(&mut self) {
        *self = Self::new(self.arming);
    }

    /// Feeds one tick; true on the tick the transition fires (and every later tick the
    /// condition keeps holding, until [`Trigger::reset`]).
    pub fn update(&mut self, condition: Condition, ticks: u16) -> bool {
        if condition.released {
            self.armed = true;
        }
        // An inactive condition resets the count, and a count of zero never fires (the
        // threshold is at least 1): only an active one is compared.
        if condition.active {
            self.count = self.count.saturating_add(1);
            self.armed && self.count >= ticks.max(1)
        } else {
            self.count = 0;
            false
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fires_after_n_consecutive_ticks() {
        let mut t = Trigger::new(Arming::Level);
        let c = |x| Condition::above(x, 100.0, 10.0);
        assert!(!t.update(c(101.0), 3));
        assert!(!t.update(c(101.0), 3));
        assert!(!t.update(c(99.0), 3)); // a dip restarts the count
        assert!(!t.update(c(101.0), 3));
        assert!(!t.update(c(101.0), 3));
        assert!(t.update(c(101.0), 3));
    }

    #[test]
    fn rising_needs_a_release_beyond_the_band() {
        let mut t = Trigger::new(Arming::Rising);
        let c = |x| Condition::above(x, 100.0, 10.0);
        for _ in 0..10 {
            assert!(!t.update(c(150.0), 1));
        }
        assert!(!t.update(c(95.0), 1)); // inside the band: not released
        assert!(!t.update(c(150.0), 1));
        assert!(!t.update(c(89.0), 1)); // released
        assert!(t.update(c(150.0), 1));
    }

    #[test]
    fn nan_neither_fires_nor_arms() {
        let mut t = Trigger::new(Arming::Rising);
        for _ in 0..10 {
            assert!(!t.update(Condition::above(f32::NAN, 1.0, 0.0), 1));
        }
        assert!(!t.update(Condition::above(2.0, 1.0, 0.0), 1));
    }
}
