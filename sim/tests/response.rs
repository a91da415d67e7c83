//! The wearer's response to a torque it did not expect (issue 9): a 10 N m, 100 ms pulse at the
//! knee and at the hip, seated and standing, run headless (no controller: only the pulse acts
//! through the exoskeleton's joint), compared with the same run without the pulse.
//!
//! Seated, the wearer sits still with the shanks hanging relaxed: the knee is a pendulum whose
//! response the literature's parameters predict (Aguirre-Ollinger et al. 2010 §7.3: a seated
//! leg of I_h = 0.26 kg m², b_h = 2.0 N m s/rad, k_h = 11 N m/rad; Winter 2009's shank and foot
//! give 0.41 kg m² about the knee; relaxed-knee pendulum tests give damping down to
//! ≈ 0.3 N m s/rad), with the worn exoskeleton's Lee & Sankai 2005 Table 1 values added. The
//! simulated deflection must lie inside the range that 1-DOF model spans over those parameters.

use exo_sim::body::{DT, WEARER_JOINTS};
use exo_sim::run::Headless;
use exo_sim::run::schedule::{JointPulse, Timed};
use exo_sim::scenario::motion::{KneeMotion, Motion, Seated};
use exo_sim::scenario::{Scenario, ScenarioOptions};

const PULSE_AT: f32 = 2.0;
const PULSE: f32 = 10.0;
const PULSE_S: f32 = 0.1;
/// How much less than the literature's 1-DOF pendulum the multibody may yield (see the test).
const MODEL_MARGIN: f64 = 0.15;

/// Peak deflection of wearer joint `joint` after a pulse there, rad: the largest difference of
/// the joint's angle from the unperturbed run's within a second of the pulse. With `relative_to`
/// another joint's angle is subtracted first (the shank's rotation in the world is the knee's
/// angle less the hip's: the pendulum swings in the world, and the thigh yields a little on the
/// seat under the knee's reaction).
fn deflection(scenario: &Scenario, joint: usize, relative_to: Option<usize>) -> f32 {
    let pulse = Timed::new(
        PULSE_AT,
        Some(PULSE_AT + PULSE_S),
        JointPulse {
            joint,
            torque: PULSE,
        },
    );
    let mut a = Headless::new(scenario, vec![pulse]).expect("perturbed");
    let mut b = Headless::new(scenario, Vec::new()).expect("unperturbed");
    let angle = |h: &Headless| {
        let a = h.state().angle;
        a[joint] - relative_to.map_or(0.0, |r| a[r])
    };
    let mut peak = 0.0f32;
    for k in 0..((PULSE_AT + 1.0) / DT) as usize {
        a.step();
        b.step();
        if k as f32 * DT >= PULSE_AT {
            peak = peak.max((angle(&a) - angle(&b)).abs());
        }
    }
    peak
}

/// Peak of θ for I θ̈ + B θ̇ + C sgn θ̇ + K θ = τ(t) (the pulse), from rest, integrated finely.
fn one_dof_peak(i: f64, b: f64, c: f64, k: f64) -> f64 {
    let dt = 1e-4;
    let (mut th, mut w, mut peak) = (0.0f64, 0.0f64, 0.0f64);
    for n in 0..(1.0 / dt) as usize {
        let t = n as f64 * dt;
        let tau = if t < f64::from(PULSE_S) {
            f64::from(PULSE)
        } else {
            0.0
        };
        let coulomb = c * (w / 0.01).clamp(-1.0, 1.0);
        w += (tau - b * w - coulomb - k * th) / i * dt;
        th += w * dt;
        peak = peak.max(th.abs());
    }
    peak
}

fn seated_still() -> Scenario {
    let mut s = Scenario::named("knee-swing", &ScenarioOptions::default()).expect("knee-swing");
    if let Motion::Seated(seated) = &mut s.motion {
        *seated = Seated {
            knee: KneeMotion::Relaxed,
            ..*seated
        };
    }
    s
}

#[test]
fn a_relaxed_seated_knee_yields_to_a_10_n_m_pulse_as_the_literatures_pendulum_predicts() {
    let knee = WEARER_JOINTS
        .iter()
        .position(|n| *n == "left_knee")
        .unwrap();
    let hip = WEARER_JOINTS.iter().position(|n| *n == "left_hip").unwrap();
    let got = deflection(&seated_still(), knee, Some(hip));
    // The pendulum with the worn exoskeleton (Table 1: I 0.17, D 3.13, M g l 3.31, C 0.57).
    let mut range = (f64::INFINITY, 0.0f64);
    // I_h: Aguirre-Ollinger et al.'s 0.26 to Winter's segments for a 1.85 m, 80 kg adult.
    for i_leg in [0.26, 0.52] {
        for b_leg in [0.3, 2.0] {
            for k_leg in [10.0, 12.0] {
                let p = one_dof_peak(i_leg + 0.17, b_leg + 3.13, 0.57, k_leg + 3.31);
                range = (range.0.min(p), range.1.max(p));
            }
        }
    }
    eprintln!(
        "seated relaxed knee: 10 N m × 100 ms deflects {got:.3} rad; literature pendulum range {:.3}–{:.3} rad",
        range.0, range.1
    );
    // The multibody yields ≈ 5 % less than the 1-DOF pendulum of its own numbers without the
    // exoskeleton (the foot swings at its relaxed ankle, the thigh yields on the seat) and
    // ≈ 12 % less with it (docs/simulator.md, "Response"): a 15 % margin below the range.
    let low = range.0 * (1.0 - MODEL_MARGIN);
    assert!(
        (low..=range.1).contains(&f64::from(got)),
        "{got} rad outside the pendulum's {range:?} (low end with the model margin {low:.3})"
    );
}

#[test]
fn a_seated_hip_pulse_does_not_lift_the_thigh_off_the_seat() {
    // Thigh, shank and foot weigh ≈ 13 kg with their centre ≈ 0.25 m ahead of the hip: ≈ 30 N m
    // of gravity moment, three times the pulse, so the seat keeps the thigh where it is.
    let hip = WEARER_JOINTS.iter().position(|n| *n == "left_hip").unwrap();
    let got = deflection(&seated_still(), hip, None);
    eprintln!("seated hip: 10 N m × 100 ms deflects {got:.4} rad");
    assert!(got < 0.02, "{got} rad");
}

#[test]
fn a_standing_knee_and_hip_yield_like_muscle_held_joints() {
    // Standing, the wearer holds its posture with the stiffness of active muscle: the
    // deflection is of the order of pulse / stiffness for a stiffness of 50–1000 N m/rad (the
    // range of active-joint stiffness from perturbation studies of the ankle, knee and hip),
    // within a factor of two for the pulse's dynamics.
    let s = Scenario::named("stand-still", &ScenarioOptions::default()).expect("stand-still");
    for name in ["left_knee", "left_hip"] {
        let j = WEARER_JOINTS.iter().position(|n| *n == name).unwrap();
        let got = deflection(&s, j, None);
        let (lo, hi) = (0.5 * PULSE / 1000.0, 2.0 * PULSE / 50.0);
        eprintln!(
            "standing {name}: 10 N m × 100 ms deflects {got:.4} rad (effective stiffness ≈ {:.0} N m/rad); band {lo:.4}–{hi:.3} rad",
            PULSE / got.max(1e-6)
        );
        assert!((lo..=hi).contains(&got), "{name}: {got} rad");
    }
}
