//! LQ and Kalman designs: tiny DARE residual, stable closed loop, the Kalman gain against a long
//! run of the time-varying filter, and clear errors for bad models.

use exo_design::kalman::design_kalman;
use exo_design::lq::design_lq;
use exo_design::matrix::{Mat, max_abs, spectral_radius};
use exo_design::model_file::ModelFile;

const TRACKER: &str = r#"
# continuous joint with error integral, discretised at 1 kHz
dt = 0.001
a = [[0.0, 1.0, 0.0], [-23.9, -4.35, 0.0], [1.0, 0.0, 0.0]]
b = [[0.0], [2.17], [0.0]]
q = [[40000.0, 0.0, 0.0], [0.0, 4.0, 0.0], [0.0, 0.0, 1.0e7]]
r = [[0.0025]]
"#;

fn model(text: &str) -> ModelFile {
    ModelFile::from_toml_str(text, "m.toml").expect("parses")
}

#[test]
fn lq_residual_is_tiny_and_the_closed_loop_is_stable() {
    let d = design_lq(&model(TRACKER)).expect("designable");
    let scale = max_abs(&d.dare.p);
    assert!(
        d.dare.residual < 1e-12 * scale,
        "{} vs {scale}",
        d.dare.residual
    );
    let acl = &d.a - &d.b * &d.dare.k;
    let rho = spectral_radius(&acl).expect("eig");
    assert!(rho < 1.0 && (rho - d.dare.closed_loop_radius).abs() < 1e-12);
    // P is symmetric positive definite here (Q > 0).
    assert!(max_abs(&(&d.dare.p - d.dare.p.transpose())) < 1e-9 * scale);
    assert!(d.dare.p.symmetric_eigenvalues().iter().all(|v| *v > 0.0));
}

#[test]
fn lq_gain_is_optimal_against_perturbed_gains() {
    // The cost x0ᵀ P x0 is the minimum: any perturbed stabilising gain costs more.
    let d = design_lq(&model(TRACKER)).expect("designable");
    let (a, b) = (&d.a, &d.b);
    let m = model(TRACKER);
    let (q, r) = (m.q.expect("q"), m.r.expect("r"));
    let cost = |k: &Mat| {
        let acl = a - b * k;
        let w = &q + k.transpose() * &r * k;
        exo_design::riccati::discrete_lyapunov(&acl, &w).expect("stable")
    };
    let x0 = Mat::from_column_slice(3, 1, &[0.01, 0.1, 0.0]);
    let best = (x0.transpose() * cost(&d.dare.k) * &x0)[(0, 0)];
    for (i, f) in [(0, 1.05), (1, 0.95), (2, 1.1)] {
        let mut k = d.dare.k.clone();
        k[(0, i)] *= f;
        let c = (x0.transpose() * cost(&k) * &x0)[(0, 0)];
        assert!(c > best, "perturbing k[{i}] lowered the cost: {c} < {best}");
    }
}

#[test]
fn kalman_gain_equals_the_limit_of_the_time_varying_filter() {
    let text = r#"
a = [[1.0, 0.001], [-0.024, 0.9956]]
c = [[1.0, 0.0]]
q = [[1.0e-10, 0.0], [0.0, 1.18e-4]]
r = [[7.66e-10]]
"#;
    let d = design_kalman(&model(text)).expect("designable");
    let m = model(text);
    let (a, c, q, r) = (
        m.a.expect("a"),
        m.c.expect("c"),
        m.q.expect("q"),
        m.r.expect("r"),
    );
    // Time-varying recursion from a large prior: P⁻ → L → P⁺ → next P⁻.
    let mut p = Mat::identity(2, 2);
    let mut l = Mat::zeros(2, 1);
    for _ in 0..20_000 {
        let s = &c * &p * c.transpose() + &r;
        l = &p * c.transpose() * s.try_inverse().expect("s > 0");
        let p_post = (Mat::identity(2, 2) - &l * &c) * &p;
        p = &a * p_post * a.transpose() + &q;
    }
    let dl = max_abs(&(&l - &d.l)) / max_abs(&d.l);
    let dp = max_abs(&(&p - &d.p)) / max_abs(&d.p);
    assert!(dl < 1e-9 && dp < 1e-9, "L rel diff {dl}, P rel diff {dp}");
    assert!(d.error_radius < 1.0);
}

#[test]
fn bad_models_give_clear_errors() {
    let cases = [
        // dims mismatch
        (
            "a = [[1.0, 0.0], [0.0, 1.0]]\nb = [[1.0]]\nq = [[1.0, 0.0], [0.0, 1.0]]\nr = [[1.0]]",
            "dimension",
        ),
        // non-symmetric q
        (
            "a = [[0.5]]\nb = [[1.0]]\nq = [[1.0, 2.0], [0.0, 1.0]]\nr = [[1.0]]",
            "dimension",
        ),
        (
            "a = [[0.5, 0.0], [0.0, 0.5]]\nb = [[1.0], [1.0]]\nq = [[1.0, 2.0], [0.0, 1.0]]\nr = [[1.0]]",
            "not symmetric",
        ),
        // indefinite q, non-positive r
        (
            "a = [[0.5]]\nb = [[1.0]]\nq = [[-1.0]]\nr = [[1.0]]",
            "indefinite",
        ),
        (
            "a = [[0.5]]\nb = [[1.0]]\nq = [[1.0]]\nr = [[0.0]]",
            "positive definite",
        ),
        // unstabilisable: an unstable mode that b cannot reach
        (
            "a = [[1.5, 0.0], [0.0, 0.5]]\nb = [[0.0], [1.0]]\nq = [[1.0, 0.0], [0.0, 1.0]]\nr = [[1.0]]",
            "not stabilisable",
        ),
        // missing key
        ("a = [[0.5]]\nq = [[1.0]]\nr = [[1.0]]", "missing key `b`"),
        // bad dt
        (
            "dt = -1.0\na = [[0.5]]\nb = [[1.0]]\nq = [[1.0]]\nr = [[1.0]]",
            "dt",
        ),
    ];
    for (text, needle) in cases {
        let e = model(text);
        let err = design_lq(&e).expect_err(text).to_string();
        assert!(err.contains(needle), "{text}\n-> {err}");
    }
    // NaN cannot even be written in a model without being caught.
    let e = ModelFile::from_toml_str("a = [[nan]]", "m.toml").expect_err("nan");
    assert!(e.to_string().contains("non-finite"), "{e}");
    // Kalman: undetectable unstable mode.
    let m = model(
        "a = [[1.5, 0.0], [0.0, 0.5]]\nc = [[0.0, 1.0]]\nq = [[1.0, 0.0], [0.0, 1.0]]\nr = [[1.0]]",
    );
    let err = design_kalman(&m).expect_err("undetectable").to_string();
    assert!(err.contains("not detectable"), "{err}");
}
