//! Overrun supervision: what the firmware does when a tick does not finish before the next.
//!
//! A tick has overrun when, at its end, the next tick's timer event is already pending. The
//! following torque frame carries [`Fault::Overrun`]; [`OVERRUN_LIMIT`] overruns in a row put
//! every joint on zero torque with [`Fault::OverrunSafe`] (the controller keeps stepping, so
//! its state stays current), which is released only after [`RECOVERY_TICKS`] ticks in a row
//! finish on time.
//!
//! Pure logic with no hardware access: the firmware, the host controller process and xtask's
//! host reference all run it through [`crate::TickDriver`], so the expected frames of an
//! injected overrun follow exactly the rules the image applies.

use exo_frames::{Fault, JOINTS, JointMode, TorqueFrame};

/// Consecutive overruns that force zero torque.
pub const OVERRUN_LIMIT: u32 = 3;
/// Consecutive on-time ticks that release the overrun safe state.
pub const RECOVERY_TICKS: u32 = 100;

/// Counts overruns and decides when the torque is forced to zero.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OverrunSupervisor {
    /// Overruns since boot.
    pub total: u32,
    /// Overruns in a row up to the last tick.
    pub consecutive: u32,
    /// On-time ticks in a row while in the safe state.
    clean: u32,
    /// The last tick overran.
    last_overran: bool,
    /// Zero torque is forced.
    safe: bool,
}

impl OverrunSupervisor {
    /// A supervisor that has seen no tick.
    pub const fn new() -> Self {
        Self {
            total: 0,
            consecutive: 0,
            clean: 0,
            last_overran: false,
            safe: false,
        }
    }

    /// Marks and, in the safe state, overrides the torque frame of this tick before it goes out.
    pub fn apply(&self, frame: &mut TorqueFrame) {
        if self.last_overran {
            frame.faults |= Fault::Overrun.bit();
        }
        if self.safe {
            frame.faults |= Fault::OverrunSafe.bit();
            frame.torque = [0.0; JOINTS];
            frame.mode = [JointMode::Safe.code(); JOINTS];
        }
    }

    /// Records how the tick ended: `overran` is true if the next tick was already due.
    pub fn end_tick(&mut self, overran: bool) {
        self.last_overran = overran;
        if overran {
            self.total = self.total.saturating_add(1);
            self.consecutive = self.consecutive.saturating_add(1);
            self.clean = 0;
            if self.consecutive >= OVERRUN_LIMIT {
                self.safe = true;
            }
        } else {
            self.consecutive = 0;
            if self.safe {
                self.clean += 1;
                if self.clean >= RECOVERY_TICKS {
                    self.safe = false;
                    self.clean = 0;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use exo_frames::FaultFlags;

    fn frame() -> TorqueFrame {
        TorqueFrame {
            torque: [1.0, -2.0, 3.0, -4.0],
            mode: [JointMode::Active.code(); 4],
            ..TorqueFrame::default()
        }
    }

    /// Runs one tick: the frame as it goes out, then the tick's end.
    fn tick(s: &mut OverrunSupervisor, overran: bool) -> TorqueFrame {
        let mut f = frame();
        s.apply(&mut f);
        s.end_tick(overran);
        f
    }

    #[test]
    fn a_lone_overrun_flags_only_the_next_frame() {
        let mut s = OverrunSupervisor::new();
        assert_eq!(tick(&mut s, true), frame());
        let next = tick(&mut s, false);
        assert!(FaultFlags(next.faults).contains(Fault::Overrun));
        assert!(!FaultFlags(next.faults).contains(Fault::OverrunSafe));
        assert_eq!(next.torque, frame().torque);
        assert_eq!(tick(&mut s, false), frame());
        assert_eq!(s.total, 1);
    }

    #[test]
    fn consecutive_overruns_force_zero_torque_until_recovery() {
        let mut s = OverrunSupervisor::new();
        for _ in 0..OVERRUN_LIMIT - 1 {
            let f = tick(&mut s, true);
            assert!(!FaultFlags(f.faults).contains(Fault::OverrunSafe));
        }
        tick(&mut s, true); // the limit is reached at the end of this tick
        let safe = tick(&mut s, false);
        assert!(FaultFlags(safe.faults).contains(Fault::OverrunSafe));
        assert!(FaultFlags(safe.faults).contains(Fault::Overrun));
        assert_eq!(safe.torque, [0.0; 4]);
        assert_eq!(safe.mode, [JointMode::Safe.code(); 4]);
        // Still safe until RECOVERY_TICKS on-time ticks in a row (one was just counted).
        for _ in 1..RECOVERY_TICKS {
            assert_eq!(tick(&mut s, false).torque, [0.0; 4]);
        }
        assert_eq!(tick(&mut s, false), frame());
    }

    #[test]
    fn an_overrun_during_recovery_restarts_it() {
        let mut s = OverrunSupervisor::new();
        for _ in 0..OVERRUN_LIMIT {
            tick(&mut s, true);
        }
        for _ in 0..RECOVERY_TICKS / 2 {
            tick(&mut s, false);
        }
        tick(&mut s, true);
        for _ in 0..RECOVERY_TICKS - 1 {
            tick(&mut s, false);
        }
        assert_eq!(tick(&mut s, false).torque, [0.0; 4], "recovery restarted");
        assert_eq!(tick(&mut s, false), frame());
    }
}
