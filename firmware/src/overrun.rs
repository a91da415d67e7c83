//! Overrun supervision: what the firmware does when a tick does not finish before the next.
//!
//! A tick has overrun when, at its end, the next tick's timer event is already pending. The
//! following torque frame carries [`Fault::Overrun`]; [`OVERRUN_LIMIT`] overruns in a row put
//! every joint on zero torque with [`Fault::OverrunSafe`] (the controller keeps stepping, so
//! its state stays current), which is released only after [`RECOVERY_TICKS`] ticks in a row
//! finish on time.
//!
//! Pure logic with no hardware access: `cargo xtask qemu` compiles this same file into the host
//! reference so the expected frames of an injected overrun follow exactly these rules.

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
