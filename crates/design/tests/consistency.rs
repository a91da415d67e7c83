//! exo-control's default gains and filter coefficients are what exo-design computes from the
//! model files in docs/control/models/ (to 1e-6 relative: the defaults are stored as f32, whose
//! rounding is 6e-8 relative, so 1e-6 catches any real difference and no rounding noise).

use exo_control::compensation::CompensationConfig;
use exo_design::butterworth::lowpass;
use exo_design::discretize::zoh;
use exo_design::kalman::design_kalman;
use exo_design::lq::design_lq;
use exo_design::matrix::Mat;
use exo_design::model_file::ModelFile;
use std::path::PathBuf;

fn model(name: &str) -> ModelFile {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../docs/control/models")
        .join(name);
    ModelFile::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn close(what: &str, got: f64, want: f32) {
    let want = f64::from(want);
    let tol = if want == 0.0 {
        1e-12
    } else {
        1e-6 * want.abs()
    };
    assert!(
        (got - want).abs() <= tol,
        "{what}: exo-design {got:e}, exo-control default {want:e}"
    );
}

#[test]
fn lq_gain_matches_the_default() {
    let d = design_lq(&model("lq_knee.toml")).expect("designable");
    for joint in [
        CompensationConfig::default().left_knee,
        CompensationConfig::default().right_knee,
    ] {
        for i in 0..3 {
            close(
                &format!("k[{i}]"),
                d.dare.k[(0, i)],
                joint.admittance.lq_gain[i],
            );
        }
    }
}

#[test]
fn kalman_gains_match_the_defaults() {
    let c = CompensationConfig::default().right_knee.observer;
    let d = design_kalman(&model("kalman_knee.toml")).expect("designable");
    for i in 0..2 {
        close(&format!("l[{i}]"), d.l[(i, 0)], c.gain_angle[i]);
    }
    let d = design_kalman(&model("kalman_knee_velocity.toml")).expect("designable");
    for i in 0..2 {
        for j in 0..2 {
            close(
                &format!("l[{i}][{j}]"),
                d.l[(i, j)],
                c.gain_angle_velocity[i][j],
            );
        }
    }
    // The observer's plant is the model files' A (and the LQ plant's upper block).
    let a = model("kalman_knee.toml").a.expect("a");
    for i in 0..2 {
        for j in 0..2 {
            close(&format!("a[{i}][{j}]"), a[(i, j)], c.a[i][j]);
        }
    }
}

#[test]
fn filter_sections_match_the_defaults() {
    let c = CompensationConfig::default();
    let f = lowpass(4, 4.0, 1000.0).expect("valid");
    for (s, (got, want)) in f
        .sos
        .iter()
        .zip(c.right_knee.inertia.sos.iter())
        .enumerate()
    {
        for k in 0..6 {
            close(&format!("inertia sos[{s}][{k}]"), got[k], want[k]);
        }
    }
    let f = lowpass(2, 25.0, 1000.0).expect("valid");
    for k in 0..6 {
        close(
            &format!("velocity sos[{k}]"),
            f.sos[0][k],
            c.estimator.velocity_sos[k],
        );
        close(
            &format!("acceleration sos[{k}]"),
            f.sos[0][k],
            c.estimator.acceleration_sos[k],
        );
    }
}

#[test]
fn admittance_model_discretisation_matches_the_default() {
    let a = CompensationConfig::default().right_knee.admittance;
    let (i, b, k) = (
        f64::from(a.inertia),
        f64::from(a.damping),
        f64::from(a.stiffness),
    );
    let f = Mat::from_row_slice(3, 3, &[0.0, 1.0, 0.0, -k / i, -b / i, 0.0, 1.0, 0.0, 0.0]);
    let g = Mat::from_row_slice(3, 1, &[0.0, 1.0 / i, 0.0]);
    let (phi, gamma) = zoh(&f, &g, 0.001).expect("valid");
    for r in 0..3 {
        for c in 0..3 {
            close(&format!("phi[{r}][{c}]"), phi[(r, c)], a.phi[r][c]);
        }
        close(&format!("gamma[{r}]"), gamma[(r, 0)], a.gamma[r]);
    }
}
