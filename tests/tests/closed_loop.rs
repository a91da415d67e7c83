//! Closed-loop runs of the scenarios through the real transport: the simulator in this process,
//! the controller in its own process, iceoryx2 shared memory between them, MCAP logs read back.

use exo_control::Config;
use exo_frames::{Leg, Phase, SensorFrame};
use exo_log::{Event, LogContents};
use exo_sim::scenario::{Kind, KneeSwing, RaceMode};
use exo_tests::{activation, effort, python_check, run};
use std::collections::HashMap;

const CONTROLLER: &str = env!("CARGO_BIN_EXE_exo-tests-controller");

/// The sensor frame the controller was answering when a phase transition was logged at
/// controller tick `tick`.
fn sensor_at(log: &LogContents, tick: u64) -> SensorFrame {
    let seq = log
        .torques
        .iter()
        .find(|t| t.tick == tick)
        .map(|t| t.seq)
        .unwrap_or_else(|| panic!("no torque frame with tick {tick}"));
    *log.sensors
        .iter()
        .find(|s| s.seq == seq)
        .unwrap_or_else(|| panic!("no sensor frame with seq {seq}"))
}

fn transitions(log: &LogContents) -> Vec<(u64, Leg, Phase, Phase)> {
    log.events
        .iter()
        .filter_map(|e| match e {
            Event::PhaseTransition {
                tick,
                leg,
                from,
                to,
            } => Some((*tick, *leg, *from, *to)),
            _ => None,
        })
        .collect()
}

/// Longest phase 2 of a walking leg, ticks (1 ms): phase 2 lasts ≈ 0.8 s of the 1.1 s cycle.
const P2_MAX_TICKS: u64 = 1300;

#[test]
fn walk_phases_alternate_on_the_other_foots_frf() {
    let c = Config::default();
    let on = run(CONTROLLER, "walk-on", Kind::Walk, true, 5.0, 1);
    on.result.as_ref().expect("assisted walk runs");
    assert!(on.log.truncated.is_none());

    let tr = transitions(&on.log);
    let mut per_leg: HashMap<Leg, usize> = HashMap::new();
    let tol = c.debounce.frf_hysteresis;
    for (tick, leg, from, to) in &tr {
        let s = sensor_at(&on.log, *tick);
        let other = leg.other() as usize;
        match (from, to) {
            // Seed 000 §3.3.1: phase 1 starts when the other foot's rear FRF exceeds V_r ...
            (Phase::Idle | Phase::P2, Phase::P1) => assert!(
                s.frf_heel[other] >= c.walk.rear_threshold - tol,
                "{leg:?} -> P1 at {tick} with other heel {} N",
                s.frf_heel[other]
            ),
            // ... and phase 2 when its front FRF exceeds V_f.
            (Phase::P1, Phase::P2) => assert!(
                s.frf_toe[other] >= c.walk.front_threshold - tol,
                "{leg:?} -> P2 at {tick} with other toe {} N",
                s.frf_toe[other]
            ),
            // The wearer stopped: the phase timed out.
            (Phase::P1 | Phase::P2, Phase::Idle) => {}
            _ => panic!("{leg:?}: transition {from:?} -> {to:?} is not in seed 000's walking"),
        }
        if *to == Phase::P2 {
            *per_leg.entry(*leg).or_default() += 1;
        }
    }
    assert!(
        per_leg.get(&Leg::Left).copied().unwrap_or(0) >= 2
            && per_leg.get(&Leg::Right).copied().unwrap_or(0) >= 2,
        "each leg goes through phase 2 at least twice in 5 s: {per_leg:?}"
    );

    // Every step is detected: a missed heel strike of the other foot leaves a leg in phase 2
    // for a second gait cycle (≈ 2 s, the cycle being 1.1 s) or times it out to idle.
    let end = on.log.sensors.last().map_or(0, |s| s.tick);
    for leg in Leg::ALL {
        let mut entered: Option<u64> = None;
        for (tick, l, from, to) in &tr {
            if *l != leg {
                continue;
            }
            if *from == Phase::P2
                && let Some(t0) = entered.take()
            {
                assert!(
                    tick - t0 < P2_MAX_TICKS,
                    "{leg:?} stayed in phase 2 from tick {t0} to {tick}: a step was missed"
                );
            }
            if *to == Phase::P2 {
                entered = Some(*tick);
            }
            assert!(
                *to != Phase::Idle,
                "{leg:?} timed out to idle at tick {tick}: {tr:?}"
            );
        }
        if let Some(t0) = entered {
            assert!(
                end.saturating_sub(t0) < P2_MAX_TICKS,
                "{leg:?} in phase 2 from tick {t0} to the end ({end})"
            );
        }
    }

    assert_eq!(python_check(&on.path), None);
}

/// Seed 000 §4.2.1 / Fig. 9a: the hip assist (+8 N m in phase 1, −8 N m in phase 2) lowers the
/// activation of the hip flexor in phase 1 and of the hip extensor in phase 2, the muscles it
/// assists (activation level A, eq (1), muscle torque as the proxy), summed over both legs; and
/// the wearer's total effort J_τm (eq (12)) after the first step is lower than unassisted.
#[test]
fn walk_assist_lowers_the_activation_of_the_assisted_hip_muscles_and_the_effort() {
    let on = run(CONTROLLER, "walk-effort-on", Kind::Walk, true, 10.0, 1);
    let off = run(CONTROLLER, "walk-effort-off", Kind::Walk, false, 10.0, 1);
    on.result.as_ref().expect("assisted walk runs");
    off.result.as_ref().expect("unassisted walk runs");
    let total = |log: &LogContents| -> f64 {
        let mut sum = 0.0;
        for leg in Leg::ALL {
            for (phase, sign) in [(Phase::P1, 1.0), (Phase::P2, -1.0)] {
                sum += activation(log, leg, phase, leg.hip(), sign)
                    .unwrap_or_else(|| panic!("{leg:?} never in {phase:?}"));
            }
        }
        sum
    };
    let (a_on, a_off) = (total(&on.log), total(&off.log));
    assert!(
        a_on < a_off,
        "assisted hip-muscle activation {a_on:.2} N m should be below unassisted {a_off:.2} N m"
    );
    let sum = |e: [f64; 4]| e.iter().sum::<f64>();
    let (e_on, e_off) = (effort(&on.log.truths, 1000), effort(&off.log.truths, 1000));
    eprintln!("walk effort J_tm on {e_on:.1?} off {e_off:.1?}");
    assert!(
        sum(e_on) < sum(e_off),
        "assisted walk effort {e_on:.1?} should be below unassisted {e_off:.1?}"
    );
}

#[test]
fn sit_to_stand_goes_through_phases_1_to_4_and_assist_lowers_effort() {
    let c = Config::default();
    let on = run(CONTROLLER, "sts-on", Kind::SitToStand, true, 4.5, 2);
    let off = run(CONTROLLER, "sts-off", Kind::SitToStand, false, 4.5, 2);
    on.result.as_ref().expect("assisted sit-to-stand runs");
    off.result.as_ref().expect("unassisted sit-to-stand runs");
    let tr: Vec<_> = transitions(&on.log)
        .into_iter()
        .filter(|t| t.1 == Leg::Right)
        .collect();
    let phases: Vec<Phase> = tr.iter().map(|t| t.3).collect();
    assert_eq!(phases, [Phase::P2, Phase::P3, Phase::P4], "{tr:?}");
    let right = Leg::Right as usize;
    let (hf, ha) = (c.debounce.frf_hysteresis, c.debounce.angle_hysteresis);
    let s2 = sensor_at(&on.log, tr[0].0);
    assert!(
        s2.frf_heel[right] >= c.stand_up.rear_threshold - hf,
        "{s2:?}"
    );
    let s3 = sensor_at(&on.log, tr[1].0);
    assert!(
        s3.frf_heel[right] >= c.stand_up.peak_threshold() - hf,
        "phase 3 at {} N, below 80 % of V_max",
        s3.frf_heel[right]
    );
    let s4 = sensor_at(&on.log, tr[2].0);
    assert!(s4.angle[exo_frames::Joint::RightHip as usize] <= c.stand_up.hip_threshold + ha);

    let total = |e: [f64; 4]| e.iter().sum::<f64>();
    let (e_on, e_off) = (effort(&on.log.truths, 0), effort(&off.log.truths, 0));
    assert!(
        total(e_on) < total(e_off),
        "assisted effort {e_on:?} should be below unassisted {e_off:?}"
    );
    assert_eq!(python_check(&on.path), None);
}

#[test]
fn stairs_phase_sequence_follows_seed_000_and_assist_lowers_effort() {
    let c = Config::default();
    let on = run(CONTROLLER, "stairs-on", Kind::Stairs, true, 6.0, 3);
    let off = run(CONTROLLER, "stairs-off", Kind::Stairs, false, 6.0, 3);
    on.result.as_ref().expect("assisted stairs run");
    off.result.as_ref().expect("unassisted stairs run");
    let tol = c.debounce.frf_hysteresis;
    let tr = transitions(&on.log);
    for leg in Leg::ALL {
        assert!(
            tr.iter().any(|t| t.1 == leg && t.3 == Phase::P3),
            "the {leg:?} leg lands on a tread (phase 3) at least once: {tr:?}"
        );
    }
    for (tick, leg, from, to) in tr {
        let s = sensor_at(&on.log, tick);
        let (own, other) = (leg as usize, leg.other() as usize);
        match (from, to) {
            (Phase::Idle | Phase::P3, Phase::P1) => {
                assert!(s.frf_toe[other] >= c.stairs.other_front_threshold - tol)
            }
            (Phase::P1, Phase::P2) => assert!(
                s.angle[leg.hip() as usize] >= c.stairs.hip_threshold - c.debounce.angle_hysteresis
            ),
            (Phase::P2, Phase::P3) => {
                assert!(s.frf_toe[own] >= c.stairs.own_front_threshold - tol)
            }
            (_, Phase::Idle) => {}
            _ => panic!("{leg:?}: {from:?} -> {to:?} is not in seed 000's stair sequence"),
        }
    }
    let total = |e: [f64; 4]| e.iter().sum::<f64>();
    let (e_on, e_off) = (effort(&on.log.truths, 0), effort(&off.log.truths, 0));
    eprintln!("effort J_tm on {e_on:?} off {e_off:?}");
    assert!(
        total(e_on) < total(e_off),
        "assisted effort {e_on:?} should be below unassisted {e_off:?}"
    );
}

/// Steady-state swing frequency from the knee angle's zero crossings about its mean, Hz.
fn swing_frequency(log: &LogContents, from_tick: u64) -> f64 {
    let knee = exo_frames::Joint::LeftKnee as usize;
    let a: Vec<f64> = log
        .truths
        .iter()
        .filter(|t| t.tick >= from_tick)
        .map(|t| f64::from(t.angle[knee]))
        .collect();
    let mean = a.iter().sum::<f64>() / a.len().max(1) as f64;
    let ups: Vec<usize> = (1..a.len())
        .filter(|&i| a[i - 1] < mean && a[i] >= mean)
        .collect();
    if ups.len() < 2 {
        return 0.0;
    }
    (ups.len() - 1) as f64 / ((ups[ups.len() - 1] - ups[0]) as f64 * 1e-3)
}

/// Seed 002 §8–9: in the race the wearer pushes in phase with the knee's velocity, so the leg
/// swings at the natural frequency of whatever is coupled to it. The exoskeleton's rendered
/// inertia (BASELINE, admittance with `I_c = 0`) lowers the steady-state frequency below the
/// UNCOUPLED leg's; emulated inertia compensation (ASSIST, `I_c < 0`) raises it above BASELINE.
/// Several noise seeds, each condition from the same start.
#[test]
fn knee_swing_race_inertia_compensation_raises_the_swing_frequency() {
    let race = |mode, name: &str, seed| {
        let r = run(
            CONTROLLER,
            name,
            Kind::KneeSwing(KneeSwing::Race(mode)),
            true,
            10.0,
            seed,
        );
        r.result.as_ref().expect("race runs");
        // Seed 002 §8: the steady state is the second half of the trial.
        swing_frequency(&r.log, 5000)
    };
    for seed in 1..=3 {
        let fu = race(RaceMode::Uncoupled, "race-uncoupled", seed);
        let fb = race(RaceMode::Baseline, "race-baseline", seed);
        let fa = race(RaceMode::Assist, "race-assist", seed);
        eprintln!(
            "seed {seed}: race steady-state swing frequency uncoupled {fu:.3} Hz, baseline {fb:.3} Hz, assist {fa:.3} Hz"
        );
        assert!(fb > 0.2, "seed {seed}: the baseline leg swings ({fb} Hz)");
        assert!(
            fb < fu,
            "seed {seed}: the exoskeleton's inertia lowers the swing frequency: baseline {fb:.3} Hz vs uncoupled {fu:.3} Hz"
        );
        assert!(
            fa > fb,
            "seed {seed}: inertia compensation raises the swing frequency: {fa:.3} Hz vs baseline {fb:.3} Hz"
        );
    }
}

#[test]
fn the_same_seed_gives_the_same_log() {
    let a = run(CONTROLLER, "det-a", Kind::Walk, true, 1.0, 7);
    let b = run(CONTROLLER, "det-b", Kind::Walk, true, 1.0, 7);
    a.result.as_ref().expect("run a");
    b.result.as_ref().expect("run b");
    // docs/determinism.md: every message and the metadata, except the wall-clock keys.
    assert_eq!(
        exo_log::same_run(&a.log, &b.log, exo_log::WALL_CLOCK_KEYS),
        Ok(())
    );
}

#[test]
fn replaying_the_logged_sensor_frames_gives_bit_identical_torques() {
    let r = run(CONTROLLER, "replay", Kind::SitToStand, true, 3.0, 8);
    r.result.as_ref().expect("run");
    let config = exo_profile::from_toml_str(
        &r.log.metadata.as_ref().expect("metadata").profile_toml,
        "<log>",
    )
    .expect("the logged profile parses");
    let mut c = exo_control::Controller::new(&config).expect("valid");
    assert_eq!(r.log.sensors.len(), r.log.torques.len());
    for (s, t) in r.log.sensors.iter().zip(&r.log.torques) {
        let again = c.step(s);
        assert_eq!(again.torque.map(f32::to_bits), t.torque.map(f32::to_bits));
        assert_eq!(again.seq, t.seq);
    }
}
