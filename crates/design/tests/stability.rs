//! Aguirre-Ollinger et al. 2010 stability figures, each on the model its figure belongs to, against the paper's
//! numbers. Tolerances: the closed forms eq (9) and (13) are exact statements about the
//! simplified model, so the numerical pole search must agree to bisection precision; Fig. 9's
//! "about 10 dB" is read off a plot, so ±1 dB.

use exo_design::stability::detailed::{Drive, Encoder};
use exo_design::stability::simplified::{
    admittance_gain_db, numeric_ic_lower_bound, numeric_min_virtual_inertia,
};
use exo_design::stability::{
    DetailedModel, SensorPort, SimplifiedModel, StabilityParameters, alpha_threshold,
};

#[test]
fn eq9_min_virtual_inertia_matches_the_closed_loop_poles_for_any_kp() {
    let p = StabilityParameters::default();
    let analytic = p.min_virtual_inertia();
    assert!((analytic - 0.005_781_77).abs() < 1e-8, "{analytic}");
    // Eq (10): I_arm + I_h ≫ I_s, so the bound is close to I_m.
    assert!((analytic - p.i_m).abs() / p.i_m < 0.03);
    for k_p in [0.1, 1.0, 10.0] {
        let m = SimplifiedModel {
            k_p,
            ..SimplifiedModel::new(p, 0.0)
        };
        let numeric = numeric_min_virtual_inertia(&m).expect("boundary exists");
        assert!(
            (numeric - analytic).abs() / analytic < 1e-6,
            "k_p {k_p}: {numeric} vs {analytic}"
        );
    }
}

#[test]
fn eq13_ic_bound_matches_the_closed_loop_poles() {
    let p = StabilityParameters::default();
    assert!((p.ic_lower_bound() + 0.4509).abs() < 1e-12);
    for k_p in [0.3, 1.0, 3.0] {
        let m = SimplifiedModel {
            k_p,
            ..SimplifiedModel::new(p, 0.0)
        };
        let numeric = numeric_ic_lower_bound(&m).expect("boundary exists");
        assert!(
            (numeric - p.ic_lower_bound()).abs() < 1e-4,
            "k_p {k_p}: {numeric} vs {}",
            p.ic_lower_bound()
        );
        // Just inside the bound the loop is stable, just outside it is not.
        assert!(
            SimplifiedModel {
                ic: numeric + 1e-3,
                ..m
            }
            .is_stable()
            .expect("poles")
        );
        assert!(
            !SimplifiedModel {
                ic: numeric - 1e-3,
                ..m
            }
            .is_stable()
            .expect("poles")
        );
    }
}

#[test]
fn fig9_admittance_gain_at_1hz_is_about_10_db() {
    let p = StabilityParameters::default();
    let m = SimplifiedModel::new(p, 0.0);
    let db = admittance_gain_db(&m, -0.8 * (p.i_arm + p.i_h), 1.0);
    assert!((db - 10.0).abs() < 1.0, "{db} dB");
    // At high frequency all admittances converge to the I_c = 0 one (seed, Fig. 9 text).
    let high = admittance_gain_db(&m, -0.8 * (p.i_arm + p.i_h), 50.0);
    assert!(high.abs() < 1.0, "{high} dB at 50 Hz");
}

#[test]
fn the_alpha_threshold_is_a_true_stability_boundary_of_the_detailed_model() {
    // Rigid drive, Ī = 0.1: a configuration where our design is stable at I_c = 0.
    let mut d = DetailedModel::seed_with_our_controller();
    d.drive = Drive::Rigid;
    d.controller = d
        .controller
        .with_admittance_model(0.1, 0.0, 0.0)
        .expect("valid");
    let t = alpha_threshold(&d).expect("analysis runs");
    assert!(t.radius_at_zero < 1.0);
    let ic = t.ic.expect("a boundary below I_c = 0");
    assert!(d.radius(ic + 1e-3).expect("radius") < 1.0);
    assert!(d.radius(ic - 1e-3).expect("radius") > 1.0);
    let alpha = t.alpha.expect("alpha");
    assert!((d.params.ic_for_alpha(alpha) - ic).abs() < 1e-12);
}

/// Issue 3: the default design (docs/control/derive_defaults.py) is stable on the paper's own
/// compliant cable drive with its motor encoder, and the α_i threshold exists at both sensor
/// ports. The figures are ours (stability.md explains why they differ from the paper's 0.53).
#[test]
fn default_design_is_stable_on_the_seed_compliant_drive_with_a_finite_alpha() {
    for (port, alpha_expected) in [(SensorPort::S, 0.257), (SensorPort::P, 0.141)] {
        let d = DetailedModel {
            port,
            ..DetailedModel::seed_with_our_controller()
        };
        let t = alpha_threshold(&d).expect("analysis runs");
        assert!(t.radius_at_zero < 1.0, "{port:?}: {t:?}");
        // The slowest pole at I_c = 0 is the leg's own swing (< 1 Hz), not the drive resonance.
        assert!(t.dominant_pole_hz < 2.0, "{port:?}: {t:?}");
        let ic = t.ic.expect("a boundary below I_c = 0");
        assert!(d.radius(ic + 1e-3).expect("radius") < 1.0);
        assert!(d.radius(ic - 1e-3).expect("radius") > 1.0);
        let alpha = t.alpha.expect("alpha");
        assert!(
            (alpha - alpha_expected).abs() < 0.005,
            "{port:?}: α_i = {alpha}"
        );
    }
}

/// Issue 8 (H-COMP-1): exo-control's table of `I_c` thresholds per torque-sensor location and
/// wearer damping is what the detailed analysis finds (within 1 %), rounded toward zero (never
/// looser), so the bound the controller enforces is the analysis' with the stated margin.
#[test]
fn the_controllers_inertia_gain_table_is_the_analysis_rounded_toward_zero() {
    use exo_control::config::TorqueSensorLocation as L;
    use exo_design::stability::{bound_model, controller_bound};
    for location in [L::DriveSide, L::Cuff] {
        for b_h in [0.25, 0.5, 1.0, 2.0] {
            let analysis = alpha_threshold(&bound_model(location, b_h))
                .expect("analysis runs")
                .ic
                .expect("a threshold");
            let c = controller_bound(location, b_h).expect("bound");
            assert!(
                c.table_threshold >= analysis && c.table_threshold <= 0.99 * analysis,
                "{location:?} b_h = {b_h}: table {} vs analysis {analysis}",
                c.table_threshold
            );
            assert!((c.bound - 0.8 * c.table_threshold).abs() < 1e-6);
        }
        // Between the table's points the interpolation is on the safe side of the analysis
        // (the threshold is concave in the damping).
        let c = controller_bound(location, 0.75).expect("bound");
        let analysis = c.analysis_threshold.expect("a threshold");
        assert!(c.table_threshold >= analysis, "{location:?}: {c:?}");
    }
}

#[test]
fn our_default_design_on_the_seed_drive_is_reported_not_hidden() {
    // The default gains on the paper's compliant drive: whatever the verdict, the analysis
    // must give a finite radius and either a boundary or an explicit "unstable at I_c = 0".
    for encoder in [Encoder::Motor, Encoder::Output] {
        let d = DetailedModel {
            encoder,
            ..DetailedModel::seed_with_our_controller()
        };
        let t = alpha_threshold(&d).expect("analysis runs");
        assert!(t.radius_at_zero.is_finite());
        assert_eq!(t.alpha.is_none(), t.ic.is_none());
        if t.radius_at_zero >= 1.0 {
            assert!(t.alpha.is_none());
        }
        eprintln!("{encoder:?}: {t:?}");
    }
}

#[test]
fn bad_parameters_are_errors() {
    let mut d = DetailedModel::seed_with_our_controller();
    d.params.i_h = -1.0;
    assert!(d.radius(0.0).is_err());
    let d = DetailedModel::seed_with_our_controller();
    assert!(d.radius(f64::NAN).is_err());
    assert!(d.controller.with_admittance_model(0.0, 0.0, 0.0).is_err());
}
