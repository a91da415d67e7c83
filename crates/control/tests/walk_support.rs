//! HAL-5 intention-based walking support (Suzuki et al. 2007 §4.2–4.3, §5): the reconstructed
//! conditions (1)–(10), the 0.9 s swing with PD tracking (gains 100 / 0.10), landing until
//! heel-on, support, and the return to standing after T_wait = 5 s. Thresholds α = β = 50 N,
//! 5-tick debounce.

mod common;
use common::{Rig, frame, phase};
use exo_control::Config;
use exo_control::frames::{Joint, JointMode, Leg, Phase, SensorFrame, Task};

const DEBOUNCE: u64 = 5;
const SWING: u64 = 900;

/// FRF (heel, toe) of the left and right foot, upright posture.
fn f(left: (f32, f32), right: (f32, f32)) -> SensorFrame {
    frame(
        Task::WalkSupport,
        [0.0; 4],
        [left.0, right.0],
        [left.1, right.1],
    )
}

/// Steps until `leg` leaves `from`; returns the tick of the change (panics after `limit`).
fn until_change(rig: &mut Rig, fr: &SensorFrame, leg: Leg, from: Phase, limit: u64) -> u64 {
    for _ in 0..limit {
        if phase(&rig.step(fr), leg) != from {
            return rig.tick();
        }
    }
    panic!("{leg:?} stayed in {from:?}");
}

#[test]
fn the_seed_narrative_of_fig_10_to_12() {
    let mut rig = Rig::default_config();
    // Fig. 12: standing, heels ≈ 0 (leaning on the frame), right toe 250 N, left toe 350 N.
    let out = rig.run(500, &f((5.0, 350.0), (5.0, 250.0)));
    assert_eq!(phase(&out, Leg::Right), Phase::Standing);
    assert_eq!(phase(&out, Leg::Left), Phase::Standing);
    assert_eq!(out.mode, [JointMode::Hold.code(); 4]);
    // Weight shift to the left: the right toe goes below β_rt = 50 N ((5) ∧ (6)).
    rig.run(100, &f((5.0, 500.0), (5.0, 100.0)));
    let shift = rig.tick() + 1;
    let toe_off = until_change(
        &mut rig,
        &f((5.0, 560.0), (5.0, 49.0)),
        Leg::Right,
        Phase::Standing,
        100,
    );
    assert_eq!(toe_off, shift + DEBOUNCE - 1);
    assert_eq!(
        rig.diag().phase,
        [Phase::Support.code(), Phase::Swing.code()]
    );
    assert_eq!(
        rig.diag().mode[Joint::RightHip as usize],
        JointMode::Tracking.code()
    );
    // The swing lasts 0.9 s, then landing.
    let landing = until_change(
        &mut rig,
        &f((5.0, 600.0), (0.0, 0.0)),
        Leg::Right,
        Phase::Swing,
        2000,
    );
    assert_eq!(landing, toe_off + SWING);
    assert_eq!(rig.diag().phase[Leg::Right as usize], Phase::Landing.code());
    assert_eq!(
        rig.diag().mode[Joint::RightKnee as usize],
        JointMode::Hold.code()
    );
    // Heel-on: the right heel exceeds α_rh = 50 N ((1)).
    rig.run(30, &f((5.0, 600.0), (50.0, 0.0)));
    assert_eq!(rig.diag().phase[Leg::Right as usize], Phase::Landing.code());
    let first = rig.tick() + 1;
    let heel_on = until_change(
        &mut rig,
        &f((5.0, 500.0), (51.0, 0.0)),
        Leg::Right,
        Phase::Landing,
        100,
    );
    assert_eq!(heel_on, first + DEBOUNCE - 1);
    assert_eq!(
        rig.diag().phase,
        [Phase::Support.code(), Phase::Support.code()]
    );

    // The left leg's step: (7) ∧ (8), and landing on the toe only ((4)).
    rig.run(200, &f((5.0, 300.0), (200.0, 300.0)));
    let first = rig.tick() + 1;
    let left_off = until_change(
        &mut rig,
        &f((10.0, 40.0), (200.0, 400.0)),
        Leg::Left,
        Phase::Support,
        100,
    );
    assert_eq!(left_off, first + DEBOUNCE - 1);
    assert_eq!(
        phase(&rig.step(&f((0.0, 0.0), (200.0, 400.0))), Leg::Right),
        Phase::Support
    );
    let left_landing = until_change(
        &mut rig,
        &f((0.0, 0.0), (200.0, 400.0)),
        Leg::Left,
        Phase::Swing,
        2000,
    );
    assert_eq!(left_landing, left_off + SWING);
    let first = rig.tick() + 1;
    let left_on = until_change(
        &mut rig,
        &f((0.0, 80.0), (200.0, 400.0)),
        Leg::Left,
        Phase::Landing,
        100,
    );
    assert_eq!(left_on, first + DEBOUNCE - 1);

    // Both legs support; the walk stops. (9): t_cur − t_r > T_wait, t_r = the right heel-on.
    let t_wait = u64::from(Config::default().walk_support.t_wait_ticks);
    let standing = until_change(
        &mut rig,
        &f((0.0, 300.0), (100.0, 300.0)),
        Leg::Right,
        Phase::Support,
        10_000,
    );
    assert_eq!(standing, heel_on + t_wait + 1);
    assert_eq!(
        rig.diag().phase,
        [Phase::Standing.code(), Phase::Standing.code()]
    );
}

#[test]
fn no_swing_without_weight_on_the_other_foot() {
    let mut rig = Rig::default_config();
    rig.run(100, &f((100.0, 300.0), (100.0, 300.0)));
    // Both feet unloaded at once ((5) fails): nobody swings.
    let out = rig.run(500, &f((0.0, 0.0), (0.0, 0.0)));
    assert_eq!(out.phase, [Phase::Standing.code(); 2]);
}

#[test]
fn toe_off_needs_the_foot_to_have_been_loaded() {
    let mut rig = Rig::default_config();
    // Walking support selected with the right foot already in the air: no swing.
    let out = rig.run(500, &f((100.0, 400.0), (0.0, 0.0)));
    assert_eq!(out.phase, [Phase::Standing.code(); 2]);
    // Once it has carried weight, lifting it is a toe-off.
    rig.run(100, &f((100.0, 400.0), (0.0, 100.0)));
    rig.run(DEBOUNCE as usize, &f((100.0, 400.0), (0.0, 0.0)));
    assert_eq!(rig.diag().phase[Leg::Right as usize], Phase::Swing.code());
}

#[test]
fn only_one_leg_swings_at_a_time() {
    let mut rig = Rig::default_config();
    rig.run(100, &f((100.0, 300.0), (100.0, 300.0)));
    rig.run(DEBOUNCE as usize, &f((100.0, 300.0), (0.0, 0.0)));
    assert_eq!(rig.diag().phase[Leg::Right as usize], Phase::Swing.code());
    // The left foot unloads during the right swing: it stays in support.
    let out = rig.run(300, &f((0.0, 0.0), (0.0, 0.0)));
    assert_eq!(phase(&out, Leg::Left), Phase::Support);
}

#[test]
fn swing_tracks_the_reference_gait_with_eq_11() {
    let config = Config::default();
    let mut rig = Rig::new(&config);
    rig.run(300, &f((100.0, 300.0), (100.0, 300.0)));
    rig.run(DEBOUNCE as usize, &f((100.0, 300.0), (0.0, 0.0)));
    let g = config.gait;
    let p = config.walk_support;
    let rh = Joint::RightHip as usize;
    let rk = Joint::RightKnee as usize;
    // After the blend, the reference is the table's swing segment.
    for t in 1..SWING as u32 {
        rig.step(&f((100.0, 300.0), (0.0, 0.0)));
        let d = *rig.diag();
        if t < p.blend_ticks {
            continue;
        }
        let s = g.swing(t, p.swing_ticks);
        assert!(
            (d.reference_angle[rh] - s.angle[0]).abs() < 1e-5,
            "tick {t}"
        );
        assert!(
            (d.reference_angle[rk] - s.angle[1]).abs() < 1e-5,
            "tick {t}"
        );
        assert!(
            (d.reference_velocity[rk] - s.velocity[1]).abs() < 1e-4,
            "tick {t}"
        );
        // Eq (11): τ = K (C θ_ref − θ) + K̂ (C θ̇_ref − θ̇); θ = 0 and θ̇ = 0 here.
        let g = p.swing_gains;
        let tau = g.k[rk] * d.reference_angle[rk] + g.k_hat[rk] * d.reference_velocity[rk];
        assert!((d.tracking[rk] - tau).abs() < 1e-3, "tick {t}");
        assert!((d.requested[rk] - d.tracking[rk]).abs() < 1e-6);
    }
    // Landing holds the last sample (heel strike: hip 30° flexion), blended in from where
    // the swing ended.
    rig.step(&f((100.0, 300.0), (0.0, 0.0)));
    assert_eq!(rig.diag().phase[1], Phase::Landing.code());
    assert!((rig.diag().reference_angle[rh] - g.hip[0]).abs() < 1e-2);
    rig.run(p.blend_ticks as usize, &f((100.0, 300.0), (0.0, 0.0)));
    assert_eq!(rig.diag().phase[1], Phase::Landing.code());
    assert!((rig.diag().reference_angle[rh] - g.hip[0]).abs() < 1e-6);
    assert_eq!(rig.diag().reference_velocity[rh], 0.0);
}

#[test]
fn the_reference_gain_c_scales_the_gait() {
    let mut config = Config::default();
    config.walk_support.c = [1.0, 1.0, 1.0, 1.2];
    let mut rig = Rig::new(&config);
    rig.run(300, &f((100.0, 300.0), (100.0, 300.0)));
    rig.run(DEBOUNCE as usize, &f((100.0, 300.0), (0.0, 0.0)));
    rig.run(400, &f((100.0, 300.0), (0.0, 0.0)));
    let t = rig.diag().phase_ticks[1];
    let s = config.gait.swing(t, config.walk_support.swing_ticks);
    let d = rig.diag();
    assert!((d.reference_angle[3] - 1.2 * s.angle[1]).abs() < 1e-5);
    assert!((d.reference_angle[2] - s.angle[0]).abs() < 1e-5);
}

#[test]
fn phase_changes_do_not_step_the_pd_torque() {
    let mut rig = Rig::default_config();
    let mut seq: Vec<SensorFrame> = Vec::new();
    seq.extend(std::iter::repeat_n(f((100.0, 300.0), (100.0, 300.0)), 300));
    seq.extend(std::iter::repeat_n(f((100.0, 300.0), (0.0, 0.0)), 1000));
    seq.extend(std::iter::repeat_n(f((100.0, 300.0), (100.0, 300.0)), 300));
    let mut phases = std::collections::BTreeSet::new();
    let mut last = 0.0f32;
    for fr in &seq {
        rig.step(fr);
        let d = rig.diag();
        phases.insert(d.phase[1]);
        // The requested torque itself is continuous: it changes per tick by no more than the
        // reference moves (K Δr + K̂ Δṙ, under 5 N m with the leg held still here), where a step
        // of the table's toe-off velocity alone would be K̂ · 5 rad/s ≈ 80 N m.
        let step = (d.requested[3] - last).abs();
        assert!(
            step < 5.0,
            "requested torque stepped {step} N m at tick {}",
            rig.tick()
        );
        last = d.requested[3];
    }
    // Standing, swing, landing and support were all visited.
    assert_eq!(phases.len(), 4);
}

/// Swings `leg` from standing (the other foot loaded), then lands it with only `heel` or only
/// the toe above α: conditions (1)–(4), each ending the landing on the debounce-th tick.
fn land_on(leg: Leg, heel: bool) {
    let mut rig = Rig::default_config();
    let i = leg as usize;
    let with = |own: (f32, f32)| {
        let mut heels = [100.0; 2];
        let mut toes = [300.0; 2];
        heels[i] = own.0;
        toes[i] = own.1;
        frame(Task::WalkSupport, [0.0; 4], heels, toes)
    };
    rig.run(100, &with((100.0, 300.0)));
    let off = until_change(&mut rig, &with((0.0, 0.0)), leg, Phase::Standing, 100);
    let landing = until_change(&mut rig, &with((0.0, 0.0)), leg, Phase::Swing, 2000);
    assert_eq!(landing, off + SWING);
    let contact = if heel { (51.0, 0.0) } else { (0.0, 51.0) };
    let first = rig.tick() + 1;
    let on = until_change(&mut rig, &with(contact), leg, Phase::Landing, 100);
    assert_eq!(on, first + DEBOUNCE - 1, "{leg:?} heel={heel}");
    assert_eq!(rig.diag().phase[i], Phase::Support.code());
}

#[test]
fn condition_1_right_heel_on() {
    land_on(Leg::Right, true);
}

#[test]
fn condition_2_right_toe_on() {
    land_on(Leg::Right, false);
}

#[test]
fn condition_3_left_heel_on() {
    land_on(Leg::Left, true);
}

#[test]
fn condition_4_left_toe_on() {
    land_on(Leg::Left, false);
}

#[test]
fn conditions_6_and_8_need_the_heel_unloaded_too() {
    let mut rig = Rig::default_config();
    rig.run(100, &f((100.0, 300.0), (100.0, 300.0)));
    // Toes below β but heels still loaded: no toe-off on either side.
    let out = rig.run(500, &f((100.0, 10.0), (100.0, 10.0)));
    assert_eq!(out.phase, [Phase::Standing.code(); 2]);
    // The left heel unloads as well, the right foot carries weight: (7) ∧ (8), left swing.
    let first = rig.tick() + 1;
    let off = until_change(
        &mut rig,
        &f((10.0, 10.0), (100.0, 10.0)),
        Leg::Left,
        Phase::Standing,
        100,
    );
    assert_eq!(off, first + DEBOUNCE - 1);
    assert_eq!(
        rig.diag().phase,
        [Phase::Swing.code(), Phase::Support.code()]
    );
}

/// H-SUPPORT-3, monitor M1: a standing wearer who comes back upright from a bow (both hips
/// extending at 0.2 rad/s from 0.06 rad) is not pushed forward by the hold. Unlimited, its
/// damping term would brake the extension with more than the monitor's standing limit of hip
/// flexion; the hold limits it there, and the hip extended beyond `upright_hip` (a trailing
/// leg) keeps its full PD.
#[test]
fn the_hold_never_pushes_an_upright_standing_hip_into_flexion() {
    let config = Config::default();
    let m = config.monitor;
    let g = config.walk_support.support_gains;
    let mut rig = Rig::new(&config);
    let bow = 0.06f32;
    let pose = |hip: f32| {
        let mut fr = f((150.0, 250.0), (150.0, 250.0));
        fr.angle = [hip, 0.05, hip, 0.05];
        fr
    };
    rig.run(1500, &pose(bow));
    let mut unlimited_peak = 0.0f32;
    for k in 0..300 {
        let hip = bow - 0.2 * 1e-3 * k as f32;
        let out = rig.step(&pose(hip));
        let d = rig.diag();
        assert_eq!(d.phase, [Phase::Standing.code(); 2]);
        for j in [Joint::LeftHip as usize, Joint::RightHip as usize] {
            let unlimited = g.k[j] * (0.0 - hip) + g.k_hat[j] * (0.0 - d.velocity[j]);
            unlimited_peak = unlimited_peak.max(unlimited);
            assert!(
                d.tracking[j] <= m.standing_torque_limit
                    && out.torque[j] <= m.standing_torque_limit,
                "tick {k}: hip flexion {} N m (unlimited {unlimited}) at {hip} rad",
                d.tracking[j]
            );
        }
    }
    assert!(
        unlimited_peak > m.standing_torque_limit,
        "the case must need the limit: unlimited peak {unlimited_peak} N m"
    );
    // A hip extended beyond upright (the trailing leg of a double support) keeps its full PD.
    rig.run(500, &pose(-0.2));
    let d = rig.diag();
    let full = g.k[0] * 0.2;
    assert!(
        (d.tracking[0] - full).abs() < 0.05 * full && full > m.standing_torque_limit,
        "extended hip: {} N m against K Δθ = {full}",
        d.tracking[0]
    );
    assert_eq!(rig.diag().phase, [Phase::Standing.code(); 2]);
}
