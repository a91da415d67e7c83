//! The safety envelope and input checks: invalid fields (NaN, ±inf, negative FRF, angle beyond
//! the mechanical range), sequence gaps and repeats, stale ticks, recovery, rejected task
//! switches, torque/rate limits and the angle fade.

mod common;
use common::{Rig, frame, phase};
use exo_control::Config;
use exo_control::frames::{
    Fault, FaultFlags, Joint, JointMode, Leg, Phase, SensorFrame, Task, TorqueFrame, safety_bits,
};

const RECOVERY: usize = 10;

fn faults(out: &TorqueFrame) -> FaultFlags {
    out.fault_flags()
}

/// Stand-up phase 2 (all four joints active, ±24 N m): a state where every joint has torque.
/// Seated (20 N on the heels) until phase 1 is armed, then the trunk leans forward.
fn rig_in_stand_up_phase_2() -> (Rig, SensorFrame) {
    let mut rig = Rig::default_config();
    let seated = frame(Task::StandUp, [1.5, 1.5, 1.5, 1.5], [20.0, 20.0], [20.0; 2]);
    rig.run(600, &seated);
    let f = frame(
        Task::StandUp,
        [1.5, 1.5, 1.5, 1.5],
        [100.0, 100.0],
        [20.0; 2],
    );
    rig.run(100, &f);
    assert_eq!(rig.diag().phase, [Phase::P2.code(); 2]);
    assert_eq!(rig.diag().commanded, [24.0, -24.0, 24.0, -24.0]);
    (rig, f)
}

#[test]
fn a_nan_angle_puts_that_joint_on_the_safe_torque_until_it_recovers() {
    let (mut rig, good) = rig_in_stand_up_phase_2();
    let mut bad = good;
    bad.angle[Joint::LeftKnee as usize] = f32::NAN;
    let out = rig.step(&bad);
    assert!(faults(&out).contains(Fault::InvalidInput));
    assert_eq!(out.mode[1], JointMode::Safe.code());
    assert_eq!(out.mode[0], JointMode::Active.code());
    assert_ne!(rig.diag().safety[1] & safety_bits::SAFE_INVALID, 0);
    assert_ne!(rig.diag().invalid_fields, 0);
    // The safe torque (0) is reached through the rate limit, 1 N m per tick.
    assert_eq!(out.torque, [24.0, -23.0, 24.0, -24.0]);
    let out = rig.run(30, &bad);
    assert_eq!(out.torque, [24.0, 0.0, 24.0, -24.0]);
    // Valid again: safe for RECOVERY − 1 more frames, then the assist ramps back in.
    let out = rig.run(RECOVERY - 1, &good);
    assert_eq!(out.mode[1], JointMode::Safe.code());
    let out = rig.step(&good);
    assert_eq!(out.mode[1], JointMode::Active.code());
    assert!(faults(&out).is_empty());
}

#[test]
fn infinite_interaction_torque_is_invalid() {
    let (mut rig, good) = rig_in_stand_up_phase_2();
    let mut bad = good;
    bad.interaction_torque[Joint::RightHip as usize] = f32::INFINITY;
    let out = rig.step(&bad);
    assert_eq!(out.mode[2], JointMode::Safe.code());
    assert!(faults(&out).contains(Fault::InvalidInput));
    bad.interaction_torque[2] = f32::NEG_INFINITY;
    assert_eq!(rig.step(&bad).mode[2], JointMode::Safe.code());
}

#[test]
fn an_angle_beyond_the_mechanical_range_is_invalid() {
    let (mut rig, good) = rig_in_stand_up_phase_2();
    let mut bad = good;
    bad.angle[Joint::RightHip as usize] = 2.3; // mechanical stop 2.2 rad
    let out = rig.step(&bad);
    assert_eq!(out.mode[2], JointMode::Safe.code());
    assert_eq!(out.mode[3], JointMode::Active.code());
}

#[test]
fn a_negative_frf_makes_that_leg_safe_and_resets_the_sequence() {
    let mut rig = Rig::default_config();
    // Walking: right leg in phase 1 (the left foot in the air, then its heel strike).
    let f = |lh: f32| frame(Task::Walk, [0.0; 4], [lh, 300.0], [100.0, 300.0]);
    rig.run(10, &frame(Task::Walk, [0.0; 4], [0.0, 300.0], [0.0, 300.0]));
    rig.run(10, &f(300.0));
    assert_eq!(rig.diag().phase[1], Phase::P1.code());
    let out = rig.step(&f(-50.0)); // below frf_min = −5 N
    assert!(faults(&out).contains(Fault::InvalidInput));
    assert_eq!(out.mode[0], JointMode::Safe.code());
    assert_eq!(out.mode[1], JointMode::Safe.code());
    assert_eq!(out.mode[2], JointMode::Free.code());
    // The right leg's timing reads the left foot: its sequence is back in the safe phase.
    assert_eq!(phase(&out, Leg::Right), Phase::Idle);
    // FRF beyond full scale is invalid too.
    let out = rig.step(&f(2500.0));
    assert_eq!(out.mode[0], JointMode::Safe.code());
}

#[test]
fn a_sequence_gap_forces_the_safe_torque_then_recovers() {
    let (mut rig, good) = rig_in_stand_up_phase_2();
    rig.seq += 4; // four frames lost
    let out = rig.step(&good);
    assert!(faults(&out).contains(Fault::SeqGap));
    assert!(faults(&out).contains(Fault::StaleInput));
    assert_eq!(rig.diag().seq_gaps, 4);
    assert_eq!(out.mode, [JointMode::Safe.code(); 4]);
    assert_ne!(rig.diag().safety[0] & safety_bits::SAFE_STALE, 0);
    let out = rig.run(RECOVERY - 1, &good);
    assert_eq!(out.mode, [JointMode::Safe.code(); 4]);
    assert!(faults(&out).contains(Fault::StaleInput));
    let out = rig.step(&good);
    assert!(!faults(&out).contains(Fault::StaleInput));
    assert!(!faults(&out).contains(Fault::SeqGap));
    // Recovery restarts the sequence from its safe phase (the posture says: sitting, phase 1),
    // and phase 2 comes back through its own trigger.
    assert_ne!(out.mode, [JointMode::Safe.code(); 4]);
}

#[test]
fn a_repeated_seq_forces_the_safe_torque() {
    let (mut rig, good) = rig_in_stand_up_phase_2();
    let mut again = good;
    again.seq = rig.seq; // the same seq as the last frame
    let out = rig.controller.step(&again);
    assert!(faults(&out).contains(Fault::SeqRepeat));
    assert_eq!(out.mode, [JointMode::Safe.code(); 4]);
    // Backward seq (a restarted sender) becomes the new baseline and recovers.
    let mut back = good;
    for s in 1..=RECOVERY as u64 + 1 {
        back.seq = s;
        rig.controller.step(&back);
    }
    let d = rig.controller.diagnostics();
    let f = FaultFlags(d.faults);
    assert!(!f.contains(Fault::SeqRepeat) && !f.contains(Fault::StaleInput));
    assert_ne!(d.mode, [JointMode::Safe.code(); 4]);
}

#[test]
fn missing_frames_hold_then_go_safe_then_recover() {
    let config = Config::default();
    let (mut rig, good) = rig_in_stand_up_phase_2();
    // Below the limit: the last command is held, no fault.
    for _ in 0..config.safety.stale_ticks - 1 {
        let out = rig.controller.stale_tick();
        assert_eq!(out.torque, [24.0, -24.0, 24.0, -24.0]);
        assert!(faults(&out).is_empty());
    }
    let out = rig.controller.stale_tick();
    assert!(faults(&out).contains(Fault::StaleInput));
    assert_eq!(out.mode, [JointMode::Safe.code(); 4]);
    assert_eq!(rig.diag().stale_ticks, config.safety.stale_ticks);
    assert_eq!(out.torque, [23.0, -23.0, 23.0, -23.0]);
    for _ in 0..100 {
        rig.controller.stale_tick();
    }
    assert_eq!(rig.diag().commanded, [0.0; 4]);
    // Frames return (the sender stalled, so seq continues): recovery after RECOVERY frames.
    let out = rig.run(RECOVERY - 1, &good);
    assert_eq!(out.mode, [JointMode::Safe.code(); 4]);
    let out = rig.step(&good);
    assert!(!faults(&out).contains(Fault::StaleInput));
    assert_ne!(out.mode[0], JointMode::Safe.code());
}

#[test]
fn task_switches_are_refused_outside_a_safe_phase() {
    let (mut rig, mut f) = rig_in_stand_up_phase_2();
    f.task = Task::Walk.code();
    let out = rig.step(&f);
    assert!(faults(&out).contains(Fault::TaskSwitchRejected));
    assert_eq!(out.task, Task::StandUp.code());
    assert_eq!(rig.diag().requested_task, Task::Walk.code());
    // Stand up finishes (phase 4, static): now the switch is accepted.
    let mut standing = frame(Task::StandUp, [0.0; 4], [400.0; 2], [100.0; 2]);
    rig.run(10, &standing);
    standing.frf_heel = [100.0; 2];
    rig.run(10, &standing);
    assert_eq!(rig.diag().phase, [Phase::P4.code(); 2]);
    standing.task = Task::Walk.code();
    let out = rig.step(&standing);
    assert!(!faults(&out).contains(Fault::TaskSwitchRejected));
    assert_eq!(out.task, Task::Walk.code());
}

#[test]
fn an_invalid_task_code_is_a_fault_and_the_task_is_kept() {
    let (mut rig, mut f) = rig_in_stand_up_phase_2();
    f.task = 77;
    let out = rig.step(&f);
    assert!(faults(&out).contains(Fault::InvalidTask));
    assert_eq!(out.task, Task::StandUp.code());
    assert_eq!(out.mode, [JointMode::Safe.code(); 4]);
}

#[test]
fn the_torque_limit_and_rate_limit_bound_a_large_pd_error() {
    let mut rig = Rig::default_config();
    // Walking support standing, but the knees measured at 1.5 rad: K · 1.5 = 150 N m wanted.
    let f = frame(
        Task::WalkSupport,
        [0.0, 1.5, 0.0, 1.5],
        [100.0; 2],
        [300.0; 2],
    );
    let mut last = [0.0f32; 4];
    for _ in 0..200 {
        let out = rig.step(&f);
        for (t, l) in out.torque.iter().zip(&last) {
            assert!((t - l).abs() <= 1.0 + 1e-5);
            assert!(t.abs() <= 40.0);
        }
        last = out.torque;
    }
    assert_eq!(last[1], -40.0);
    assert!(rig.diag().requested[1] < -100.0);
    assert_ne!(rig.diag().safety[1] & safety_bits::TORQUE_LIMITED, 0);
    assert!(faults(&rig.step(&f)).contains(Fault::TorqueLimited));
}

#[test]
fn assist_toward_an_angle_limit_fades() {
    let mut rig = Rig::default_config();
    // Stand-up phase 2 flexes the hip; at 1.95 rad the 2.0 rad limit is half a band away.
    rig.run(
        600,
        &frame(Task::StandUp, [1.95, 1.5, 1.5, 1.5], [20.0; 2], [20.0; 2]),
    );
    let f = frame(Task::StandUp, [1.95, 1.5, 1.5, 1.5], [100.0; 2], [20.0; 2]);
    let out = rig.run(100, &f);
    assert!((out.torque[0] - 12.0).abs() < 1e-3, "{}", out.torque[0]);
    assert_eq!(out.torque[2], 24.0);
    assert!(faults(&out).contains(Fault::AngleLimit));
    assert_ne!(rig.diag().safety[0] & safety_bits::ANGLE_FADE, 0);
    // The knee's extension assist points away from its upper limit and is not faded.
    assert_eq!(out.torque[1], -24.0);
}

#[test]
fn the_same_inputs_give_bit_identical_outputs() {
    let mut a = Rig::default_config();
    let mut b = Rig::default_config();
    for k in 0..3000u32 {
        let x = (k % 700) as f32;
        let f = frame(
            Task::WalkSupport,
            [0.001 * x, 0.002 * x, -0.001 * x, 0.0005 * x],
            [x, 700.0 - x],
            [700.0 - x, x],
        );
        let (oa, ob) = (a.step(&f), b.step(&f));
        assert_eq!(oa, ob);
        assert_eq!(a.diag(), b.diag());
    }
}
