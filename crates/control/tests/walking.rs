//! HAL-3 walking (Kawamoto & Sankai 2005, §3.3.1, §4.2.1): the right leg's phases follow the
//! left foot's front (640 N) and rear (180 N) FRF, with the 5-tick debounce of
//! `DebounceConfig`, and the step arming, own heel strike, lift window and unloaded-leg rule of
//! the hazard log (H-WALK-1 … 3).

mod common;
use common::{Rig, frame, phase};
use exo_control::Config;
use exo_control::frames::{Joint, JointMode, Leg, Phase, SensorFrame, Task};

const DEBOUNCE: u64 = 5;
const RH: usize = Joint::RightHip as usize;

/// FRF of both feet: `(heel, toe)` left, `(heel, toe)` right.
fn feet(left: (f32, f32), right: (f32, f32)) -> SensorFrame {
    frame(Task::Walk, [0.0; 4], [left.0, right.0], [left.1, right.1])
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

const AIR: (f32, f32) = (0.0, 0.0);
const FLAT: (f32, f32) = (300.0, 300.0);

/// A rig whose right leg just entered phase 1: the left foot swung and struck its heel while
/// the right foot stood.
fn right_in_phase_1() -> Rig {
    let mut rig = Rig::default_config();
    rig.run(100, &feet(FLAT, FLAT));
    rig.run(50, &feet(AIR, FLAT));
    expect_shift(
        &mut rig,
        &feet((181.0, 100.0), FLAT),
        Phase::Idle,
        Phase::P1,
    );
    rig
}

#[test]
fn right_leg_follows_the_left_foot_through_two_steps() {
    let mut rig = Rig::default_config();
    // Standing, both feet loaded: no crossing, both legs idle.
    let out = rig.run(100, &feet(FLAT, FLAT));
    assert_eq!(phase(&out, Leg::Right), Phase::Idle);
    assert_eq!(phase(&out, Leg::Left), Phase::Idle);
    assert_eq!(out.task, Task::Walk.code());
    // The left foot swings (in the air), then strikes with its heel above V_lr = 180 N.
    rig.run(50, &feet(AIR, FLAT));
    assert_eq!(
        phase(&rig.step(&feet((180.0, 100.0), FLAT)), Leg::Right),
        Phase::Idle
    ); // not above
    expect_shift(
        &mut rig,
        &feet((181.0, 100.0), FLAT),
        Phase::Idle,
        Phase::P1,
    );
    let d = rig.diag();
    assert_eq!(d.mode[RH], JointMode::Active.code());
    assert_eq!(d.mode[Joint::RightKnee as usize], JointMode::Free.code());
    // The right foot still carries weight: no hip flexion on a loaded leg (H-WALK-3).
    let out = rig.run(20, &feet((400.0, 300.0), FLAT));
    assert_eq!(out.torque[RH], 0.0);
    // Right toe-off: the rectangular 8 N m flexion assist ramps in over 50 ticks.
    rig.step(&feet((400.0, 300.0), AIR));
    assert!((rig.diag().assist[RH] - 8.0 / 50.0).abs() < 1e-6);
    let out = rig.run(49, &feet((400.0, 300.0), AIR));
    assert_eq!(rig.diag().assist[RH], 8.0);
    assert_eq!(out.torque[RH], 8.0);
    assert_eq!(out.torque[Joint::RightKnee as usize], 0.0);

    // Left front FRF above V_lf = 640 N: phase 1 → 2.
    assert_eq!(
        phase(&rig.step(&feet((300.0, 640.0), AIR)), Leg::Right),
        Phase::P1
    );
    expect_shift(&mut rig, &feet((300.0, 641.0), AIR), Phase::P1, Phase::P2);
    assert_eq!(
        rig.diag().mode[Joint::RightKnee as usize],
        JointMode::Passive.code()
    );
    // The right foot lands; extension −8 N m.
    let out = rig.run(60, &feet((0.0, 700.0), FLAT));
    assert_eq!(out.torque[RH], -8.0);
    // The left foot swings and strikes: 2 → 1.
    rig.run(100, &feet(AIR, FLAT));
    expect_shift(&mut rig, &feet((200.0, 50.0), FLAT), Phase::P2, Phase::P1);
    rig.run(20, &feet((400.0, 100.0), AIR));
    expect_shift(&mut rig, &feet((100.0, 700.0), AIR), Phase::P1, Phase::P2);
}

#[test]
fn the_left_leg_is_timed_by_the_right_foot() {
    let mut rig = Rig::default_config();
    rig.run(10, &feet(FLAT, AIR));
    let first = rig.tick() + 1;
    let mut out = rig.step(&feet(FLAT, (250.0, 0.0)));
    while phase(&out, Leg::Left) == Phase::Idle {
        out = rig.step(&feet(FLAT, (250.0, 0.0)));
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
    let mut rig = right_in_phase_1();
    let entered = rig.tick();
    // The right foot lifts off and stays up (the wearer hesitates mid-step).
    let mut out = rig.step(&feet((400.0, 0.0), AIR));
    while phase(&out, Leg::Right) == Phase::P1 {
        out = rig.step(&feet((400.0, 0.0), AIR));
    }
    assert_eq!(rig.tick(), entered + timeout);
    assert_eq!(phase(&out, Leg::Right), Phase::Idle);
    assert_eq!(rig.diag().assist[RH], 8.0 - 8.0 / 50.0);
}

#[test]
fn short_spikes_do_not_shift_the_phase() {
    let mut rig = Rig::default_config();
    rig.run(10, &feet(AIR, FLAT));
    for _ in 0..20 {
        rig.run(DEBOUNCE as usize - 1, &feet((500.0, 0.0), FLAT));
        let out = rig.run(3, &feet(AIR, FLAT));
        assert_eq!(phase(&out, Leg::Right), Phase::Idle);
    }
    rig.run(DEBOUNCE as usize, &feet((500.0, 0.0), FLAT));
    assert_eq!(rig.diag().phase[1], Phase::P1.code());
}

/// Issue 8, H-WALK-1: a standing wearer shifting weight unloads and reloads a heel across
/// 180 N; on the code as it was that was a heel strike and started the other leg's hip
/// flexion. A heel strike now needs the foot to have been in the air.
#[test]
fn regression_a_weight_shift_while_standing_is_not_a_step() {
    let mut rig = Rig::default_config();
    for k in 0..10_000u32 {
        // The left heel swings between 100 and 400 N every second; both toes carry 150 N.
        let heel = if (k / 500) % 2 == 0 { 100.0 } else { 400.0 };
        let out = rig.step(&feet((heel, 150.0), (500.0 - heel, 150.0)));
        assert_eq!(phase(&out, Leg::Right), Phase::Idle, "tick {k}");
        assert_eq!(phase(&out, Leg::Left), Phase::Idle, "tick {k}");
        assert_eq!(out.torque, [0.0; 4]);
    }
}

/// Issue 8, H-WALK-2: a lighter wearer's forefoot never reaches 640 N. On the code as it was,
/// phase 1's hip flexion then stayed on through that leg's own stance until the 2 s timeout;
/// now the leg's own heel strike ends phase 1.
#[test]
fn regression_the_own_heel_strike_ends_phase_1_without_640_n() {
    let mut rig = right_in_phase_1();
    rig.run(100, &feet((300.0, 300.0), AIR));
    assert_eq!(rig.diag().commanded[RH], 8.0);
    // The right heel strikes; the left forefoot stays at 400 N (below 640 N).
    expect_shift(
        &mut rig,
        &feet((100.0, 400.0), (300.0, 50.0)),
        Phase::P1,
        Phase::P2,
    );
    let out = rig.run(60, &feet((0.0, 400.0), FLAT));
    assert_eq!(
        out.torque[RH], -8.0,
        "extension in the own stance, not flexion"
    );
}

/// H-WALK-2: a phase-1 leg that never lifts off (the wearer stopped after the other foot's
/// step) returns to idle after the lift window and never gets hip flexion.
#[test]
fn phase_1_without_lift_off_ends_after_the_lift_window() {
    let config = Config::default();
    let mut rig = right_in_phase_1();
    let entered = rig.tick();
    let mut out = rig.step(&feet(FLAT, FLAT));
    while phase(&out, Leg::Right) == Phase::P1 {
        assert_eq!(out.torque[RH], 0.0);
        out = rig.step(&feet(FLAT, FLAT));
    }
    assert_eq!(
        rig.tick(),
        entered + u64::from(config.walk.lift_window_ticks)
    );
    assert_eq!(phase(&out, Leg::Right), Phase::Idle);
}

/// H-WALK-4: a wearer who stops with a leg in phase 2 (its hip extension assist) is not pushed
/// into hip extension while standing until the timeout: with the other foot down, phase 2 ends
/// after the lift window; and a leg that starts a new step from phase 2 is released at once.
#[test]
fn phase_2_ends_when_the_wearer_stops_or_steps_again() {
    let config = Config::default();
    let mut rig = right_in_phase_1();
    rig.run(100, &feet((300.0, 300.0), AIR));
    expect_shift(&mut rig, &feet((300.0, 700.0), AIR), Phase::P1, Phase::P2);
    let entered = rig.tick();
    // The right foot lands, both feet stay down.
    let mut out = rig.step(&feet(FLAT, FLAT));
    while phase(&out, Leg::Right) == Phase::P2 {
        out = rig.step(&feet(FLAT, FLAT));
    }
    assert_eq!(
        rig.tick(),
        entered + u64::from(config.walk.lift_window_ticks)
    );
    assert_eq!(phase(&out, Leg::Right), Phase::Idle);

    let mut rig = right_in_phase_1();
    rig.run(100, &feet((300.0, 300.0), AIR));
    expect_shift(&mut rig, &feet((300.0, 700.0), AIR), Phase::P1, Phase::P2);
    rig.run(100, &feet(FLAT, FLAT));
    // The right foot lifts off again (a new step with the same leg).
    expect_shift(&mut rig, &feet(FLAT, AIR), Phase::P2, Phase::Idle);
}
