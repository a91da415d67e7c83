//! HAL-3 standing up (seed 000 §3.3.2, §4.2.2): 60 N, 80 % of V_max (350 N), 0.1 rad, from the
//! right foot's rear FRF and the right hip angle; 24 N m assist in phases 2 and 3.

mod common;
use common::{Rig, frame, phase};
use exo_control::Config;
use exo_control::frames::{Joint, JointMode, Leg, Phase, SensorFrame, Task};

const DEBOUNCE: usize = 5;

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

#[test]
fn the_seed_threshold_of_phase_3_is_80_percent_of_v_max() {
    let c = Config::default();
    assert_eq!(c.stand_up.peak_threshold(), 350.0);
}

#[test]
fn standing_up_runs_through_the_four_phases() {
    let mut rig = Rig::default_config();
    // Seated: hip and knee ≈ 1.5 rad flexed, 20 N on the right heel. Phase 1, static.
    let out = rig.run(100, &sit(1.5, 1.5, 20.0));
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
    let out = rig.run(50, &sit(1.2, 1.0, 420.0));
    // Phase 3: hip and knee extension −24.
    assert_eq!(out.torque, [-24.0; 4]);
    // The hip extends toward 0: at 0.1 rad not yet, below it phase 4.
    assert_eq!(
        phase(&rig.run(20, &sit(0.1, 0.2, 400.0)), Leg::Right),
        Phase::P3
    );
    expect_shift(&mut rig, &sit(0.099, 0.15, 400.0), Phase::P3, Phase::P4);
    let out = rig.run(50, &sit(0.05, 0.05, 350.0));
    assert_eq!(out.mode, [JointMode::Static.code(); 4]);
    assert_eq!(out.torque, [0.0; 4]);
    // Phase 4 is final.
    let out = rig.run(500, &sit(0.5, 0.5, 10.0));
    assert_eq!(phase(&out, Leg::Right), Phase::P4);
}

#[test]
fn only_the_right_foot_and_hip_time_the_sequence() {
    let mut rig = Rig::default_config();
    let f = frame(Task::StandUp, [1.5, 1.5, 1.5, 1.5], [500.0, 0.0], [0.0; 2]);
    let out = rig.run(100, &f);
    assert_eq!(phase(&out, Leg::Left), Phase::P1);
}

#[test]
fn selecting_stand_up_while_standing_starts_in_phase_4() {
    let mut rig = Rig::default_config();
    let out = rig.step(&sit(0.02, 0.0, 300.0));
    assert_eq!(phase(&out, Leg::Right), Phase::P4);
}

#[test]
fn a_stalled_stand_up_returns_to_phase_1() {
    let config = Config::default();
    let mut rig = Rig::new(&config);
    rig.run(10, &sit(1.5, 1.5, 0.0));
    rig.run(DEBOUNCE, &sit(1.5, 1.5, 100.0));
    assert_eq!(rig.diag().phase, [Phase::P2.code(); 2]);
    let out = rig.run(
        config.stand_up.phase_timeout_ticks as usize - 1,
        &sit(1.5, 1.5, 100.0),
    );
    assert_eq!(phase(&out, Leg::Right), Phase::P2);
    let out = rig.step(&sit(1.5, 1.5, 100.0));
    assert_eq!(phase(&out, Leg::Right), Phase::P1);
    assert_eq!(
        rig.diag().mode[Joint::LeftKnee as usize],
        JointMode::Static.code()
    );
}
