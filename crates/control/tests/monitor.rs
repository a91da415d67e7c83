//! The safety monitor (issue 8, docs/safety/hazards.md "Safety monitor"): each invariant
//! latches on the input that breaks it and not on one just inside it; a latch commands the
//! task's safe state through the envelope and holds until standby; walking support's safe state
//! is a limited hold of the posture, not zero torque.

mod common;
use common::{Rig, frame};
use exo_control::Config;
use exo_control::frames::{
    Fault, JOINTS, Joint, JointMode, LEGS, MonitorCode, Phase, Task, safety_bits,
};
use exo_control::monitor::{Monitor, MonitorInput};
use exo_control::phase::SensorView;

/// Feeds the monitor `ticks` ticks of the same readings and command; the angle moves by
/// `velocity` per second on every joint. Returns the code after each tick.
fn feed(
    monitor: &mut Monitor,
    config: &Config,
    view: SensorView,
    velocity: f32,
    torque: [f32; JOINTS],
    mode: JointMode,
    ticks: u32,
) -> Vec<MonitorCode> {
    let mut v = view;
    let mut codes = Vec::new();
    for _ in 0..ticks {
        for a in &mut v.angle {
            *a += velocity * exo_control::DT;
        }
        let input = MonitorInput {
            view: &v,
            velocity: &[0.0; JOINTS],
            velocity_measured: [false; JOINTS],
            fresh: true,
            torque: &torque,
            mode: &[mode; JOINTS],
            phase: &[Phase::P1; LEGS],
            task: Task::Walk,
        };
        codes.push(monitor.check(config, &input));
    }
    codes
}

fn standing() -> SensorView {
    SensorView {
        frf_heel: [300.0; LEGS],
        frf_toe: [200.0; LEGS],
        angle: [0.05, 0.05, 0.05, 0.05],
    }
}

const LH: usize = Joint::LeftHip as usize;
const LK: usize = Joint::LeftKnee as usize;

#[test]
fn m1_hip_flexion_on_a_wearer_standing_still() {
    let c = Config::default();
    let m = c.monitor;
    let mut t = [0.0; JOINTS];
    // Just inside: the limit itself, for far longer than the still time.
    t[LH] = m.standing_torque_limit;
    let mut mon = Monitor::default();
    let codes = feed(&mut mon, &c, standing(), 0.0, t, JointMode::Hold, 3000);
    assert!(codes.iter().all(|c| *c == MonitorCode::None));
    // Above it: latched once the wearer has stood still for `still_ticks`.
    t[LH] = m.standing_torque_limit + 1.0;
    let mut mon = Monitor::default();
    let codes = feed(&mut mon, &c, standing(), 0.0, t, JointMode::Hold, 3000);
    let first = codes
        .iter()
        .position(|c| *c != MonitorCode::None)
        .expect("latched");
    assert_eq!(codes[first], MonitorCode::StandingHipFlexion);
    assert_eq!(
        first as u32, m.still_ticks,
        "the (still_ticks + 1)-th tick, 0-based"
    );
    // A hip extended beyond `upright_hip` gets corrective flexion: no violation.
    let mut v = standing();
    v.angle[LH] = m.upright_hip - 0.05;
    let mut mon = Monitor::default();
    let codes = feed(&mut mon, &c, v, 0.0, t, JointMode::Hold, 3000);
    assert!(codes.iter().all(|c| *c == MonitorCode::None));
    // Seated (knees bent) is not standing, whatever the feet carry.
    let mut v = standing();
    v.angle = [1.5; JOINTS];
    let mut mon = Monitor::default();
    let codes = feed(&mut mon, &c, v, 0.0, t, JointMode::Hold, 3000);
    assert!(codes.iter().all(|c| *c == MonitorCode::None));
}

#[test]
fn m2_extension_torque_at_full_extension() {
    let c = Config::default();
    let mut t = [0.0; JOINTS];
    t[LK] = -(c.monitor.extension_limit + 0.5);
    let mut v = standing();
    v.angle[LK] = c.safety.full_extension[LK] + 0.5 * c.monitor.extension_epsilon;
    let mut mon = Monitor::default();
    assert_eq!(
        feed(&mut mon, &c, v, 0.0, t, JointMode::Free, 1)[0],
        MonitorCode::ExtensionAtFullExtension
    );
    // Bent knee: the same torque is fine.
    v.angle[LK] = 0.5;
    let mut mon = Monitor::default();
    assert_eq!(
        feed(&mut mon, &c, v, 0.0, t, JointMode::Free, 1)[0],
        MonitorCode::None
    );
}

#[test]
fn m3_active_torque_against_the_motion_beyond_the_window() {
    let c = Config::default();
    let m = c.monitor;
    let mut t = [0.0; JOINTS];
    t[LH] = -(m.opposing_torque + 1.0);
    // The hips flex at 1 rad/s against an extension torque; the knees bent (not standing).
    let mut v = standing();
    v.angle = [0.3, 0.8, 0.3, 0.8];
    let mut mon = Monitor::default();
    let codes = feed(&mut mon, &c, v, 1.0, t, JointMode::Active, 600);
    let first = codes
        .iter()
        .position(|c| *c != MonitorCode::None)
        .expect("latched");
    assert_eq!(codes[first], MonitorCode::OpposingMotion);
    // The velocity estimate settles within ≈ 30 ticks; then the window.
    assert!(first as u32 > m.opposing_ticks && (first as u32) < m.opposing_ticks + 60);
    // The same torque with the motion, or in a non-active mode, is no violation.
    let mut mon = Monitor::default();
    let codes = feed(&mut mon, &c, v, -1.0, t, JointMode::Active, 600);
    assert!(codes.iter().all(|c| *c == MonitorCode::None));
    let mut mon = Monitor::default();
    let codes = feed(&mut mon, &c, v, 1.0, t, JointMode::Hold, 600);
    assert!(codes.iter().all(|c| *c == MonitorCode::None));
}

#[test]
fn m4_an_assisting_phase_longer_than_the_bound() {
    let c = Config::default();
    let mut t = [0.0; JOINTS];
    t[LH] = 3.0;
    let mut v = standing();
    v.angle = [0.3, 0.8, 0.3, 0.8];
    let mut mon = Monitor::default();
    let codes = feed(
        &mut mon,
        &c,
        v,
        0.0,
        t,
        JointMode::Active,
        c.monitor.max_phase_ticks + 2,
    );
    assert!(
        codes[..c.monitor.max_phase_ticks as usize]
            .iter()
            .all(|c| *c == MonitorCode::None)
    );
    assert_eq!(*codes.last().unwrap(), MonitorCode::AssistTooLong);
}

#[test]
fn m5_active_assist_on_a_wearer_standing_still() {
    let c = Config::default();
    let mut t = [0.0; JOINTS];
    t[LK] = -(c.monitor.standing_torque_limit + 1.0);
    let mut v = standing();
    v.angle[LK] = 0.3; // straight enough to stand, far from full extension
    let mut mon = Monitor::default();
    let codes = feed(&mut mon, &c, v, 0.0, t, JointMode::Active, 2000);
    assert_eq!(*codes.last().unwrap(), MonitorCode::StandingAssist);
    // A hold torque (walking support standing) of the same size is allowed.
    let mut mon = Monitor::default();
    let codes = feed(&mut mon, &c, v, 0.0, t, JointMode::Hold, 2000);
    assert!(codes.iter().all(|c| *c == MonitorCode::None));
}

/// A configuration whose hip impedance compensation pushes a standing wearer's hips into
/// flexion (a misidentified gravity moment, 40 N m, with a wrong offset and the virtual gravity
/// at Table 2's lowest setting): a defect the sequences cannot see, which the monitor must stop.
fn flexing_compensation() -> Config {
    let mut c = Config::default();
    for hip in [
        &mut c.compensation.left_hip.impedance,
        &mut c.compensation.right_hip.impedance,
    ] {
        hip.enabled = true;
        hip.gravity = 40.0;
        hip.gravity_offset = 1.2;
        hip.virtual_gravity = 0.75 * hip.gravity;
    }
    c.validate().expect("a valid, if unwise, profile");
    c
}

#[test]
fn a_latch_commands_the_safe_state_through_the_rate_limit_until_standby() {
    let c = flexing_compensation();
    let mut rig = Rig::new(&c);
    let f = |task: Task| frame(task, [0.05; 4], [300.0; 2], [200.0; 2]);
    // Standing in the walk task: the compensation's flexion, then the latch.
    let mut latched_at = None;
    for k in 0..3000 {
        let out = rig.step(&f(Task::Walk));
        if rig.controller.monitor() != MonitorCode::None {
            latched_at = Some((k, out));
            break;
        }
    }
    let (k, out) = latched_at.expect("the monitor latches");
    assert!(k as u32 >= c.monitor.still_ticks, "tick {k}");
    assert_eq!(rig.controller.monitor(), MonitorCode::StandingHipFlexion);
    assert!(out.fault_flags().contains(Fault::MonitorViolation));
    assert_eq!(out.mode, [JointMode::Safe.code(); 4]);
    assert_eq!(rig.diag().monitor, MonitorCode::StandingHipFlexion.code());
    assert_ne!(rig.diag().safety[LH] & safety_bits::MONITOR_SAFE, 0);
    // Zero torque, reached at the rate limit, and held while the task stays selected.
    let step = c.safety.rate_limit[LH] * exo_control::DT;
    let mut last = out.torque;
    for _ in 0..2000 {
        let out = rig.step(&f(Task::Walk));
        for (t, l) in out.torque.iter().zip(&last) {
            assert!((t - l).abs() <= step + 1e-5);
            assert!(t.abs() <= l.abs() + 1e-5);
        }
        last = out.torque;
    }
    assert_eq!(last, [0.0; 4]);
    assert_eq!(rig.controller.monitor(), MonitorCode::StandingHipFlexion);
    // Standby clears the latch (the compensation acts again in standby, so the monitor will
    // latch again after the still time: it is a second line, not a mode).
    rig.step(&f(Task::Standby));
    assert_eq!(rig.controller.monitor(), MonitorCode::None);
}

#[test]
fn walking_supports_safe_state_holds_the_posture_with_limited_torque() {
    let c = flexing_compensation();
    let mut rig = Rig::new(&c);
    // Standing at the support posture's hips (0 rad): the hold adds nothing to the hip flexion.
    let posture = [0.0, 0.1, 0.0, 0.1];
    let f = |angle: [f32; 4]| frame(Task::WalkSupport, angle, [300.0; 2], [200.0; 2]);
    for _ in 0..3000 {
        rig.step(&f(posture));
        if rig.controller.monitor() != MonitorCode::None {
            break;
        }
    }
    assert_ne!(rig.controller.monitor(), MonitorCode::None);
    // The knees sag by 0.1 rad: the hold pushes them back toward the latched posture, at most
    // `safe_hold_limit`, instead of letting them buckle.
    let sag = [0.0, 0.2, 0.0, 0.2];
    let out = rig.run(500, &f(sag));
    let g = c.walk_support.support_gains;
    let want = (g.k[LK] * (posture[LK] - sag[LK])).max(-c.monitor.safe_hold_limit);
    assert!(
        (out.torque[LK] - want).abs() < 0.5,
        "{} vs {want}",
        out.torque[LK]
    );
    assert!(out.torque[LK] < -5.0, "a real hold: {}", out.torque[LK]);
    let mut far = sag;
    far[LK] = 1.0;
    let out = rig.run(500, &f(far));
    assert!((out.torque[LK] + c.monitor.safe_hold_limit).abs() < 1e-3);
}
