//! Plausibility checks: readings that pass validation one by one (finite, in range) but that
//! no working sensor could give together (docs/safety/hazards.md H-SENSOR-2, H-SENSOR-3,
//! H-STREAM-2).
//!
//! A real sensor's reading changes while the limb it measures moves: an encoder counts, a load
//! cell's noise moves its last bits. So, on every new frame (a repeated `seq` is not judged):
//!
//! - **frozen encoder**: a joint's angle bit-identical over `encoder_frozen_frames` frames in
//!   which its tachometer reads more than `moving_velocity`;
//! - **stuck FRF**: a load cell's non-zero reading bit-identical over `frf_stuck_frames` frames
//!   in which a joint of its leg moves that fast (an unloaded cell legitimately reads exactly 0,
//!   clipped, so 0 is never judged stuck: a stuck-at-zero or pulled cell looks like a foot in
//!   the air, whose effect the timeouts and the monitor bound);
//! - **frozen stream**: every reading of the frame (angles, velocities, torques, FRFs)
//!   bit-identical over `stream_frozen_frames` frames in which some joint reads as moving
//!   (new sequence numbers carrying old data, a sender whose buffer stopped refreshing).
//!
//! Frames without movement neither count nor clear: a count clears only when the reading
//! changes. So a sensor found stuck stays implausible, even while the wearer pauses, until its
//! reading changes; then the usual `recovery_frames` apply. Without a tachometer
//! (`velocity_measured`) a joint never reads as moving and nothing is judged.
//!
//! A judged reading is handed to the input checks as an invalid field, so it takes the path
//! every invalid reading takes: its joint (angle) or leg (FRF) gets the safe torque through the
//! rate limit and the sequences their safe phase, the same tick, flagged
//! [`exo_frames::Fault::Implausible`]. The cost is a few comparisons of bit patterns per reading
//! and tick: no arithmetic beyond an absolute value.

use crate::config::PlausibilityConfig;
use exo_frames::{FieldId, InvalidFields, JOINTS, Joint, LEGS, Leg, SensorFrame};

/// Readings compared for the frozen-stream check: 4 angles, 4 velocities, 4 torques, 4 FRFs.
const READINGS: usize = 4 * JOINTS;

/// The checks' memory.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Plausibility {
    last_seq: Option<u64>,
    previous: [u32; READINGS],
    angle_same: [u16; JOINTS],
    /// Heel then toe, per leg.
    frf_same: [[u16; 2]; LEGS],
    stream_same: u16,
}

impl Default for Plausibility {
    fn default() -> Self {
        Self::new()
    }
}

/// Counts one more frame, saturating.
fn bump(n: &mut u16) {
    *n = n.saturating_add(1);
}

impl Plausibility {
    /// Nothing seen yet.
    pub const fn new() -> Self {
        Self {
            last_seq: None,
            previous: [0; READINGS],
            angle_same: [0; JOINTS],
            frf_same: [[0; 2]; LEGS],
            stream_same: 0,
        }
    }

    /// Judges a new frame: the readings found implausible, as invalid fields.
    ///
    /// One pass over the readings, comparing each with its last value and storing it in place
    /// (it runs every tick on the M4F: no frame-sized temporaries). Whether any reading changed
    /// is the OR of every reading's bits XOR its last bits (non-zero exactly when one differs),
    /// so the frozen-stream check costs one OR a reading.
    pub fn check(&mut self, f: &SensorFrame, c: &PlausibilityConfig) -> InvalidFields {
        if self.last_seq == Some(f.seq) {
            return self.verdict(c);
        }
        let first = self.last_seq.is_none();
        self.last_seq = Some(f.seq);
        let mut diff = 0u32;
        let mut moving = [false; JOINTS];
        for (j, moving_j) in moving.iter_mut().enumerate() {
            *moving_j = f.velocity_is_measured(j) && f.velocity[j].abs() > c.moving_velocity;
            let angle = f.angle[j].to_bits();
            let angle_diff = angle ^ self.previous[j];
            diff |= angle_diff;
            if angle_diff != 0 {
                self.angle_same[j] = 0;
            } else if *moving_j && !first {
                bump(&mut self.angle_same[j]);
            }
            self.previous[j] = angle;
            diff |= self.replace(JOINTS + j, f.velocity[j]);
            diff |= self.replace(2 * JOINTS + j, f.interaction_torque[j]);
        }
        for leg in Leg::ALL {
            let l = leg as usize;
            let leg_moving = moving[leg.hip() as usize] || moving[leg.knee() as usize];
            let count = leg_moving && !first;
            diff |= self.frf(l, 0, f.frf_heel[l], count);
            diff |= self.frf(l, 1, f.frf_toe[l], count);
        }
        if first {
            return InvalidFields::default();
        }
        if diff != 0 {
            self.stream_same = 0;
        } else if moving.iter().any(|m| *m) {
            bump(&mut self.stream_same);
        }
        // With every count at zero (the usual tick: each reading changed) only a threshold of
        // zero, which `Config::validate` rejects, could judge a reading: then `verdict` says
        // so, as it would for any count.
        let zero_threshold = c
            .frf_stuck_frames
            .min(c.encoder_frozen_frames)
            .min(c.stream_frozen_frames)
            == 0;
        if self.counting() || zero_threshold {
            self.verdict(c)
        } else {
            InvalidFields::default()
        }
    }

    /// True if some count is above zero: the usual tick, every reading changing, has none.
    fn counting(&self) -> bool {
        let mut any = self.stream_same;
        for n in self.angle_same {
            any |= n;
        }
        for [heel, toe] in self.frf_same {
            any |= heel | toe;
        }
        any != 0
    }

    /// Stores reading `i` of the frame; returns its bits XOR the last ones (0: unchanged).
    #[inline(always)]
    fn replace(&mut self, i: usize, reading: f32) -> u32 {
        let bits = reading.to_bits();
        let diff = bits ^ self.previous[i];
        self.previous[i] = bits;
        diff
    }

    /// Stores load cell `s` (0 heel, 1 toe) of leg `l` and counts its stuck frames (`count`:
    /// a joint of the leg moves, and this is not the first frame); returns its bits XOR the
    /// last ones.
    #[inline(always)]
    fn frf(&mut self, l: usize, s: usize, reading: f32, count: bool) -> u32 {
        let bits = reading.to_bits();
        let diff = self.replace(3 * JOINTS + 2 * l + s, reading);
        if diff != 0 || bits == 0 {
            self.frf_same[l][s] = 0;
        } else if count {
            bump(&mut self.frf_same[l][s]);
        }
        diff
    }

    fn verdict(&self, c: &PlausibilityConfig) -> InvalidFields {
        let mut bad = 0u32;
        if u32::from(self.stream_same) >= c.stream_frozen_frames {
            for j in Joint::ALL {
                bad |= FieldId::Angle(j).bit();
            }
            for l in Leg::ALL {
                bad |= FieldId::FrfHeel(l).bit() | FieldId::FrfToe(l).bit();
            }
        }
        for j in Joint::ALL {
            if u32::from(self.angle_same[j as usize]) >= c.encoder_frozen_frames {
                bad |= FieldId::Angle(j).bit();
            }
        }
        for l in Leg::ALL {
            let same = self.frf_same[l as usize];
            if u32::from(same[0]) >= c.frf_stuck_frames {
                bad |= FieldId::FrfHeel(l).bit();
            }
            if u32::from(same[1]) >= c.frf_stuck_frames {
                bad |= FieldId::FrfToe(l).bit();
            }
        }
        InvalidFields(bad)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(seq: u64) -> SensorFrame {
        let x = seq as f32 * 1e-3;
        SensorFrame {
            seq,
            angle: [0.1 + x, 0.2 + x, 0.3 + x, 0.4 + x],
            velocity: [1.0; JOINTS],
            velocity_measured: 0x0f,
            frf_heel: [300.0 + x, 310.0 + x],
            frf_toe: [200.0 + x, 210.0 + x],
            ..SensorFrame::default()
        }
    }

    /// The shortcut for a tick with no count running must give `verdict`'s answer: nothing
    /// under thresholds of one or more, and under a threshold of zero (which the configuration
    /// rejects) the readings that threshold judges at a count of zero.
    #[test]
    fn a_tick_without_counts_judges_as_the_thresholds_say() {
        let usual = PlausibilityConfig::default();
        let zero_encoder = PlausibilityConfig {
            encoder_frozen_frames: 0,
            ..usual
        };
        let zero_frf = PlausibilityConfig {
            frf_stuck_frames: 0,
            ..usual
        };
        let angles = Joint::ALL
            .iter()
            .fold(0, |b, j| b | FieldId::Angle(*j).bit());
        let frfs = Leg::ALL.iter().fold(0, |b, l| {
            b | FieldId::FrfHeel(*l).bit() | FieldId::FrfToe(*l).bit()
        });
        for (config, expected) in [(usual, 0), (zero_encoder, angles), (zero_frf, frfs)] {
            let mut p = Plausibility::new();
            p.check(&frame(0), &config);
            for seq in 1..5 {
                let judged = p.check(&frame(seq), &config);
                assert!(!p.counting());
                assert_eq!(judged.0, expected, "{config:?}");
                assert_eq!(judged, p.verdict(&config));
            }
        }
    }
}
