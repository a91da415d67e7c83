//! Input checks: validation of every field, sequence tracking and staleness, and recovery
//! (docs/safety/hazards.md H-SENSOR-1, H-STREAM-1).
//!
//! Each tick either a frame arrives ([`InputMonitor::on_frame`]) or it does not
//! ([`InputMonitor::on_missing`]). The monitor decides which joints get the safe torque:
//!
//! - **Invalid field** (`exo_frames::validate` with `Config::sensors`): an invalid angle,
//!   measured velocity or interaction torque makes *that joint* safe; an invalid FRF makes
//!   *both joints of that leg* safe (and, in the controller, holds every phase sequence in its
//!   safe phase, because the other leg's timing reads that foot too); an invalid task code or
//!   velocity mask means a corrupt frame: all four joints safe. A joint leaves the safe torque
//!   after `recovery_frames` consecutive frames in which its readings are valid.
//! - **Stream fault**: a sequence gap (`seq > last + 1`, frames lost), a repeated or backward
//!   `seq`, or `stale_ticks` ticks in a row without a frame make *all joints* safe until
//!   `recovery_frames` consecutive in-order frames arrive. A repeated frame's data is not used.
//!   A backward `seq` (the sender restarted) becomes the new baseline so the stream can recover.
//!
//! Fewer than `stale_ticks` missing frames in a row are tolerated: the controller holds its
//! last command for those ticks (see [`crate::Controller::stale_tick`]).

use crate::config::Config;
use crate::phase::SensorView;
use exo_frames::{
    Fault, FaultFlags, FieldId, InvalidFields, JOINTS, Joint, LEGS, Leg, PreparedLimits,
    SensorFrame, validate_prepared,
};

/// The [`InvalidFields`] bits of every reading of a joint (angle, velocity, torque).
const fn joint_mask(joint: Joint) -> u32 {
    FieldId::Angle(joint).bit()
        | FieldId::Velocity(joint).bit()
        | FieldId::InteractionTorque(joint).bit()
}

/// The [`InvalidFields`] bits of a foot's FRF readings.
const fn foot_mask(leg: Leg) -> u32 {
    FieldId::FrfHeel(leg).bit() | FieldId::FrfToe(leg).bit()
}

// `InvalidFields::joint_invalid`/`foot_invalid` iterate over every field; on the tick path the
// same answers come from one AND with these masks (a third of the step's time otherwise).
const JOINT_MASK: [u32; JOINTS] = [
    joint_mask(Joint::LeftHip),
    joint_mask(Joint::LeftKnee),
    joint_mask(Joint::RightHip),
    joint_mask(Joint::RightKnee),
];
const FOOT_MASK: [u32; LEGS] = [foot_mask(Leg::Left), foot_mask(Leg::Right)];
const CORRUPT_MASK: u32 = FieldId::Task.bit() | FieldId::VelocityMask.bit();

/// The monitor's state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InputMonitor {
    last_seq: Option<u64>,
    stale_ticks: u32,
    seq_gaps: u32,
    stream_ok: bool,
    /// In-order frames since the stream's last fault, counted while it recovers.
    stream_run: u32,
    joint_ok: [bool; JOINTS],
    /// Valid frames since the joint's last invalid one, counted while it recovers.
    joint_run: [u32; JOINTS],
    view: SensorView,
}

/// The monitor's verdict on one tick.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Verdict {
    /// Faults detected this tick.
    pub faults: FaultFlags,
    /// Invalid fields of this tick's frame.
    pub invalid: InvalidFields,
    /// The frame's data is new and usable (false for a repeat or a missing frame).
    pub fresh: bool,
    /// The stream is trusted (no gap, repeat or staleness pending recovery).
    pub stream_ok: bool,
    /// Every FRF reading of this frame is valid.
    pub frf_ok: bool,
    /// Per joint: its readings of this frame are valid (for the compensation estimators).
    pub joint_valid: [bool; JOINTS],
    /// Per joint: safe because its own input is invalid or recovering.
    pub joint_invalid: [bool; JOINTS],
    /// The task code of the frame named a task.
    pub task_ok: bool,
}

impl Verdict {
    /// True if joint `j` must get the safe torque.
    pub fn safe(&self, j: usize) -> bool {
        !self.stream_ok || self.joint_invalid.get(j).copied().unwrap_or(true)
    }
}

impl Default for InputMonitor {
    fn default() -> Self {
        Self::new()
    }
}

impl InputMonitor {
    /// No frame seen yet; everything trusted until proven otherwise.
    pub const fn new() -> Self {
        Self {
            last_seq: None,
            stale_ticks: 0,
            seq_gaps: 0,
            stream_ok: true,
            stream_run: 0,
            joint_ok: [true; JOINTS],
            joint_run: [0; JOINTS],
            view: SensorView {
                frf_heel: [0.0; LEGS],
                frf_toe: [0.0; LEGS],
                angle: [0.0; JOINTS],
            },
        }
    }

    /// Consecutive ticks without a new frame.
    pub fn stale_ticks(&self) -> u32 {
        self.stale_ticks
    }

    /// Frames lost to sequence gaps since start (saturating).
    pub fn seq_gaps(&self) -> u32 {
        self.seq_gaps
    }

    /// The last valid reading of every field.
    pub fn view(&self) -> &SensorView {
        &self.view
    }

    /// True if the stream is trusted.
    pub fn stream_ok(&self) -> bool {
        self.stream_ok
    }

    fn stream_fault(&mut self) {
        self.stream_ok = false;
        self.stream_run = 0;
    }

    /// A tick without a new frame.
    pub fn on_missing(&mut self, config: &Config) -> Verdict {
        self.stale_ticks = self.stale_ticks.saturating_add(1);
        let mut v = Verdict {
            frf_ok: true,
            task_ok: true,
            ..Verdict::default()
        };
        if self.stale_ticks >= config.safety.stale_ticks {
            self.stream_fault();
            v.faults.set(Fault::StaleInput);
        }
        v.stream_ok = self.stream_ok;
        for j in 0..JOINTS {
            v.joint_invalid[j] = !self.joint_ok[j];
        }
        v
    }

    /// A new frame.
    pub fn on_frame(&mut self, frame: &SensorFrame, config: &Config) -> Verdict {
        let limits = PreparedLimits::new(&config.sensors);
        self.on_frame_judged(frame, config, &limits, InvalidFields::default())
    }

    /// A new frame, with the fields the plausibility checks ([`crate::plausibility`]) judged
    /// implausible: they are treated as invalid. `limits` are `config.sensors` prepared
    /// ([`PreparedLimits::new`], once per configuration in the controller's
    /// [`crate::derived::Derived`]).
    pub fn on_frame_judged(
        &mut self,
        frame: &SensorFrame,
        config: &Config,
        limits: &PreparedLimits,
        implausible: InvalidFields,
    ) -> Verdict {
        self.stale_ticks = 0;
        let mut v = Verdict::default();
        let mut in_order = true;
        if let Some(last) = self.last_seq {
            if frame.seq > last && frame.seq - last > 1 {
                let lost = frame.seq - last - 1;
                self.seq_gaps = self
                    .seq_gaps
                    .saturating_add(u32::try_from(lost).unwrap_or(u32::MAX));
                v.faults.set(Fault::SeqGap);
                in_order = false;
            } else if frame.seq <= last {
                v.faults.set(Fault::SeqRepeat);
                in_order = false;
            }
        }
        let repeat = v.faults.contains(Fault::SeqRepeat);
        self.last_seq = Some(frame.seq);
        let recovery = config.safety.recovery_frames;
        if in_order {
            // The runs count only while recovering: a fault restarts them from zero, so
            // what they counted while the stream (or the joint) was good is never read.
            if !self.stream_ok {
                self.stream_run = self.stream_run.saturating_add(1);
                self.stream_ok = self.stream_run >= recovery;
            }
        } else {
            self.stream_fault();
        }
        v.fresh = !repeat;
        v.stream_ok = self.stream_ok;

        let invalid = if repeat {
            InvalidFields::default()
        } else {
            InvalidFields(validate_prepared(frame, limits).0 | implausible.0)
        };
        v.invalid = invalid;
        if !repeat && invalid.is_empty() && self.joint_ok == [true; JOINTS] {
            // The usual tick: a new frame, every reading valid, every joint trusted already.
            // What the checks below would conclude, without going through them: nothing to
            // count (the runs count only while recovering) and the whole frame into the view.
            v.task_ok = true;
            v.frf_ok = true;
            v.joint_valid = [true; JOINTS];
            self.view = SensorView {
                frf_heel: frame.frf_heel,
                frf_toe: frame.frf_toe,
                angle: frame.angle,
            };
            return v;
        }
        v.task_ok = !invalid.contains(FieldId::Task);
        if !v.task_ok {
            v.faults.set(Fault::InvalidTask);
        }
        let corrupt = invalid.0 & CORRUPT_MASK != 0;
        v.frf_ok = invalid.0 & (FOOT_MASK[0] | FOOT_MASK[1]) == 0;
        for joint in Joint::ALL {
            let j = joint as usize;
            let mask = JOINT_MASK[j] | FOOT_MASK[joint.leg() as usize];
            let valid = !repeat && !corrupt && invalid.0 & mask == 0;
            v.joint_valid[j] = valid;
            if valid {
                if !self.joint_ok[j] {
                    self.joint_run[j] = self.joint_run[j].saturating_add(1);
                    self.joint_ok[j] = self.joint_run[j] >= recovery;
                }
            } else if !repeat {
                self.joint_ok[j] = false;
                self.joint_run[j] = 0;
            }
            v.joint_invalid[j] = !self.joint_ok[j];
        }
        if !invalid.is_empty() {
            v.faults.set(Fault::InvalidInput);
        }
        if v.fresh {
            self.update_view(frame, invalid);
        }
        v
    }

    fn update_view(&mut self, frame: &SensorFrame, invalid: InvalidFields) {
        for joint in Joint::ALL {
            let j = joint as usize;
            if !invalid.contains(FieldId::Angle(joint)) {
                self.view.angle[j] = frame.angle[j];
            }
        }
        for leg in Leg::ALL {
            let l = leg as usize;
            if !invalid.contains(FieldId::FrfHeel(leg)) {
                self.view.frf_heel[l] = frame.frf_heel[l];
            }
            if !invalid.contains(FieldId::FrfToe(leg)) {
                self.view.frf_toe[l] = frame.frf_toe[l];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_masks_agree_with_invalid_fields() {
        for field in FieldId::ALL {
            let bad = InvalidFields(field.bit());
            for joint in Joint::ALL {
                let by_mask = bad.0 & JOINT_MASK[joint as usize] != 0;
                assert_eq!(by_mask, bad.joint_invalid(joint), "{field:?} {joint:?}");
            }
            for leg in Leg::ALL {
                let by_mask = bad.0 & FOOT_MASK[leg as usize] != 0;
                assert_eq!(by_mask, bad.foot_invalid(leg), "{field:?} {leg:?}");
            }
        }
    }
}
