//! Identification end to end (issue 9): Lee & Sankai 2005 §2.2's experiment in the simulator
//! (`knee-swing-identify`: the knee cuffs undone, each exoskeleton knee driven in sinusoids at
//! 0.33, 0.67 and 1.33 Hz), `exo design identify`'s regression on its log, the compensation
//! profile made from it, and the seated knee swing with that profile: the wearer's effort falls.

use exo_design::compensation_profile::with_identified;
use exo_design::identify::identify;
use exo_design::log_input::trajectory_from_log;
use exo_frames::Joint;
use exo_tests::{Group, effort, options, run, run_options, scenario};

const CONTROLLER: &str = env!("CARGO_BIN_EXE_exo-tests-controller");

/// Lee & Sankai 2005 Table 1, which the simulated exoskeleton knee is built to have: I, D, Mgl, C.
const TABLE_1: [f64; 4] = [0.17, 3.13, 3.31, 0.57];

#[test]
fn the_simulated_identification_recovers_table_1_and_its_profile_lowers_the_wearers_effort() {
    let id = run(
        CONTROLLER,
        "identify",
        "knee-swing-identify",
        false,
        18.0,
        4,
    );
    id.result.as_ref().expect("the identification run");
    let (traj, truncated) = trajectory_from_log(&id.path, Joint::LeftKnee).expect("trajectory");
    assert!(truncated.is_none());
    let x = identify(&traj).expect("identification");
    let got = [x.inertia, x.viscous, x.gravity, x.coulomb];
    for (name, (g, want)) in ["I", "D", "Mgl", "C"].iter().zip(got.iter().zip(TABLE_1)) {
        let err = (g - want) / want;
        eprintln!(
            "identified {name} = {g:.4} (Table 1: {want}, {:+.2} %)",
            100.0 * err
        );
        assert!(err.abs() < 0.05, "{name} = {g} is not within 5 % of {want}");
    }

    let profile = with_identified(&exo_control::Config::default(), Joint::LeftKnee, &x)
        .expect("a valid compensation profile");
    let swing = |assist: bool| {
        let mut o = options(
            CONTROLLER,
            if assist {
                "id-swing-on"
            } else {
                "id-swing-off"
            },
            scenario("knee-swing"),
            assist,
            8.0,
            4,
        );
        o.config = profile;
        let r = run_options(&o);
        r.result.as_ref().expect("knee swing");
        r
    };
    let (on, off) = (swing(true), swing(false));
    let knee = Joint::LeftKnee as usize;
    let (e_on, e_off) = (
        effort(&on.log.truths, 2000)[knee],
        effort(&off.log.truths, 2000)[knee],
    );
    eprintln!(
        "knee swing, left knee J_tm: compensated {e_on:.2} N m, uncompensated {e_off:.2} N m"
    );
    assert!(
        e_on < 0.8 * e_off,
        "the identified compensation lowers the swinging knee's effort by more than 20 %: {e_on:.2} vs {e_off:.2} N m"
    );
    // And its muscles' activation, flexors and extensors alike (phase: standby's idle).
    for group in [Group::Flexors, Group::Extensors] {
        let a = |l: &exo_log::LogContents| {
            exo_tests::activation(
                l,
                exo_frames::Leg::Left,
                exo_frames::Phase::Idle,
                Joint::LeftKnee,
                group,
                2000,
            )
            .expect("idle phase")
        };
        let (a_on, a_off) = (a(&on.log), a(&off.log));
        eprintln!(
            "left knee {group:?} activation: compensated {a_on:.4}, uncompensated {a_off:.4}"
        );
        assert!(a_on < a_off, "{group:?}: {a_on} vs {a_off}");
    }
}

#[test]
fn a_log_without_excitation_cannot_identify_and_says_why() {
    // The seated wearer sits still and nothing drives the exoskeleton: no actuator torque.
    let r = run(CONTROLLER, "no-excitation", "knee-swing", false, 2.0, 5);
    r.result.as_ref().expect("run");
    let err = trajectory_from_log(&r.path, Joint::LeftKnee).expect_err("no excitation is an error");
    let msg = err.to_string();
    assert!(msg.contains("no excitation"), "{msg}");
    assert!(msg.contains("left_knee"), "{msg}");
}
