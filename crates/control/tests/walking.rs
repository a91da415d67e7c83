//! HAL-3 walking (seed 000 §3.3.1, §4.2.1): the right leg's phases follow the left foot's
//! front (640 N) and rear (180 N) FRF, with the 5-tick debounce of `DebounceConfig`.

mod common;
use common::{Rig, frame, phase};
use exo_control::Config;
use exo_control::frames::{Joint, JointMode, Leg, Phase, SensorFrame, Task};

const DEBOUNCE: u64 = 5;

/// Left foot FRF (heel, toe); the right foot stays flat and loaded, so the left leg (timed by
/// the right foot) never moves: the right leg is driven alone.
fn left(heel: f32, toe: f32) -> SensorFrame {
    frame(Task::Walk, [0.0; 4], [heel, 300.0], [toe, 300.0])
}

/// Feeds `frame` until the tick before the transition, checks the phase is still `before`,
/// then feeds the debounce-th tick and checks `after`. Returns the transition tick.
fn expect_shift(rig: &mut Rig, f: &SensorFrame, before: Phase, after: Phase) -> u64 {
    let first = rig.tick() + 1;
    for _ in 0..DEBOUNCE - 1 {
        assert_eq!(phase(&rig.step(f), Leg::Right), before, "early shift");
    }
    let out = rig.step(f);
    assert_eq!(phase(&out, Leg::Right), after);
    assert_eq!(rig.tick(), first + DEBOUNCE - 1);
    rig.tick()
}

#[test]
fn right_leg_follows_the_left_foot_through_two_steps() {
    let mut rig = Rig::default_config();
    // Standing, both heels loaded: no crossing yet, both legs idle.
    let out = rig.run(100, &left(300.0, 300.0));
    assert_eq!(phase(&out, Leg::Right), Phase::Idle);
    assert_eq!(phase(&out, Leg::Left), Phase::Idle);
    assert_eq!(out.task, Task::Walk.code());
    // Left heel off (arms the crossing), then left heel strike above V_lr = 180 N.
    rig.run(50, &left(0.0, 500.0));
    assert_eq!(
        phase(&rig.step(&left(180.0, 100.0)), Leg::Right),
        Phase::Idle
    ); // not above
    expect_shift(&mut rig, &left(181.0, 100.0), Phase::Idle, Phase::P1);
    let d = rig.diag();
    assert_eq!(d.mode[Joint::RightHip as usize], JointMode::Active.code());
    assert_eq!(d.mode[Joint::RightKnee as usize], JointMode::Free.code());
    // The rectangular 8 N m flexion assist ramps in over 50 ticks.
    assert!((d.assist[Joint::RightHip as usize] - 8.0 / 50.0).abs() < 1e-6);
    let out = rig.run(49, &left(400.0, 300.0));
    assert_eq!(rig.diag().assist[Joint::RightHip as usize], 8.0);
    assert_eq!(out.torque[Joint::RightHip as usize], 8.0);
    assert_eq!(out.torque[Joint::RightKnee as usize], 0.0);
    assert_eq!(phase(&out, Leg::Left), Phase::Idle);

    // Left front FRF above V_lf = 640 N: phase 1 → 2.
    assert_eq!(phase(&rig.step(&left(300.0, 640.0)), Leg::Right), Phase::P1);
    expect_shift(&mut rig, &left(300.0, 641.0), Phase::P1, Phase::P2);
    let d = rig.diag();
    assert_eq!(d.mode[Joint::RightKnee as usize], JointMode::Passive.code());
    let out = rig.run(60, &left(0.0, 700.0));
    assert_eq!(out.torque[Joint::RightHip as usize], -8.0);
    // The left heel is off; the next left heel strike: 2 → 1.
    expect_shift(&mut rig, &left(200.0, 50.0), Phase::P2, Phase::P1);
    rig.run(20, &left(400.0, 100.0));
    expect_shift(&mut rig, &left(100.0, 700.0), Phase::P1, Phase::P2);
}

#[test]
fn the_left_leg_is_timed_by_the_right_foot() {
    let mut rig = Rig::default_config();
    let right = |heel: f32, toe: f32| frame(Task::Walk, [0.0; 4], [300.0, heel], [300.0, toe]);
    rig.run(10, &right(0.0, 0.0));
    let first = rig.tick() + 1;
    let mut out = rig.step(&right(250.0, 0.0));
    while phase(&out, Leg::Left) == Phase::Idle {
        out = rig.step(&right(250.0, 0.0));
    }
    assert_eq!(rig.tick(), first + DEBOUNCE - 1);
    assert_eq!(phase(&out, Leg::Left), Phase::P1);
    assert_eq!(phase(&out, Leg::Right), Phase::Idle);
    assert_eq!(
        rig.diag().mode[Joint::LeftHip as usize],
        JointMode::Active.code()
    );
}

#[test]
fn a_phase_that_outlasts_the_timeout_returns_to_idle() {
    let config = Config::default();
    let timeout = u64::from(config.walk.phase_timeout_ticks);
    let mut rig = Rig::new(&config);
    rig.run(10, &left(0.0, 0.0));
    rig.run(DEBOUNCE as usize, &left(400.0, 0.0));
    assert_eq!(rig.diag().phase[1], Phase::P1.code());
    let entered = rig.tick();
    let mut out = rig.step(&left(400.0, 0.0));
    while phase(&out, Leg::Right) == Phase::P1 {
        out = rig.step(&left(400.0, 0.0));
    }
    assert_eq!(rig.tick(), entered + timeout);
    assert_eq!(phase(&out, Leg::Right), Phase::Idle);
    assert_eq!(
        rig.diag().assist[Joint::RightHip as usize],
        8.0 - 8.0 / 50.0
    );
}

#[test]
fn short_spikes_do_not_shift_the_phase() {
    let mut rig = Rig::default_config();
    rig.run(10, &left(0.0, 0.0));
    for _ in 0..20 {
        rig.run(DEBOUNCE as usize - 1, &left(500.0, 0.0));
        let out = rig.run(3, &left(100.0, 0.0));
        assert_eq!(phase(&out, Leg::Right), Phase::Idle);
    }
    rig.run(DEBOUNCE as usize, &left(500.0, 0.0));
    assert_eq!(rig.diag().phase[1], Phase::P1.code());
}
