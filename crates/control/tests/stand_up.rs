//! HAL-3 standing up (Kawamoto & Sankai 2005, §3.3.2, §4.2.2): 60 N, 80 % of V_max (350 N),
//! 0.1 rad, from the right foot's rear FRF and the right hip angle; 24 N m assist in phases 2
//! and 3; and the re-arm and abort rules of the hazard log (H-STAND-1 … 3).

mod common;
use common::{Rig, frame, phase};
use exo_control::Config;
use exo_control::frames::{Joint, JointMode, Leg, Phase, SensorFrame, Task, TorqueFrame};

const DEBOUNCE: usize = 5;
const REARM: usize = 500;

/// Both legs at `hip` / `knee`, `right_heel` N on both heels, 30 N on the toes.
fn sit(hip: f32, knee: f32, right_heel: f32) -> SensorFrame {
    frame(
        Task::StandUp,
        [hip, knee, hip, knee],
        [right_heel, right_heel],
        [30.0, 30.0],
    )
}

/// Steps `frame` DEBOUNCE − 1 times expecting `before`, then once expecting `after`.
fn expect_shift(rig: &mut Rig, f: &SensorFrame, before: Phase, after: Phase) {
    for _ in 0..DEBOUNCE - 1 {
        let out = rig.step(f);
        assert_eq!(phase(&out, Leg::Right), before);
        assert_eq!(phase(&out, Leg::Left), before);
    }
    let out = rig.step(f);
    assert_eq!(phase(&out, Leg::Right), after);
    assert_eq!(phase(&out, Leg::Left), after);
}

/// Moves hip and knee linearly from `from` to `to` over `ticks`, the right heel at `heel` N;
/// returns the last output.
fn glide(rig: &mut Rig, from: (f32, f32), to: (f32, f32), ticks: usize, heel: f32) -> TorqueFrame {
    let mut out = TorqueFrame::default();
    for k in 1..=ticks {
        let a = k as f32 / ticks as f32;
        let hip = from.0 + (to.0 - from.0) * a;
        let knee = from.1 + (to.1 - from.1) * a;
        out = rig.step(&sit(hip, knee, heel));
    }
    out
}

/// True if any hip gets flexion torque.
fn hip_flexion(out: &TorqueFrame) -> bool {
    out.torque[Joint::LeftHip as usize] > 0.0 || out.torque[Joint::RightHip as usize] > 0.0
}

/// A rig seated long enough for phase 1 to be armed.
fn armed_rig() -> Rig {
    let mut rig = Rig::default_config();
    let out = rig.run(REARM + DEBOUNCE, &sit(1.5, 1.5, 20.0));
    assert_eq!(phase(&out, Leg::Right), Phase::P1);
    rig
}

#[test]
fn the_papers_threshold_of_phase_3_is_80_percent_of_v_max() {
    let c = Config::default();
    assert_eq!(c.stand_up.peak_threshold(), 350.0);
}

#[test]
fn standing_up_runs_through_the_four_phases() {
    let mut rig = Rig::default_config();
    // Seated: hip and knee ≈ 1.5 rad flexed, 20 N on the right heel: idle, then after the
    // re-arm time phase 1, static.
    let out = rig.run(REARM - 1, &sit(1.5, 1.5, 20.0));
    assert_eq!(phase(&out, Leg::Right), Phase::Idle);
    let out = rig.run(2, &sit(1.5, 1.5, 20.0));
    assert_eq!(phase(&out, Leg::Right), Phase::P1);
    assert_eq!(out.mode, [JointMode::Static.code(); 4]);
    assert_eq!(out.torque, [0.0; 4]);
    // The trunk bends forward: f_r = 60 N is not above V_r, 61 N is.
    assert_eq!(
        phase(&rig.run(20, &sit(1.6, 1.5, 60.0)), Leg::Right),
        Phase::P1
    );
    expect_shift(&mut rig, &sit(1.6, 1.5, 61.0), Phase::P1, Phase::P2);
    assert_eq!(rig.diag().mode, [JointMode::Active.code(); 4]);
    let out = rig.run(50, &sit(1.6, 1.5, 200.0));
    // Phase 2: hip flexion +24, knee extension −24.
    assert_eq!(out.torque, [24.0, -24.0, 24.0, -24.0]);
    // f_r attains 350 N = 0.8 · V_max: phase 3.
    assert_eq!(
        phase(&rig.run(20, &sit(1.5, 1.4, 349.9)), Leg::Right),
        Phase::P2
    );
    expect_shift(&mut rig, &sit(1.5, 1.4, 350.0), Phase::P2, Phase::P3);
    // Phase 3: hip and knee extension −24 while the wearer rises (≈ 2 rad/s).
    glide(&mut rig, (1.5, 1.4), (1.1, 1.0), 200, 420.0);
    let out = rig.run(50, &sit(1.1, 1.0, 420.0));
    assert_eq!(out.torque, [-24.0; 4]);
    // The hip extends toward 0: at 0.1 rad not yet, below it phase 4.
    let out = glide(&mut rig, (1.1, 1.0), (0.1, 0.3), 500, 400.0);
    assert_eq!(phase(&out, Leg::Right), Phase::P3);
    expect_shift(&mut rig, &sit(0.099, 0.3, 400.0), Phase::P3, Phase::P4);
    glide(&mut rig, (0.099, 0.3), (0.05, 0.05), 100, 350.0);
    let out = rig.run(50, &sit(0.05, 0.05, 350.0));
    assert_eq!(out.mode, [JointMode::Static.code(); 4]);
    assert_eq!(out.torque, [0.0; 4]);
    assert_eq!(
        rig.controller.monitor(),
        exo_control::frames::MonitorCode::None
    );
    // Phase 4 holds while standing, whatever the posture does short of sitting.
    let out = rig.run(2000, &sit(0.5, 0.5, 300.0));
    assert_eq!(phase(&out, Leg::Right), Phase::P4);
}

#[test]
fn only_the_right_foot_and_hip_time_the_sequence() {
    let mut rig = Rig::default_config();
    // Seated with the left heel loaded: the right foot's 0 N arms; the left heel is ignored.
    let f = frame(Task::StandUp, [1.5, 1.5, 1.5, 1.5], [500.0, 0.0], [0.0; 2]);
    let out = rig.run(REARM + DEBOUNCE, &f);
    assert_eq!(phase(&out, Leg::Left), Phase::P1);
}

#[test]
fn selecting_stand_up_while_standing_starts_in_phase_4() {
    let mut rig = Rig::default_config();
    let out = rig.step(&sit(0.02, 0.0, 300.0));
    assert_eq!(phase(&out, Leg::Right), Phase::P4);
}

/// Issue 8, H-STAND-1: on the code as it was, a wearer standing with the hip at ≥ 0.1 rad
/// stayed in phase 3 (−24 N m extension) until the timeout, which returned to phase 1, whose
/// exit `f_r > V_r` holds for anyone standing: phase 2's +24 N m hip flexion again, and again.
/// Now the straight knee ends the rise, and a timeout (here a rise stalled half way) disarms:
/// no assist until the wearer has sat for the re-arm time.
#[test]
fn regression_a_timeout_no_longer_reapplies_hip_flexion_to_a_standing_wearer() {
    let config = Config::default();
    let mut rig = armed_rig();
    rig.run(DEBOUNCE, &sit(1.6, 1.5, 100.0));
    assert_eq!(rig.diag().phase, [Phase::P2.code(); 2]);
    rig.run(DEBOUNCE, &sit(1.5, 1.45, 400.0));
    assert_eq!(rig.diag().phase, [Phase::P3.code(); 2]);
    // Standing with the hip at 0.15 rad (above V_th = 0.1): the straight knee ends the rise.
    glide(&mut rig, (1.5, 1.45), (0.15, 0.05), 700, 300.0);
    assert_eq!(rig.diag().phase, [Phase::P4.code(); 2]);
    // A rise stalled half way (hip 0.6, knee 0.7) holds phase 3 until the timeout: idle.
    let mut rig = armed_rig();
    rig.run(DEBOUNCE, &sit(1.6, 1.5, 100.0));
    rig.run(DEBOUNCE, &sit(1.5, 1.45, 400.0));
    glide(&mut rig, (1.5, 1.45), (0.6, 0.7), 500, 400.0);
    let stalled = sit(0.6, 0.7, 400.0);
    let mut out = rig.step(&stalled);
    for _ in 0..config.stand_up.phase_timeout_ticks {
        if phase(&out, Leg::Right) != Phase::P3 {
            break;
        }
        out = rig.step(&stalled);
    }
    assert_eq!(phase(&out, Leg::Right), Phase::Idle);
    // The wearer completes the rise and stands with the hip at 0.15 rad. Before: phase 1, then
    // phase 2's hip flexion on a standing wearer. Now: ten seconds of standing, no torque at
    // all once the phase-3 assist has ramped out.
    glide(&mut rig, (0.6, 0.7), (0.15, 0.05), 300, 300.0);
    let standing = sit(0.15, 0.05, 300.0);
    let mut max_flexion = 0.0f32;
    for k in 0..10_000 {
        let out = rig.step(&standing);
        assert!(
            matches!(phase(&out, Leg::Right), Phase::Idle | Phase::P4),
            "tick {k}"
        );
        max_flexion = max_flexion.max(out.torque[Joint::RightHip as usize]);
        if k > 100 {
            assert_eq!(out.torque, [0.0; 4], "tick {k}");
        }
    }
    assert_eq!(max_flexion, 0.0);
    assert_eq!(
        rig.controller.monitor(),
        exo_control::frames::MonitorCode::None
    );
}

/// H-STAND-1: entering the task (or recovering from a fault) while standing with the hip at
/// 0.15 rad never arms phase 1.
#[test]
fn entering_the_task_standing_with_the_hip_flexed_never_assists() {
    let mut rig = Rig::default_config();
    for _ in 0..10_000 {
        let out = rig.step(&sit(0.15, 0.05, 300.0));
        assert_eq!(out.torque, [0.0; 4]);
        assert!(rig.controller.diagnostics().phase[1] == Phase::Idle.code());
    }
}

/// H-STAND-3: sitting back during phase 2 (the rear FRF falls back to the seated level) or
/// phase 3 (the hip flexes back into the seated range) aborts the assist at once.
#[test]
fn sitting_back_aborts_phase_2_and_phase_3() {
    let mut rig = armed_rig();
    rig.run(DEBOUNCE, &sit(1.6, 1.5, 100.0));
    assert_eq!(rig.diag().phase[1], Phase::P2.code());
    expect_shift(&mut rig, &sit(1.6, 1.5, 30.0), Phase::P2, Phase::Idle);
    // Disarmed: leaning forward again does not assist until seated for the re-arm time.
    let out = rig.run(100, &sit(1.6, 1.5, 100.0));
    assert_eq!(phase(&out, Leg::Right), Phase::Idle);
    assert!(!hip_flexion(&out));

    let mut rig = armed_rig();
    rig.run(DEBOUNCE, &sit(1.6, 1.5, 100.0));
    rig.run(DEBOUNCE, &sit(1.3, 1.2, 400.0));
    assert_eq!(rig.diag().phase[1], Phase::P3.code());
    rig.run(100, &sit(0.9, 0.9, 400.0));
    // Halfway up the wearer sits back: the hip returns into the seated range, load on the
    // heel still high (not yet on the chair).
    expect_shift(&mut rig, &sit(1.25, 1.2, 300.0), Phase::P3, Phase::Idle);
}

/// H-STAND-2: phase 2's hip flexion never acts on a hip outside the seated range, and a wearer
/// bending over while standing (hip flexed, knee nearly straight, heel loaded) never arms.
#[test]
fn hip_flexion_never_acts_on_a_standing_posture() {
    let mut rig = armed_rig();
    rig.run(DEBOUNCE, &sit(1.6, 1.5, 100.0));
    assert_eq!(rig.diag().phase[1], Phase::P2.code());
    // Still in phase 2 but the hip leaves the seated range: the hip flexion ramps out.
    let out = rig.run(60, &sit(1.0, 1.5, 200.0));
    assert_eq!(phase(&out, Leg::Right), Phase::P2);
    assert_eq!(out.torque[Joint::RightHip as usize], 0.0);
    assert_eq!(out.torque[Joint::RightKnee as usize], -24.0);

    let mut rig = Rig::default_config();
    let bow = sit(1.4, 0.2, 15.0);
    for _ in 0..5000 {
        let out = rig.step(&bow);
        assert_eq!(phase(&out, Leg::Right), Phase::Idle);
        assert!(!hip_flexion(&out));
    }
}

/// H-STAND-1: after a completed stand-up, sitting down again re-arms phase 1 (seated for the
/// re-arm time), and the next stand-up is assisted.
#[test]
fn sitting_down_after_standing_rearms() {
    let mut rig = Rig::default_config();
    rig.run(10, &sit(0.02, 0.0, 300.0));
    assert_eq!(rig.diag().phase[1], Phase::P4.code());
    let out = rig.run(REARM - 10, &sit(1.5, 1.5, 20.0));
    assert_eq!(phase(&out, Leg::Right), Phase::P4);
    let out = rig.run(20, &sit(1.5, 1.5, 20.0));
    assert_eq!(phase(&out, Leg::Right), Phase::P1);
}
