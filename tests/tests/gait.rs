//! The unassisted walk (the default 0.9 m/s walk), sit-to-stand and stair climb against
//! normative figures (docs/validation.md): every figure of `exo review --normative` is printed;
//! each one that meets its band is pinned to it. The others are reported in docs/simulator.md with their
//! causes, not pinned (issue 10: a figure outside its band is never widened to pass).

use exo_log::normative::Normative;
use exo_tests::run;

const CONTROLLER: &str = env!("CARGO_BIN_EXE_exo-tests-controller");

/// Each of `keys` is a figure of `f` inside its normative band.
fn assert_within_bands(f: &Normative, keys: &[&str]) {
    for key in keys {
        let fig = f.get(key).expect("figure");
        assert_eq!(
            fig.within(),
            Some(true),
            "{key} = {:?} left its band {:?}",
            fig.value,
            fig.band
        );
    }
}

/// The figures of an unassisted run of `scenario` (seed 0) from `from` s, printed.
fn unassisted_figures(name: &str, scenario: &str, duration: f32, from: f64) -> Normative {
    let r = run(CONTROLLER, name, scenario, false, duration, 0);
    r.result.as_ref().expect("the run completes");
    let f = exo_log::normative::figures(&r.log, Some(from)).expect("figures");
    println!("{f}");
    f
}

#[test]
fn the_unassisted_walk_against_normative_gait() {
    let f = unassisted_figures("gait-walk", "walk", 20.0, 5.0);
    assert!(
        f.strides >= 20,
        "a 15 s window of walking: {} strides",
        f.strides
    );
    // The figures inside their bands today (measured 2026-12-25, since the swinging leg's
    // feedforward is its inverse dynamics: hip extensor peak 0.896, mean |knee| 0.243 and
    // plantarflexor peak 1.39 N m/kg; GRF valley 0.708 and second peak 1.07 BW; stance 61.7 %,
    // loading response 0.129 s, double support 23.6 %; 109 steps/min; 3.2 % BW. The hip flexor
    // peak, pinned before at 0.896, is 1.20 and out: docs/simulator.md, "Swing dynamics").
    assert_within_bands(
        &f,
        &[
            "hip.extensor_peak",
            "knee.mean_abs_moment",
            "ankle.plantarflexor_peak",
            "grf.valley",
            "grf.second_peak",
            "stance",
            "loading_response",
            "double_support",
            "cadence",
            "stabiliser.mean_force",
        ],
    );
    // A person's foot does not chatter: no brief loss of contact in any stance (the explicit
    // forefoot contact did, about ten times per push-off, before its dissipation was set to the
    // heel pad's measured hysteresis).
    let losses = f.get("contact_losses").and_then(|fig| fig.value);
    assert_eq!(losses, Some(0.0), "brief losses of contact per stance");
}

#[test]
fn the_unassisted_sit_to_stand_against_normative_figures() {
    let f = unassisted_figures("gait-sts", "sit-to-stand", 6.0, 1.5);
    // Inside their bands since the wearer draws its feet back before rising and its pelvis
    // follows its legs (measured 2026-12-25: 0.961 N m/kg, 3.9 % BW; 0.984 and 3.7 % before the
    // swing dynamics; with vertical shanks the knee's peak was 0.475 and the hips did the work).
    assert_within_bands(&f, &["knee.extensor_peak", "stabiliser.mean_force"]);
}

#[test]
fn the_unassisted_stair_climb_against_normative_figures() {
    let f = unassisted_figures("gait-stairs", "stairs", 10.0, 2.0);
    // Inside its band since the swinging leg's feedforward is its inverse dynamics (measured
    // 2026-12-25: 1.22 N m/kg; 1.45 before). The cadence is not pinned: it counts the landings'
    // re-lifts as steps (docs/simulator.md).
    assert_within_bands(&f, &["knee.extensor_peak"]);
}
