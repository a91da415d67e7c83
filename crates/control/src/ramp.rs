//! The assist ramp: each rectangular assist step becomes a linear slope.
//!
//! Kawamoto & Sankai 2005 §4.1 generates the assist of each active mode "as a rectangular wave". A true step
//! of 24 N m would jerk the joint, so every change of the target torque is spread linearly over
//! exactly [`crate::config::RampConfig::assist_ticks`] ticks (default 50 ms): on the tick the
//! target changes, the ramp computes `(target − output) / ticks` and adds it each tick until
//! the target is reached. A target change in the middle of a ramp starts a new ramp from the
//! current output, so the output is continuous and its slope is bounded by
//! `|Δtarget| / assist_ticks`.

use exo_frames::JOINTS;

/// The ramp of one joint's assist torque.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Ramp {
    output: f32,
    target: f32,
    step: f32,
    remaining: u16,
}

impl Ramp {
    /// Moves one tick toward `target`; returns the ramped assist, N m.
    pub fn update(&mut self, target: f32, ticks: u16) -> f32 {
        if target != self.target {
            self.target = target;
            let n = ticks.max(1);
            self.step = (target - self.output) / f32::from(n);
            self.remaining = n;
        }
        if self.remaining > 0 {
            self.remaining -= 1;
            self.output = if self.remaining == 0 {
                self.target
            } else {
                self.output + self.step
            };
        }
        self.output
    }

    /// Drops to zero at once (the joint went to the safe torque: the next assist ramps in).
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// The current output, N m.
    pub fn output(&self) -> f32 {
        self.output
    }
}

/// One ramp per joint.
pub type Ramps = [Ramp; JOINTS];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_step_takes_exactly_the_configured_ticks() {
        let mut r = Ramp::default();
        let mut out = [0.0; 4];
        for o in &mut out {
            *o = r.update(8.0, 4);
        }
        assert_eq!(out, [2.0, 4.0, 6.0, 8.0]);
        assert_eq!(r.update(8.0, 4), 8.0);
    }

    #[test]
    fn a_new_target_mid_ramp_starts_from_the_current_output() {
        let mut r = Ramp::default();
        r.update(8.0, 4);
        r.update(8.0, 4); // 4.0
        let a = r.update(-4.0, 4); // (−4 − 4) / 4 = −2 per tick
        assert_eq!(a, 2.0);
        for _ in 0..3 {
            r.update(-4.0, 4);
        }
        assert_eq!(r.output(), -4.0);
    }
}
