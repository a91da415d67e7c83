//! HAL-3 going up stairs (Kawamoto & Sankai 2005 §3.3.3, §4.2.3): 160 N other-foot front FRF, 0.9 rad own
//! hip, 160 N own front FRF; hip 16 N m flexion in phase 1, hip 12 / knee 20 N m extension in
//! phase 3.

mod common;
use common::{Rig, frame, phase};
use exo_control::frames::{Joint, JointMode, Leg, Phase, SensorFrame, Task};

const DEBOUNCE: usize = 5;

/// Frame with right hip angle and both toes' FRF (heels light).
fn f(right_hip: f32, left_toe: f32, right_toe: f32) -> SensorFrame {
    frame(
        Task::Stairs,
        [0.1, 0.1, right_hip, 0.3],
        [20.0, 20.0],
        [left_toe, right_toe],
    )
}

fn expect_shift(rig: &mut Rig, fr: &SensorFrame, leg: Leg, before: Phase, after: Phase) {
    for _ in 0..DEBOUNCE - 1 {
        assert_eq!(phase(&rig.step(fr), leg), before);
    }
    assert_eq!(phase(&rig.step(fr), leg), after);
}

#[test]
fn the_right_leg_climbs_one_stair_and_starts_the_next() {
    let mut rig = Rig::default_config();
    // Both feet on the floor: nothing happens.
    let out = rig.run(100, &f(0.1, 300.0, 300.0));
    assert_eq!(phase(&out, Leg::Right), Phase::Idle);
    assert_eq!(phase(&out, Leg::Left), Phase::Idle);
    // The left foot leaves the floor and lands on the first stair: right phase 1.
    rig.run(200, &f(0.1, 0.0, 500.0));
    assert_eq!(
        phase(&rig.run(10, &f(0.1, 160.0, 500.0)), Leg::Right),
        Phase::Idle
    );
    expect_shift(
        &mut rig,
        &f(0.1, 161.0, 500.0),
        Leg::Right,
        Phase::Idle,
        Phase::P1,
    );
    let d = rig.diag();
    assert_eq!(d.mode[Joint::RightHip as usize], JointMode::Active.code());
    assert_eq!(d.mode[Joint::RightKnee as usize], JointMode::Free.code());
    // Hip flexion +16 N m while the right leg lifts (at 2 rad/s, as a person lifts a leg).
    for k in 1..=200 {
        rig.step(&f(0.1 + 0.4 * k as f32 / 200.0, 400.0, 0.0));
    }
    let out = rig.run(50, &f(0.5, 400.0, 0.0));
    assert_eq!(out.torque[Joint::RightHip as usize], 16.0);
    // The hip attains 0.9 rad: phase 2, both joints free.
    assert_eq!(
        phase(&rig.run(10, &f(0.899, 400.0, 0.0)), Leg::Right),
        Phase::P1
    );
    expect_shift(
        &mut rig,
        &f(0.9, 400.0, 0.0),
        Leg::Right,
        Phase::P1,
        Phase::P2,
    );
    assert_eq!(
        rig.diag().mode[Joint::RightHip as usize],
        JointMode::Free.code()
    );
    // The right foot lands on the second stair: phase 3, hip −12, knee −20.
    assert_eq!(
        phase(&rig.run(10, &f(0.95, 400.0, 160.0)), Leg::Right),
        Phase::P2
    );
    expect_shift(
        &mut rig,
        &f(0.95, 400.0, 161.0),
        Leg::Right,
        Phase::P2,
        Phase::P3,
    );
    // The same right-front contact starts the left leg's phase 1 (it had been unloaded), but
    // a loaded leg gets no hip flexion (issue 8, H-STAIRS-1): none while the left foot stands.
    assert_eq!(rig.diag().phase[Leg::Left as usize], Phase::P1.code());
    let out = rig.run(60, &f(0.6, 300.0, 500.0));
    assert_eq!(out.torque[Joint::RightHip as usize], -12.0);
    assert_eq!(out.torque[Joint::RightKnee as usize], -20.0);
    assert_eq!(out.torque[Joint::LeftHip as usize], 0.0);
    // The left foot leaves: its hip flexion ramps in.
    let out = rig.run(100, &f(0.2, 0.0, 600.0));
    assert_eq!(out.torque[Joint::LeftHip as usize], 16.0);
    // ... and lands on the next stair: right phase 3 → 1.
    expect_shift(
        &mut rig,
        &f(0.2, 300.0, 600.0),
        Leg::Right,
        Phase::P3,
        Phase::P1,
    );
}

/// H-STAIRS-2: at the top of the stairs the last leg lands beside the other, which then stays
/// down: the phase-3 extension push ends after the lift window instead of pushing a standing
/// wearer's hip into extension until the timeout; a foot landing flat (forefoot below V_lf)
/// counts as the other foot's landing.
#[test]
fn phase_3_ends_when_the_wearer_stands_at_the_top() {
    let config = exo_control::Config::default();
    let mut rig = Rig::default_config();
    rig.run(100, &f(0.1, 300.0, 300.0));
    rig.run(200, &f(0.1, 0.0, 500.0));
    rig.run(DEBOUNCE, &f(0.1, 400.0, 500.0));
    assert_eq!(rig.diag().phase[Leg::Right as usize], Phase::P1.code());
    for k in 1..=400 {
        rig.step(&f(0.1 + 0.9 * k as f32 / 400.0, 400.0, 0.0));
    }
    rig.run(DEBOUNCE, &f(1.0, 400.0, 0.0));
    assert_eq!(rig.diag().phase[Leg::Right as usize], Phase::P2.code());
    rig.run(DEBOUNCE, &f(1.0, 400.0, 300.0));
    assert_eq!(rig.diag().phase[Leg::Right as usize], Phase::P3.code());
    let entered = rig.tick();
    // The left foot stays on the top landing beside the right: standing.
    let mut out = rig.step(&f(0.1, 300.0, 300.0));
    while phase(&out, Leg::Right) == Phase::P3 {
        out = rig.step(&f(0.1, 300.0, 300.0));
    }
    assert_eq!(
        rig.tick(),
        entered + u64::from(config.stairs.lift_window_ticks)
    );
    assert_eq!(phase(&out, Leg::Right), Phase::Idle);
}
