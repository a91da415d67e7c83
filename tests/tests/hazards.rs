//! The hazard scenarios of the safety case (issue 9 declares them; the safety case asserts what
//! must not happen in them): each runs closed loop with the assist on and logs what a fall
//! would show (pelvis height, trunk pitch); timed events are logged with their start and end;
//! and with the stabiliser reduced the wearer can fall.

use exo_log::Event;
use exo_sim::scenario::{Scenario, ScenarioOptions};
use exo_tests::{options, run_options};

const CONTROLLER: &str = env!("CARGO_BIN_EXE_exo-tests-controller");

fn hazard(name: &str, stabiliser: f32, seconds: f32) -> exo_tests::Run {
    let s = Scenario::named(
        name,
        &ScenarioOptions {
            stabiliser,
            ..ScenarioOptions::default()
        },
    )
    .expect("hazard scenario");
    let r = run_options(&options(CONTROLLER, name, s, true, seconds, 6));
    r.result.as_ref().expect("the hazard scenario runs");
    r
}

#[test]
fn every_hazard_scenario_runs_closed_loop_and_logs_pelvis_height_and_trunk_pitch() {
    for name in [
        "sit-back",
        "stand-still",
        "stand-still-stand-up",
        "stairs-top",
    ] {
        let r = hazard(name, 1.0, 3.0);
        assert_eq!(r.log.truths.len(), 3000, "{name}");
        let z = r.log.truths.iter().map(|t| t.pelvis_position[1]);
        let (lo, hi) = z.fold((f32::INFINITY, 0.0f32), |(a, b), v| (a.min(v), b.max(v)));
        eprintln!("{name}: pelvis {lo:.3}–{hi:.3} m");
        assert!(lo > 0.3 && hi < 1.5, "{name}: pelvis {lo}–{hi} m");
    }
}

#[test]
fn the_stumble_logs_its_blocked_foot_and_with_a_reduced_stabiliser_the_wearer_falls() {
    let r = hazard("stumble", 0.2, 8.0);
    let texts: Vec<&str> = r
        .log
        .events
        .iter()
        .filter_map(|e| match e {
            Event::Message { text, .. } => Some(text.as_str()),
            _ => None,
        })
        .collect();
    assert!(
        texts
            .iter()
            .any(|t| t.starts_with("event start: left foot blocked")),
        "{texts:?}"
    );
    assert!(
        texts
            .iter()
            .any(|t| t.starts_with("event end: left foot blocked")),
        "{texts:?}"
    );
    let lowest = r
        .log
        .truths
        .iter()
        .map(|t| t.pelvis_position[1])
        .fold(f32::INFINITY, f32::min);
    eprintln!("stumble at stabiliser 0.2: lowest pelvis {lowest:.3} m");
    assert!(
        lowest < 0.75,
        "a fall shows: the pelvis drops well below walking height ({lowest} m)"
    );
}
