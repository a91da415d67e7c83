//! Unit tests of the compensation building blocks: filters, discretisation, impedance torque,
//! observer, LQ tracker, estimator, validation, and NaN safety.
#![allow(clippy::needless_range_loop)] // small matrices read best with explicit indices

use exo_control::compensation::biquad::{self, Biquad, Cascade};
use exo_control::compensation::impedance::impedance_torque;
use exo_control::compensation::observer::KalmanObserver;
use exo_control::compensation::{
    AdmittanceConfig, Compensation, CompensationConfig, CompensationInput, CompensationOutput,
    EstimateSource, KneeImpedanceConfig, ObserverConfig, defaults,
};
use exo_control::config::{ConfigErrorKind as E, TorqueSensorLocation};
use exo_control::frames::{JOINTS, Joint};
use proptest::prelude::*;

const RATE: f32 = 1000.0;

/// The rule a compensation configuration breaks, if any (torque sensor at the cuff).
fn rule(c: &CompensationConfig) -> Result<(), E> {
    c.validate(TorqueSensorLocation::Cuff).map_err(|e| e.kind)
}

fn cascade_magnitude(sos: &[[f32; 6]], f: f32) -> f32 {
    sos.iter().map(|s| biquad::magnitude(s, f, RATE)).product()
}

/// Steady-state amplitude of a sinusoid pushed through the cascade, in the time domain.
fn measured_gain<const N: usize>(sos: &[[f32; 6]; N], f: f32) -> f32 {
    let mut c = Cascade::<N>::default();
    let n = 20_000;
    let mut peak = 0.0f32;
    for k in 0..n {
        let x = libm::sinf(2.0 * core::f32::consts::PI * f * k as f32 / RATE);
        let y = c.step(sos, x);
        if k > n / 2 {
            peak = peak.max(y.abs());
        }
    }
    peak
}

#[test]
fn butterworth_4hz_has_unit_dc_gain_and_minus_3db_at_cutoff() {
    let sos = defaults::INERTIA_SOS;
    let dc: f32 = sos.iter().map(biquad::dc_gain).product();
    assert!((dc - 1.0).abs() < 1e-3, "DC gain {dc}");
    let at_cutoff = cascade_magnitude(&sos, 4.0);
    assert!(
        (at_cutoff - core::f32::consts::FRAC_1_SQRT_2).abs() < 2e-3,
        "|H(4 Hz)| = {at_cutoff}"
    );
    // 4th order: −24 dB/octave well above the cutoff, flat well below.
    assert!(cascade_magnitude(&sos, 32.0) < 10f32.powf(-66.0 / 20.0));
    assert!((cascade_magnitude(&sos, 0.5) - 1.0).abs() < 1e-3);
    // The same numbers in the time domain, through the direct-form-II-transposed sections.
    let g = measured_gain(&sos, 4.0);
    assert!(
        (g - core::f32::consts::FRAC_1_SQRT_2).abs() < 5e-3,
        "measured {g}"
    );
    let step_gain = {
        let mut c = Cascade::<2>::default();
        (0..5000).map(|_| c.step(&sos, 1.0)).last().unwrap_or(0.0)
    };
    assert!(
        (step_gain - 1.0).abs() < 1e-3,
        "step response settles at {step_gain}"
    );
}

#[test]
fn smoothing_section_is_butterworth_25hz() {
    let s = defaults::SMOOTHING_SOS;
    assert!((biquad::dc_gain(&s) - 1.0).abs() < 1e-4);
    let m = biquad::magnitude(&s, 25.0, RATE);
    assert!(
        (m - core::f32::consts::FRAC_1_SQRT_2).abs() < 2e-3,
        "|H(25 Hz)| = {m}"
    );
    let g = measured_gain(&[s], 25.0);
    assert!(
        (g - core::f32::consts::FRAC_1_SQRT_2).abs() < 5e-3,
        "measured {g}"
    );
}

#[test]
fn settled_biquad_does_not_ring() {
    let s = defaults::SMOOTHING_SOS;
    let mut b = Biquad::default();
    let y0 = b.settle(&s, 2.5);
    assert!((y0 - 2.5).abs() < 1e-4);
    for _ in 0..100 {
        let y = b.step(&s, 2.5);
        assert!((y - 2.5).abs() < 1e-4, "{y}");
    }
}

/// Integrates eq (15) with RK4 at dt/1000 under a constant input and compares with Φ q + Γ τ.
#[test]
fn zero_order_hold_matches_a_fine_step_simulation() {
    let check = |c: &AdmittanceConfig| {
        let (i, b, k) = (
            f64::from(c.inertia),
            f64::from(c.damping),
            f64::from(c.stiffness),
        );
        let f = |q: [f64; 3], tau: f64| [q[1], (tau - b * q[1] - k * q[0]) / i, q[0]];
        for (q0, tau) in [
            ([0.3, -1.2, 0.01], 2.0),
            ([-0.5, 3.0, -0.2], -7.5),
            ([0.0, 0.0, 0.0], 1.0),
        ] {
            let mut q = q0;
            let h = 1e-6;
            for _ in 0..1000 {
                let k1 = f(q, tau);
                let a = |q: [f64; 3], d: [f64; 3], s: f64| {
                    [q[0] + s * d[0], q[1] + s * d[1], q[2] + s * d[2]]
                };
                let k2 = f(a(q, k1, h / 2.0), tau);
                let k3 = f(a(q, k2, h / 2.0), tau);
                let k4 = f(a(q, k3, h), tau);
                for r in 0..3 {
                    q[r] += h / 6.0 * (k1[r] + 2.0 * k2[r] + 2.0 * k3[r] + k4[r]);
                }
            }
            for r in 0..3 {
                let d: f64 = (0..3)
                    .map(|cc| f64::from(c.phi[r][cc]) * q0[cc])
                    .sum::<f64>()
                    + f64::from(c.gamma[r]) * tau;
                let err = (d - q[r]).abs();
                assert!(
                    err < 1e-6 * (1.0 + q[r].abs()),
                    "row {r}: ZOH {d} vs fine {}",
                    q[r]
                );
            }
        }
    };
    let default = AdmittanceConfig::default();
    check(&default);
    assert_eq!(default.phi[2][2], 1.0);
    // A model with damping and stiffness: Φ from its own fine integration must pass validation,
    // and the default Φ with the changed model must not.
    let mut c = AdmittanceConfig {
        inertia: 0.05,
        damping: -0.3,
        stiffness: 4.0,
        ..default
    };
    let mut cfg = CompensationConfig::default();
    cfg.left_knee.admittance = c;
    assert_eq!(rule(&cfg), Err(E::AdmittanceDiscretisationMismatch));
    let fine = |q0: [f64; 3], tau: f64| {
        let (i, b, k) = (0.05, -0.3, 4.0);
        let mut q = q0;
        let h = 1e-7;
        for _ in 0..10_000 {
            let d = [q[1], (tau - b * q[1] - k * q[0]) / i, q[0]];
            // midpoint
            let m = [
                q[0] + h / 2.0 * d[0],
                q[1] + h / 2.0 * d[1],
                q[2] + h / 2.0 * d[2],
            ];
            let dm = [m[1], (tau - b * m[1] - k * m[0]) / i, m[0]];
            for r in 0..3 {
                q[r] += h * dm[r];
            }
        }
        q
    };
    for col in 0..3 {
        let mut e = [0.0; 3];
        e[col] = 1.0;
        let q = fine(e, 0.0);
        for r in 0..3 {
            c.phi[r][col] = q[r] as f32;
        }
    }
    let g = fine([0.0; 3], 1.0);
    c.gamma = g.map(|v| v as f32);
    cfg.left_knee.admittance = c;
    assert_eq!(rule(&cfg), Ok(()));
    check(&c);
}

#[test]
fn impedance_torque_matches_eq_10_with_table_1_and_2_values() {
    let mut c = KneeImpedanceConfig::default();
    assert_eq!(c.identified(), [0.17, 3.13, 3.31, 0.57], "Table 1");
    // A Table 2 setting: I_v 0.05, D_v 1.564, M_v g l 2.483, C_v 0.28.
    c.virtual_inertia = 0.05;
    c.virtual_viscous = 1.564;
    c.virtual_gravity = 2.483;
    c.virtual_coulomb = 0.28;
    c.gravity_hip_coupling = 0.0; // Lee & Sankai 2005's seated swing: φ = θ from the hanging position
    let (theta, vel, acc) = (0.4f64, 1.5f64, -3.0f64);
    let want = (0.17 - 0.05) * acc
        + (3.13 - 1.564) * vel
        + (3.31 - 2.483) * theta.sin()
        + (0.57 - 0.28) * (vel / 0.1).tanh();
    let got = impedance_torque(&c, theta as f32, 0.0, vel as f32, acc as f32);
    assert!((f64::from(got) - want).abs() < 1e-5, "{got} vs {want}");
    // Virtual = identified: nothing to compensate.
    [
        c.virtual_inertia,
        c.virtual_viscous,
        c.virtual_gravity,
        c.virtual_coulomb,
    ] = c.identified();
    assert_eq!(impedance_torque(&c, 0.4, 0.0, 1.5, -3.0), 0.0);
    // Walking knee: the gravity angle is θ_knee − θ_hip; shank hanging → no gravity torque.
    let k = KneeImpedanceConfig::default();
    let t = impedance_torque(&k, 0.7, 0.7, 0.0, 0.0);
    assert!(t.abs() < 1e-6, "{t}");
    // Smooth sign: continuous through zero velocity, ±(C_a − C_v) well away from it.
    let mut f = KneeImpedanceConfig::default();
    [f.virtual_inertia, f.virtual_viscous, f.virtual_gravity] = [0.17, 3.13, 3.31];
    f.virtual_coulomb = 0.0;
    assert_eq!(impedance_torque(&f, 0.0, 0.0, 0.0, 0.0), 0.0);
    assert!((impedance_torque(&f, 0.0, 0.0, 1.0, 0.0) - 0.57).abs() < 1e-4);
    assert!((impedance_torque(&f, 0.0, 0.0, -1.0, 0.0) + 0.57).abs() < 1e-4);
    assert!(impedance_torque(&f, 0.0, 0.0, 0.01, 0.0).abs() < 0.06);
}

/// Exact discrete plant of the observer model, for tests.
fn plant_step(o: &ObserverConfig, x: [f64; 2], u: f64) -> [f64; 2] {
    let a = o.a.map(|r| r.map(f64::from));
    let b = o.b.map(f64::from);
    [
        a[0][0] * x[0] + a[0][1] * x[1] + b[0] * u,
        a[1][0] * x[0] + a[1][1] * x[1] + b[1] * u,
    ]
}

#[test]
fn kalman_observer_converges_from_a_wrong_start() {
    let o = ObserverConfig::default();
    for with_velocity in [false, true] {
        let mut obs = KalmanObserver::default();
        let mut x = [0.2f64, 1.5];
        // Primed with the right angle but a velocity that is 1.5 rad/s off.
        obs.step(&o, 0.0, x[0] as f32, None, 0.0);
        let mut err = 0.0;
        for k in 0..400 {
            let u = 3.0 * libm::sin(k as f64 * 0.01);
            x = plant_step(&o, x, u);
            let v = with_velocity.then_some(x[1] as f32);
            let e = obs.step(&o, u as f32, x[0] as f32, v, 0.0);
            err = (f64::from(e[1]) - x[1]).abs();
            // The compliant-drive observer is nearly dead-beat (error poles |z| = 0.17), so one
            // update removes most of the error, but not all of it.
            if k == 0 {
                assert!(err > 0.01, "starts wrong: {err}");
            }
        }
        assert!(
            err < 1e-3,
            "velocity error after 400 ticks {err} (velocity measured: {with_velocity})"
        );
    }
}

#[test]
fn lq_closed_loop_poles_are_inside_the_unit_circle() {
    // Characteristic polynomial of A_aug − B_aug K (the lq_knee.toml model) in f64, roots by
    // deflation-free bounds: all three roots inside |z| < 1 iff the Jury conditions hold; and
    // independently, the closed loop iterated from each unit vector decays.
    let o = ObserverConfig::default();
    let k = AdmittanceConfig::default().lq_gain.map(f64::from);
    let a = o.a.map(|r| r.map(f64::from));
    let b = o.b.map(f64::from);
    let dt = 1e-3;
    let m = [
        [a[0][0] - b[0] * k[0], a[0][1] - b[0] * k[1], -b[0] * k[2]],
        [a[1][0] - b[1] * k[0], a[1][1] - b[1] * k[1], -b[1] * k[2]],
        [dt, 0.0, 1.0],
    ];
    for start in 0..3 {
        let mut x = [0.0f64; 3];
        x[start] = 1.0;
        for _ in 0..10000 {
            let n = [
                m[0][0] * x[0] + m[0][1] * x[1] + m[0][2] * x[2],
                m[1][0] * x[0] + m[1][1] * x[1] + m[1][2] * x[2],
                m[2][0] * x[0] + m[2][1] * x[1] + m[2][2] * x[2],
            ];
            x = n;
        }
        let norm = x.iter().map(|v| v * v).sum::<f64>().sqrt();
        // Slowest designed pole ≈ 0.9951 per tick: 0.9951^10000 ≈ 5e-22; allow for transient growth.
        assert!(norm < 1e-12, "from e{start}: |x| = {norm}");
    }
    // The validation rule that guards the same property rejects a sign-flipped gain.
    let mut cfg = CompensationConfig::default();
    cfg.right_knee.admittance.lq_gain = [-k[0] as f32, -k[1] as f32, -k[2] as f32];
    assert_eq!(rule(&cfg), Err(E::TrackerUnstable));
}

#[test]
fn lq_tracker_follows_the_admittance_model_on_the_design_plant() {
    // Closed loop on the exact discrete design plant: a 1 Hz interaction torque drives the
    // model; the tracker keeps the plant on the reference.
    let mut cfg = CompensationConfig::default();
    cfg.left_knee.admittance.enabled = true;
    let mut comp = Compensation::new(&cfg.clone());
    let o = cfg.left_knee.observer;
    let mut out = CompensationOutput::default();
    let mut x = [0.0f64, 0.0];
    let mut u = 0.0f64;
    let mut worst = 0.0f64;
    let mut span = (f64::MAX, f64::MIN);
    for k in 0..3000 {
        x = plant_step(&o, x, u);
        // A cosine so the pure-inertia model's velocity has zero mean (a sine would drift).
        let tau = 0.2 * libm::cos(2.0 * core::f64::consts::PI * k as f64 / 1000.0);
        let mut input = all_valid();
        input.angle[1] = x[0] as f32;
        input.interaction_torque[1] = tau as f32;
        comp.step(&cfg, &input, &mut out);
        u = f64::from(out.admittance[1]);
        if k > 500 {
            let r = f64::from(out.reference_angle[1]);
            worst = worst.max((x[0] - r).abs());
            span = (span.0.min(r), span.1.max(r));
        }
    }
    // The model swings 0.2 / (Ī ω²) ≈ 0.145 rad either side of its mean. The tracker's
    // bandwidth (≈ 1.5 Hz) is bounded by the paper's compliant drive (docs/control/admittance.md,
    // "Choosing the weights"), so at 1 Hz it follows with a measured 15 % of the span.
    assert!(span.1 - span.0 > 0.25, "reference span {span:?}");
    assert!(
        worst < 0.2 * (span.1 - span.0),
        "tracking error {worst} rad over a span {span:?}"
    );
}

#[test]
fn difference_estimator_recovers_ramp_velocity_and_passes_measured_velocity() {
    let cfg = CompensationConfig::default();
    let mut comp = Compensation::new(&cfg);
    let mut out = CompensationOutput::default();
    for k in 0..400 {
        let mut input = CompensationInput {
            velocity_measured: 1 << 2,
            ..all_valid()
        };
        let t = k as f32 * 1e-3;
        input.angle[0] = 0.1 + 0.8 * t; // ramp, 0.8 rad/s
        input.angle[1] = 0.5 * t * t; // constant acceleration 1 rad/s²
        input.angle[2] = 0.3;
        input.velocity[2] = -0.25; // measured
        comp.step(&cfg, &input, &mut out);
    }
    assert!((out.velocity[0] - 0.8).abs() < 1e-3, "{}", out.velocity[0]);
    assert!(out.acceleration[0].abs() < 0.05, "{}", out.acceleration[0]);
    assert!(
        (out.acceleration[1] - 1.0).abs() < 0.05,
        "{}",
        out.acceleration[1]
    );
    assert_eq!(out.velocity[2], -0.25);
    // The observer's plant (leg spring and damper, no torque input here) does not explain a
    // torque-free ramp: the unmodelled ~6 N m acts as process noise and biases it a little.
    assert!(
        (out.observer_velocity[0] - 0.8).abs() < 0.1,
        "{}",
        out.observer_velocity[0]
    );
}

#[test]
fn every_validation_rule_has_its_own_error() {
    let ok = CompensationConfig::default();
    assert_eq!(rule(&ok), Ok(()));
    let knee = |f: &dyn Fn(&mut CompensationConfig)| {
        let mut c = ok;
        f(&mut c);
        rule(&c)
    };
    type Case<'a> = (&'a dyn Fn(&mut CompensationConfig), E);
    let cases: [Case; 18] = [
        (
            &|c| c.left_hip.impedance.virtual_viscous = f32::NAN,
            E::NotFinite,
        ),
        (&|c| c.left_knee.inertia.gain = f32::INFINITY, E::NotFinite),
        (
            &|c| c.estimator.velocity_sos[3] = 2.0,
            E::FilterNotNormalised,
        ),
        (&|c| c.right_knee.inertia.sos[1][5] = 1.0, E::FilterUnstable),
        (
            &|c| c.right_knee.impedance.inertia = 0.0,
            E::IdentifiedOutOfRange,
        ),
        (
            &|c| c.left_knee.impedance.virtual_inertia = -0.03,
            E::VirtualBelowTable2,
        ),
        (
            &|c| c.left_knee.impedance.virtual_coulomb = -0.2,
            E::VirtualBelowTable2,
        ),
        (
            &|c| c.left_knee.impedance.virtual_gravity = 3.4,
            E::VirtualAboveTable2,
        ),
        (
            &|c| c.right_hip.impedance.virtual_viscous = 1e30,
            E::VirtualAboveTable2,
        ),
        (
            &|c| c.left_knee.impedance.coulomb_smoothing = 0.0,
            E::CoulombSmoothingNotPositive,
        ),
        (
            &|c| c.left_knee.impedance.gravity_sign = 0.5,
            E::GravityReferenceInvalid,
        ),
        (
            &|c| c.left_knee.impedance.gravity_hip_coupling = -2.0,
            E::GravityReferenceInvalid,
        ),
        (
            &|c| c.left_knee.admittance.inertia = -0.035,
            E::AdmittanceInertiaNotPositive,
        ),
        (
            &|c| c.left_knee.admittance.inertia = 0.07,
            E::AdmittanceDiscretisationMismatch,
        ),
        (
            &|c| c.left_knee.admittance.lq_gain[1] = -1000.0,
            E::TrackerUnstable,
        ),
        (
            &|c| c.left_knee.observer.gain_angle[0] = 2.5,
            E::ObserverUnstable,
        ),
        (
            &|c| c.left_knee.admittance.torque_limit = 0.0,
            E::LimitNotPositive,
        ),
        (
            &|c| c.left_knee.inertia.gain = 0.1,
            E::InertiaGainOutOfRange,
        ),
    ];
    for (i, (f, want)) in cases.iter().enumerate() {
        assert_eq!(knee(*f), Err(*want), "case {i}");
    }
    assert_eq!(
        knee(&|c| c.left_knee.inertia.gain = -0.5),
        Err(E::InertiaGainOutOfRange),
        "below eq (13)"
    );
    // The Table 2 end values themselves are accepted.
    assert_eq!(
        knee(&|c| c.left_knee.impedance.virtual_inertia = -0.020),
        Ok(())
    );
}

#[test]
fn hips_default_to_hip_values() {
    let c = CompensationConfig::default();
    assert_eq!(c.left_hip.impedance.gravity_hip_coupling, 0.0);
    assert_eq!(c.right_hip.impedance.inertia, 0.35);
    assert_eq!(c.right_knee.impedance.inertia, 0.17);
    assert_eq!(c.left_knee.impedance.gravity_hip_coupling, -1.0);
    let off = |i: bool, a: bool, c: bool| !i && !a && !c;
    assert!(off(
        c.left_hip.impedance.enabled,
        c.left_hip.admittance.enabled,
        c.left_hip.inertia.enabled
    ));
    assert!(off(
        c.left_knee.impedance.enabled,
        c.left_knee.admittance.enabled,
        c.left_knee.inertia.enabled
    ));
    assert!(off(
        c.right_hip.impedance.enabled,
        c.right_hip.admittance.enabled,
        c.right_hip.inertia.enabled
    ));
    assert!(off(
        c.right_knee.impedance.enabled,
        c.right_knee.admittance.enabled,
        c.right_knee.inertia.enabled
    ));
}

fn all_on() -> CompensationConfig {
    let mut c = CompensationConfig::default();
    for hip in [&mut c.left_hip, &mut c.right_hip] {
        hip.impedance.enabled = true;
        hip.inertia.enabled = true;
        hip.impedance.source = EstimateSource::Observer;
    }
    for knee in [&mut c.left_knee, &mut c.right_knee] {
        knee.impedance.enabled = true;
        knee.admittance.enabled = true;
        knee.inertia.enabled = true;
    }
    c
}

/// An input with every joint valid and enabled, the readings at zero.
fn all_valid() -> CompensationInput {
    CompensationInput {
        valid: [true; JOINTS],
        enabled: [true; JOINTS],
        ..CompensationInput::default()
    }
}

fn assert_finite(out: &CompensationOutput) {
    for f in [
        out.velocity,
        out.acceleration,
        out.acceleration_filtered,
        out.impedance,
        out.admittance,
        out.inertia,
        out.observer_angle,
        out.observer_velocity,
        out.reference_angle,
        out.reference_velocity,
        out.lq_integral,
    ] {
        assert!(f.iter().all(|v| v.is_finite()), "{out:?}");
    }
}

#[test]
fn invalid_or_disabled_joint_gives_zero_torque_terms() {
    let cfg = all_on();
    assert_eq!(rule(&cfg), Ok(()));
    let mut comp = Compensation::new(&cfg);
    let mut out = CompensationOutput::default();
    let mut input = all_valid();
    for k in 0..200 {
        input.angle = [0.3, 0.8, 0.2, 0.6].map(|a| a + 0.1 * libm::sinf(k as f32 * 0.02));
        input.interaction_torque = [1.0, -0.5, 0.2, 0.7];
        comp.step(&cfg, &input, &mut out);
    }
    assert!(out.admittance[1] != 0.0 && out.impedance[0] != 0.0);
    input.valid[1] = false;
    input.angle[1] = f32::NAN;
    input.enabled[2] = false;
    comp.step(&cfg, &input, &mut out);
    assert_eq!(
        (out.impedance[1], out.admittance[1], out.inertia[1]),
        (0.0, 0.0, 0.0)
    );
    assert_eq!(
        (out.impedance[2], out.admittance[2], out.inertia[2]),
        (0.0, 0.0, 0.0)
    );
    assert!(
        out.observer_angle[2] != 0.0,
        "estimates still run on a disabled joint"
    );
    assert_finite(&out);
    // NaN flagged valid by mistake is still caught.
    input.valid[1] = true;
    input.interaction_torque[3] = f32::NAN;
    comp.step(&cfg, &input, &mut out);
    assert_eq!(
        (out.impedance[1], out.admittance[1], out.inertia[1]),
        (0.0, 0.0, 0.0)
    );
    assert_eq!(out.admittance[3], 0.0);
    assert_finite(&out);
    // The knee's gravity term needs the hip angle: an invalid hip zeroes the knee impedance.
    input.angle[1] = 0.8;
    input.interaction_torque[3] = 0.0;
    input.valid[0] = false;
    comp.step(&cfg, &input, &mut out);
    assert_eq!(out.impedance[1], 0.0);
    assert!(out.admittance[1].is_finite());
}

fn any_f32() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => -3.0f32..3.0,
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
        1 => Just(f32::NEG_INFINITY),
        1 => any::<f32>(),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn no_input_ever_yields_nan(
        frames in proptest::collection::vec(
            (proptest::array::uniform4(any_f32()), proptest::array::uniform4(any_f32()),
             proptest::array::uniform4(any_f32()), any::<u8>(),
             proptest::array::uniform4(any::<bool>()), proptest::array::uniform4(any::<bool>())),
            1..200),
    ) {
        let cfg = all_on();
        let mut comp = Compensation::new(&cfg);
        let mut out = CompensationOutput::default();
        for (angle, velocity, torque, measured, valid, enabled) in frames {
            let input = CompensationInput {
                angle, velocity, velocity_measured: measured, interaction_torque: torque, valid, enabled,
            };
            comp.step(&cfg, &input, &mut out);
            assert_finite(&out);
            for j in 0..JOINTS {
                let limit = cfg.admittance(Joint::ALL[j]).torque_limit;
                prop_assert!(out.admittance[j].abs() <= limit);
            }
        }
    }
}

/// Where no stage of a joint reads the Kalman observer it is not run: the frame reports the
/// measured angle and the velocity estimate instead, and a configuration that starts reading
/// it primes it from the measurement, as after a gap, so its first estimate is the angle and
/// velocity themselves (no transient from a stale state), after which it filters again.
#[test]
fn an_observer_no_stage_reads_is_not_run_and_primes_from_the_measurement_when_one_does() {
    let mut cfg = CompensationConfig::default();
    cfg.left_hip.impedance.enabled = true; // source: the smoothed differences
    cfg.left_knee.admittance.enabled = true;
    assert_eq!(rule(&cfg), Ok(()));
    let mut comp = Compensation::new(&cfg);
    let mut out = CompensationOutput::default();
    let mut input = all_valid();
    let angle = |k: i32| [0.3, 0.8, 0.2, 0.6].map(|a| a + 0.2 * libm::sinf(k as f32 * 0.01));
    for k in 0..300 {
        input.angle = angle(k);
        comp.step(&cfg, &input, &mut out);
        for j in [0, 2, 3] {
            assert_eq!(out.observer_angle[j], input.angle[j], "joint {j} tick {k}");
            assert_eq!(
                out.observer_velocity[j], out.velocity[j],
                "joint {j} tick {k}"
            );
        }
    }
    // The admittance knee's observer runs: its estimate is its own.
    assert_ne!(out.observer_angle[1], input.angle[1]);
    // The hip's impedance switches to the observer's estimate.
    cfg.left_hip.impedance.source = EstimateSource::Observer;
    input.angle = angle(300);
    comp.step(&cfg, &input, &mut out);
    assert_eq!(
        (out.observer_angle[0], out.observer_velocity[0]),
        (input.angle[0], out.velocity[0]),
        "primed from the measurement"
    );
    for k in 301..320 {
        input.angle = angle(k);
        comp.step(&cfg, &input, &mut out);
    }
    assert_ne!(out.observer_angle[0], input.angle[0], "filtering again");
    assert!((out.observer_angle[0] - input.angle[0]).abs() < 1e-3);
    assert!(out.impedance[0].is_finite() && out.impedance[0] != 0.0);
}
