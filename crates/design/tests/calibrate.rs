//! Calibration from simulated unassisted trials: the thresholds follow the subject's own FRF
//! and angle statistics, a subject shaped like the paper's wearer gets the paper's numbers, and
//! trials that do not show the motion are errors.

mod support;

use exo_control::Config;
use exo_design::calibrate::{SensorSeries, TrialTask, calibrate, csv_columns};
use exo_design::csv::Table;
use std::f64::consts::PI;
use std::fmt::Write as _;
use support::Rng;

/// A smooth bump of height `peak` centred at `c` with half-width `w` (raised cosine).
fn bump(t: f64, c: f64, w: f64, peak: f64) -> f64 {
    if (t - c).abs() < w {
        peak * 0.5 * (1.0 + (PI * (t - c) / w).cos())
    } else {
        0.0
    }
}

/// Level walking, 1.1 s cycle, heel peak `heel`, toe peak `toe`, feet half a cycle apart.
fn walking(seconds: f64, heel: f64, toe: f64, seed: u64) -> SensorSeries {
    let n = (seconds * 1000.0) as usize;
    let mut rng = Rng::new(seed);
    let mut s = empty(n);
    for k in 0..n {
        let t = k as f64 * 0.001;
        for leg in 0..2 {
            let ph = (t / 1.1 + 0.5 * leg as f64).fract() * 1.1;
            s.frf_heel[leg][k] = bump(ph, 0.15, 0.15, heel) + 2.0 * rng.normal().abs();
            s.frf_toe[leg][k] = bump(ph, 0.45, 0.2, toe) + 2.0 * rng.normal().abs();
            s.angle[2 * leg][k] = 0.3 * (2.0 * PI * (t / 1.1 + 0.5 * leg as f64)).sin();
            s.angle[2 * leg + 1][k] = 0.3 + 0.3 * (2.0 * PI * (t / 1.1 + 0.5 * leg as f64)).cos();
        }
    }
    s
}

fn empty(n: usize) -> SensorSeries {
    SensorSeries {
        origin: "sim".into(),
        dt: 0.001,
        frf_heel: [vec![0.0; n], vec![0.0; n]],
        frf_toe: [vec![0.0; n], vec![0.0; n]],
        angle: [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]],
    }
}

fn value(c: &exo_design::calibrate::Calibration, key: &str) -> f64 {
    c.findings
        .iter()
        .find(|f| f.key == key)
        .unwrap_or_else(|| panic!("no finding {key}"))
        .value
}

#[test]
fn walking_thresholds_follow_the_subjects_frf_peaks() {
    let s = walking(12.0, 720.0, 800.0, 1);
    let c = calibrate(&s, TrialTask::Walk, &Config::default()).expect("calibrates");
    // A wearer shaped like the paper's (peaks 720 / 800 N) -> the paper's 640 / 180 N.
    assert!(
        (c.config.walk.front_threshold - 640.0).abs() < 6.0,
        "{}",
        c.config.walk.front_threshold
    );
    assert!(
        (c.config.walk.rear_threshold - 180.0).abs() < 2.0,
        "{}",
        c.config.walk.rear_threshold
    );
    for a in c.config.walk_support.alpha_heel {
        assert!((a - 50.4).abs() < 1.0, "{a}");
    }
    // A lighter subject gets proportionally lower thresholds.
    let light = calibrate(
        &walking(12.0, 540.0, 600.0, 2),
        TrialTask::Walk,
        &Config::default(),
    )
    .expect("calibrates");
    let ratio = light.config.walk.front_threshold / c.config.walk.front_threshold;
    assert!((ratio - 0.75).abs() < 0.01, "{ratio}");
    // The profile round-trips through the one profile format.
    let text = exo_profile::to_toml_string(&c.config);
    let back = exo_profile::from_toml_str(&text, "<calibrated>").expect("valid profile");
    assert_eq!(back, c.config);
    assert!(value(&c, "walk.front_threshold") > 0.0);
}

#[test]
fn stand_up_thresholds_come_from_v_max_and_the_postures() {
    let n = 5000;
    let mut s = empty(n);
    for k in 0..n {
        let t = k as f64 * 0.001;
        // Sitting (10 N on the heel), lean forward at 1 s, peak at 2 s, standing at 3.5 s.
        let rise = ((t - 1.0) / 1.0).clamp(0.0, 1.0);
        let fall = ((t - 2.0) / 1.5).clamp(0.0, 1.0);
        s.frf_heel[1][k] = 10.0 + 427.5 * rise - 127.5 * fall;
        s.frf_heel[0][k] = s.frf_heel[1][k];
        s.angle[2][k] = 1.5 * (1.0 - ((t - 1.5) / 2.0).clamp(0.0, 1.0)) + 0.02;
    }
    let c = calibrate(&s, TrialTask::StandUp, &Config::default()).expect("calibrates");
    assert!((c.config.stand_up.v_max - 437.5).abs() < 0.01);
    assert!((c.config.stand_up.peak_threshold() - 350.0).abs() < 0.01);
    assert!((c.config.stand_up.rear_threshold - (10.0 + 0.14 * 427.5)).abs() < 0.01);
    assert!((c.config.stand_up.hip_threshold - 0.12).abs() < 1e-4);
    // A trial in which the subject never stands is refused.
    let mut flat = empty(n);
    flat.frf_heel[1].iter_mut().for_each(|v| *v = 30.0);
    let e = calibrate(&flat, TrialTask::StandUp, &Config::default()).expect_err("no stand-up");
    assert!(
        e.to_string().contains("does not look like a stand-up"),
        "{e}"
    );
}

#[test]
fn stairs_thresholds_come_from_toe_peaks_and_hip_flexion() {
    let n = 12_000;
    let mut s = empty(n);
    for k in 0..n {
        let t = k as f64 * 0.001;
        for leg in 0..2 {
            let ph = (t / 2.0 + 0.5 * leg as f64).fract() * 2.0;
            s.frf_toe[leg][k] = bump(ph, 1.2, 0.5, 640.0);
            s.angle[2 * leg][k] = bump(ph, 0.5, 0.45, 1.0);
        }
    }
    let c = calibrate(&s, TrialTask::Stairs, &Config::default()).expect("calibrates");
    assert!((c.config.stairs.other_front_threshold - 160.0).abs() < 1.0);
    assert!((c.config.stairs.own_front_threshold - 160.0).abs() < 1.0);
    assert!((c.config.stairs.hip_threshold - 0.9).abs() < 0.01);
}

#[test]
fn trials_without_steps_and_bad_csv_are_errors() {
    let s = empty(5000);
    let e = calibrate(&s, TrialTask::Walk, &Config::default()).expect_err("no steps");
    assert!(e.to_string().contains("contact"), "{e}");
    let e = calibrate(&empty(100), TrialTask::Walk, &Config::default()).expect_err("short");
    assert!(e.to_string().contains("too few"), "{e}");
    // CSV: the documented columns round-trip; a missing one is named.
    let w = walking(5.0, 720.0, 800.0, 3);
    let mut text = format!("t,{}\n", csv_columns().join(","));
    for k in 0..5000 {
        let _ = write!(text, "{:.3}", k as f64 * 0.001);
        for leg in 0..2 {
            let _ = write!(text, ",{:.3},{:.3}", w.frf_heel[leg][k], w.frf_toe[leg][k]);
        }
        for j in 0..4 {
            let _ = write!(text, ",{:.5}", w.angle[j][k]);
        }
        text.push('\n');
    }
    let table = Table::parse(&text, "walk.csv").expect("valid");
    let series = SensorSeries::from_table(&table).expect("columns present");
    let c = calibrate(&series, TrialTask::Walk, &Config::default()).expect("calibrates");
    assert!((c.config.walk.front_threshold - 640.0).abs() < 6.0);
    let broken = text.replacen("frf_toe_left", "frf_toe_lft", 1);
    let table = Table::parse(&broken, "walk.csv").expect("valid");
    let e = SensorSeries::from_table(&table).expect_err("missing column");
    assert!(e.to_string().contains("`frf_toe_left`"), "{e}");
}
