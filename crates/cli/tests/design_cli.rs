//! `exo design …` end to end: each subcommand on good input (JSON parsed and checked) and on
//! bad input (non-zero exit, a message that names the problem).

use exo_frames::{Joint, SensorFrame, TorqueFrame};
use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn exo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_exo"))
        .args(args)
        .output()
        .expect("exo runs")
}

fn ok_json(args: &[&str]) -> serde_json::Value {
    let out = exo(args);
    assert!(
        out.status.success(),
        "{args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "{args:?}: not JSON ({e}): {}",
            String::from_utf8_lossy(&out.stdout)
        )
    })
}

fn fails_with(args: &[&str], needle: &str) {
    let out = exo(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} should fail");
    assert!(
        err.contains(needle),
        "{args:?}: stderr lacks `{needle}`: {err}"
    );
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("exo-design-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir.join(name)
}

fn models() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../docs/control/models")
}

/// Lee & Sankai 2005 eq (1) with Table 1 values under a position excitation at 0.33, 0.67, 1.33 Hz.
fn trial(seconds: f64) -> (Vec<f64>, Vec<f64>) {
    trial_at(seconds, 0.0)
}

/// The trial with the torque taken `torque_delay` s after each angle sample (an MCAP torque
/// frame is held over its tick, so its value belongs to the middle of the tick).
fn trial_at(seconds: f64, torque_delay: f64) -> (Vec<f64>, Vec<f64>) {
    let n = (seconds * 1000.0) as usize;
    let (mut ang, mut tor) = (Vec::new(), Vec::new());
    for k in 0..n {
        let t0 = k as f64 * 0.001;
        let angle_at = |t: f64| {
            [(0.33, 0.35, 0.0), (0.67, 0.25, 1.0), (1.33, 0.12, 2.0)]
                .iter()
                .map(|(f, amp, ph)| amp * (2.0 * PI * f * t + ph).sin())
                .sum::<f64>()
        };
        ang.push(angle_at(t0));
        let t = t0 + torque_delay;
        let (mut th, mut w, mut a) = (0.0, 0.0, 0.0);
        for (f, amp, ph) in [(0.33, 0.35, 0.0), (0.67, 0.25, 1.0), (1.33, 0.12, 2.0)] {
            let om = 2.0 * PI * f;
            th += amp * (om * t + ph).sin();
            w += amp * om * (om * t + ph).cos();
            a -= amp * om * om * (om * t + ph).sin();
        }
        tor.push(0.17 * a + 3.13 * w + 3.31 * th.sin() + 0.57 * w.signum());
    }
    (ang, tor)
}

fn write_csv(path: &Path, ang: &[f64], tor: &[f64]) {
    let mut s = String::from("t,angle,torque\n");
    for k in 0..ang.len() {
        let _ = writeln!(s, "{:.3},{:.9},{:.9}", k as f64 * 0.001, ang[k], tor[k]);
    }
    std::fs::write(path, s).expect("write csv");
}

fn drop_line(text: &str, prefix: &str) -> String {
    text.lines()
        .filter(|l| !l.starts_with(prefix))
        .map(|l| format!("{l}\n"))
        .collect()
}

fn check_table1(v: &serde_json::Value, tol: f64) {
    for (key, want) in [
        ("inertia", 0.17),
        ("viscous", 3.13),
        ("gravity", 3.31),
        ("coulomb", 0.57),
    ] {
        let got = v[key].as_f64().unwrap_or(f64::NAN);
        assert!((got - want).abs() / want < tol, "{key}: {got} vs {want}");
    }
    assert!(v["residual_rms"].as_f64().is_some());
}

#[test]
fn identify_recovers_table_1_from_csv_and_rejects_bad_csv() {
    let (ang, tor) = trial(20.0);
    let good = tmp("good.csv");
    write_csv(&good, &ang, &tor);
    let v = ok_json(&["design", "identify", good.to_str().unwrap(), "--json"]);
    check_table1(&v, 0.02);
    let table = exo(&["design", "identify", good.to_str().unwrap()]);
    assert!(table.status.success());
    assert!(String::from_utf8_lossy(&table.stdout).contains("Coulomb friction"));

    let text = std::fs::read_to_string(&good).expect("read");
    let cases: [(&str, String, &str); 5] = [
        (
            "missing.csv",
            text.replacen("torque", "tau", 1),
            "missing column `torque`",
        ),
        (
            "nan.csv",
            text.replacen("\n0.500,", "\n0.500,NaN,", 1)
                .replacen("NaN,0.", "NaN,", 1),
            "line",
        ),
        (
            "short.csv",
            text.lines().take(200).collect::<Vec<_>>().join("\n"),
            "too few rows",
        ),
        (
            "gap.csv",
            drop_line(&text, "1.000,"),
            "non-uniform time step",
        ),
        ("empty.csv", String::new(), "empty"),
    ];
    for (name, body, needle) in cases {
        let p = tmp(name);
        std::fs::write(&p, body).expect("write");
        fails_with(&["design", "identify", p.to_str().unwrap()], needle);
    }
    fails_with(&["design", "identify", "/no/such/file.csv"], "cannot read");
}

#[test]
fn identify_reads_an_mcap_log_of_the_selected_joint() {
    let (ang, tor) = trial_at(20.0, 0.0005);
    let path = tmp("ident.mcap");
    let w = exo_log::LogWriter::create(&path, &exo_log::RunMetadata::default()).expect("create");
    let j = Joint::RightKnee as usize;
    for k in 0..ang.len() {
        let mut s = SensorFrame {
            seq: k as u64,
            tick: k as u64,
            ..SensorFrame::default()
        };
        s.angle[j] = ang[k] as f32;
        let mut t = TorqueFrame {
            seq: k as u64,
            tick: k as u64,
            ..TorqueFrame::default()
        };
        t.torque[j] = tor[k] as f32;
        w.sensor(&s);
        w.torque(&t);
    }
    w.finish().expect("finish");
    let v = ok_json(&[
        "design",
        "identify",
        path.to_str().unwrap(),
        "--joint",
        "right_knee",
        "--json",
    ]);
    check_table1(&v, 0.005);
    // The left knee never moved: a clear error, not a number.
    fails_with(
        &[
            "design",
            "identify",
            path.to_str().unwrap(),
            "--joint",
            "left_knee",
        ],
        "excite",
    );
    fails_with(
        &[
            "design",
            "identify",
            path.to_str().unwrap(),
            "--joint",
            "knee",
        ],
        "unknown joint",
    );
}

#[test]
fn lq_and_kalman_reproduce_the_model_files_and_reject_bad_models() {
    let lq = models().join("lq_knee.toml");
    let v = ok_json(&["design", "lq", lq.to_str().unwrap(), "--json"]);
    let k = &v["k"][0];
    assert_eq!(v["k"].as_array().map(Vec::len), Some(1));
    // The default gains of exo-control are this design (crates/design/tests/consistency.rs
    // checks every number; here the command-line path).
    let defaults = exo_control::compensation::CompensationConfig::default().right_knee;
    for i in 0..3 {
        let want = f64::from(defaults.admittance.lq_gain[i]);
        assert!(
            (k[i].as_f64().unwrap() - want).abs() < 1e-6 * want.abs(),
            "{k}"
        );
    }
    assert!(v["residual"].as_f64().unwrap() < 1e-6);
    assert_eq!(v["p"].as_array().map(Vec::len), Some(3));

    let kf = models().join("kalman_knee.toml");
    let v = ok_json(&["design", "kalman", kf.to_str().unwrap(), "--json"]);
    let want = f64::from(defaults.observer.gain_angle[0]);
    assert!(
        (v["l"][0][0].as_f64().unwrap() - want).abs() < 1e-6 * want,
        "{}",
        v["l"]
    );
    assert!(v["p"].is_array() && v["residual"].is_number());

    for (name, body, needle) in [
        (
            "dims.toml",
            "a = [[1.0, 0.0], [0.0, 1.0]]\nb = [[1.0]]\nq = [[1.0, 0.0], [0.0, 1.0]]\nr = [[1.0]]",
            "dimension",
        ),
        (
            "unstab.toml",
            "a = [[1.5, 0.0], [0.0, 0.5]]\nb = [[0.0], [1.0]]\nq = [[1.0, 0.0], [0.0, 1.0]]\nr = [[1.0]]",
            "not stabilisable",
        ),
        (
            "asym.toml",
            "a = [[0.5, 0.0], [0.0, 0.5]]\nb = [[1.0], [1.0]]\nq = [[1.0, 2.0], [0.0, 1.0]]\nr = [[1.0]]",
            "not symmetric",
        ),
        ("syntax.toml", "a = [[1.0]", "syntax.toml"),
    ] {
        let p = tmp(name);
        std::fs::write(&p, body).expect("write");
        fails_with(&["design", "lq", p.to_str().unwrap()], needle);
    }
    let p = tmp("undetect.toml");
    std::fs::write(
        &p,
        "a = [[1.5, 0.0], [0.0, 0.5]]\nc = [[0.0, 1.0]]\nq = [[1.0, 0.0], [0.0, 1.0]]\nr = [[1.0]]",
    )
    .expect("write");
    fails_with(&["design", "kalman", p.to_str().unwrap()], "not detectable");
}

#[test]
fn filter_prints_sections_and_rejects_bad_specifications() {
    let v = ok_json(&[
        "design", "filter", "--order", "4", "--cutoff", "4", "--rate", "1000", "--json",
    ]);
    let sos = v["sos"].as_array().expect("sos");
    assert_eq!(sos.len(), 2);
    assert!(sos.iter().all(|s| s[3].as_f64() == Some(1.0)));
    let v = ok_json(&[
        "design", "filter", "--order", "3", "--cutoff", "10", "--rate", "1000", "--json",
    ]);
    assert_eq!(v["sos"][0][2].as_f64(), Some(0.0));
    fails_with(
        &[
            "design", "filter", "--order", "4", "--cutoff", "500", "--rate", "1000",
        ],
        "Nyquist",
    );
    fails_with(
        &[
            "design", "filter", "--order", "0", "--cutoff", "4", "--rate", "1000",
        ],
        "order",
    );
    fails_with(
        &[
            "design", "filter", "--order", "2", "--cutoff", "-4", "--rate", "1000",
        ],
        "cutoff",
    );
}

#[test]
fn stability_reports_the_aguirre_ollinger_2010_figures() {
    let v = ok_json(&["design", "stability", "--json"]);
    assert!((v["min_virtual_inertia"].as_f64().unwrap() - 0.005_781_8).abs() < 1e-6);
    assert!((v["ic_lower_bound"].as_f64().unwrap() + 0.4509).abs() < 1e-9);
    assert!((v["admittance_gain_db_1hz"].as_f64().unwrap() - 10.0).abs() < 1.0);
    assert!(v.get("alpha_threshold").is_some());
    let v = ok_json(&[
        "design",
        "stability",
        "--drive",
        "rigid",
        "--virtual-inertia",
        "0.1",
        "--json",
    ]);
    let alpha = v["alpha_threshold"]
        .as_f64()
        .expect("a threshold for a stable baseline");
    assert!(alpha < 1.0 + 0.185 / 0.26);
    let out = exo(&["design", "stability"]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("eq (13)"));
    fails_with(&["design", "stability", "--i-h=-1"], "i_h");
    fails_with(
        &["design", "stability", "--virtual-inertia", "0"],
        "virtual inertia",
    );
}

/// Issue 8 (H-COMP-1): `exo design stability` reports the bound the controller enforces, for
/// the configured torque-sensor location (default: the controller's, the cuff), and a profile
/// with an I_c beyond it is refused with the same number.
#[test]
fn stability_reports_the_bound_the_controller_enforces() {
    let v = ok_json(&["design", "stability", "--json"]);
    let b = &v["controller_bound"];
    assert_eq!(b["location"], "cuff");
    let bound = b["bound"].as_f64().unwrap();
    let config = exo_control::Config::default();
    let expected = exo_control::compensation::inertia::inertia_gain_bound(
        config.device.torque_sensor,
        config.compensation.left_knee.inertia.min_wearer_damping,
    );
    assert!((bound - f64::from(expected)).abs() < 1e-6, "{b}");
    assert!(b["analysis_threshold"].as_f64().unwrap() <= b["table_threshold"].as_f64().unwrap());
    let v = ok_json(&[
        "design",
        "stability",
        "--torque-sensor",
        "drive-side",
        "--min-wearer-damping",
        "2",
        "--json",
    ]);
    let drive = v["controller_bound"]["bound"].as_f64().unwrap();
    assert!(drive < -0.25 && drive > -0.3, "{drive}");
    let mut c = exo_control::Config::default();
    c.compensation.right_knee.inertia.gain = (bound - 0.01) as f32;
    let e = c.validate().expect_err("beyond the bound");
    assert_eq!(e.field.to_string(), "compensation.right_knee.inertia.gain");
    match e.allowed {
        exo_control::config::Allowed::Range {
            min: exo_control::config::Bound::Inclusive(min),
            ..
        } => assert!((f64::from(min) - bound).abs() < 1e-6, "{e} vs {bound}"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn calibrate_writes_a_loadable_profile_and_refuses_assisted_logs() {
    let mut s = String::from(
        "t,frf_heel_left,frf_toe_left,frf_heel_right,frf_toe_right,angle_left_hip,angle_left_knee,angle_right_hip,angle_right_knee\n",
    );
    let bump = |t: f64, c: f64, w: f64, p: f64| {
        if (t - c).abs() < w {
            p * 0.5 * (1.0 + (PI * (t - c) / w).cos())
        } else {
            0.0
        }
    };
    for k in 0..10_000 {
        let t = k as f64 * 0.001;
        let _ = write!(s, "{t:.3}");
        for leg in 0..2 {
            let ph = (t / 1.1 + 0.5 * leg as f64).fract() * 1.1;
            let _ = write!(
                s,
                ",{:.3},{:.3}",
                bump(ph, 0.15, 0.15, 720.0),
                bump(ph, 0.45, 0.2, 800.0)
            );
        }
        s.push_str(",0.1,0.2,0.1,0.2\n");
    }
    let csv = tmp("walk.csv");
    std::fs::write(&csv, s).expect("write");
    let out = tmp("subject.toml");
    let v = ok_json(&[
        "design",
        "calibrate",
        csv.to_str().unwrap(),
        "--task",
        "walk",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert!(v["findings"].as_array().is_some_and(|f| !f.is_empty()));
    let profile = exo_profile::load(&out).expect("the written profile loads");
    assert!((profile.walk.front_threshold - 640.0).abs() < 1.0);
    fails_with(&["design", "calibrate", csv.to_str().unwrap()], "--task");

    let log = tmp("assisted.mcap");
    exo_log::synthetic::write(&log, 3000, true).expect("synthetic log");
    fails_with(
        &[
            "design",
            "calibrate",
            log.to_str().unwrap(),
            "--task",
            "walk",
        ],
        "assist = true",
    );
}

#[test]
fn calibrate_reads_an_unassisted_mcap_log_and_takes_the_task_from_it() {
    let bump = |t: f64, c: f64, w: f64, p: f64| {
        if (t - c).abs() < w {
            p * 0.5 * (1.0 + (PI * (t - c) / w).cos())
        } else {
            0.0
        }
    };
    let path = tmp("walk.mcap");
    let meta = exo_log::RunMetadata {
        scenario: "walk".into(),
        assist: false,
        ..exo_log::RunMetadata::default()
    };
    let w = exo_log::LogWriter::create(&path, &meta).expect("create");
    for k in 0..10_000u64 {
        let t = k as f64 * 0.001;
        let mut s = SensorFrame {
            seq: k,
            tick: k,
            task: exo_frames::Task::Walk as u8,
            ..SensorFrame::default()
        };
        for leg in 0..2 {
            let ph = (t / 1.1 + 0.5 * leg as f64).fract() * 1.1;
            s.frf_heel[leg] = bump(ph, 0.15, 0.15, 720.0) as f32;
            s.frf_toe[leg] = bump(ph, 0.45, 0.2, 800.0) as f32;
        }
        w.sensor(&s);
    }
    w.finish().expect("finish");
    let out = tmp("from_log.toml");
    let v = ok_json(&[
        "design",
        "calibrate",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(v["task"].as_str(), Some("Walk"));
    let profile = exo_profile::load(&out).expect("loads");
    assert!((profile.walk.rear_threshold - 180.0).abs() < 1.0);
    assert!((profile.walk.front_threshold - 640.0).abs() < 1.0);
}
