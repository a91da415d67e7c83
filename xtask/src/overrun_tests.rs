//! Host tests of the firmware's overrun rules (`firmware/src/overrun.rs`, compiled into xtask).

use crate::overrun::{OVERRUN_LIMIT, OverrunSupervisor, RECOVERY_TICKS};
use exo_frames::{Fault, FaultFlags, JointMode, TorqueFrame};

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
