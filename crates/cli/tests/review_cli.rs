//! `exo review` end to end: the binary on synthetic logs, text and JSON, one file and two, and
//! the exit codes for truncated and unreadable files.

use std::path::PathBuf;
use std::process::{Command, Output};

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("exo-cli-review-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn exo(args: &[&std::ffi::OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_exo"))
        .arg("review")
        .args(args)
        .output()
        .unwrap()
}

fn log(name: &str, ticks: u64, assist: bool) -> PathBuf {
    let p = tmp(name);
    exo_log::synthetic::write(&p, ticks, assist).unwrap();
    p
}

#[test]
fn review_json_of_one_file() {
    let p = log("one.mcap", 3000, false);
    let out = exo(&["--json".as_ref(), p.as_os_str()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["ticks"], 3000);
    assert!(v["file"].as_str().unwrap().ends_with("one.mcap"));
    assert_eq!(v["lockstep_misses"], 1);
    assert_eq!(v["faults"]["torque_limited"]["ticks"], 30);
    assert_eq!(v["phase_transitions"][0]["tick"], 400);
    assert!((v["effort_nm"]["left_hip"].as_f64().unwrap() - 2.4).abs() < 1e-9);
    assert!(v["rms_angular_velocity"]["right_hip"].is_f64());
    assert!(v["swing_frequency_hz"].is_object());
}

#[test]
fn review_text_of_one_file() {
    let p = log("text.mcap", 2000, true);
    let out = exo(&[p.as_os_str()]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("synthetic, assist on") && text.contains("2000 ticks"),
        "{text}"
    );
    assert!(text.contains("effort J_tm"), "{text}");
}

#[test]
fn review_compares_two_files() {
    let a = log("on.mcap", 3000, true);
    let b = log("off.mcap", 3000, false);
    let out = exo(&["--json".as_ref(), a.as_os_str(), b.as_os_str()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["a"]["assist"], true);
    assert_eq!(v["b"]["assist"], false);
    let d = &v["differences"]["effort_nm"]["left_hip"];
    assert!((d["percent"].as_f64().unwrap() - 100.0).abs() < 1e-6, "{d}");
    let out = exo(&[a.as_os_str(), b.as_os_str()]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("A = ") && text.contains("B-A") && text.contains("+100.0%"),
        "{text}"
    );
}

#[test]
fn truncated_file_warns_and_is_reviewed_strict_exits_5() {
    let p = log("cut.mcap", 6000, false);
    let bytes = std::fs::read(&p).unwrap();
    std::fs::write(&p, &bytes[..bytes.len() * 3 / 4]).unwrap();
    let out = exo(&["--json".as_ref(), p.as_os_str()]);
    assert_eq!(out.status.code(), Some(0));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("warning") && err.contains("incomplete"),
        "{err}"
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["ticks"].as_u64().unwrap() > 0);
    assert!(v["truncated"].is_string());
    let out = exo(&["--strict".as_ref(), p.as_os_str()]);
    assert_eq!(out.status.code(), Some(5), "docs/exit-codes.md: incomplete");
}

#[test]
fn garbage_file_is_a_clear_error() {
    let p = tmp("garbage.mcap");
    std::fs::write(&p, b"definitely not an mcap file").unwrap();
    let out = exo(&[p.as_os_str()]);
    assert_eq!(out.status.code(), Some(3), "docs/exit-codes.md: bad input");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("garbage.mcap") && err.contains("not an MCAP file"),
        "{err}"
    );
    let out = exo(&[tmp("does-not-exist.mcap").as_os_str()]);
    assert_eq!(out.status.code(), Some(3));
}

#[test]
fn issue_11_a_log_with_no_readable_message_exits_3() {
    // A finalised log with its metadata and no message (before: reviewed, exit 0).
    let p = tmp("empty-run.mcap");
    let w = exo_log::LogWriter::create(&p, &exo_log::RunMetadata::default()).unwrap();
    w.finish().unwrap();
    let out = exo(&[p.as_os_str()]);
    assert_eq!(out.status.code(), Some(3));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no readable message"), "{err}");
}

#[test]
fn issue_11_comparing_logs_of_different_scenarios_warns() {
    let a = log("scenario-a.mcap", 2000, true);
    let b = tmp("scenario-b.mcap");
    let meta = exo_log::RunMetadata {
        scenario: "walk".into(),
        ..exo_log::RunMetadata::default()
    };
    let w = exo_log::LogWriter::create(&b, &meta).unwrap();
    for k in 0..2000 {
        let (s, t, d, tr) = exo_log::synthetic::frames(k, false);
        w.sensor(&s);
        w.torque(&t);
        w.diagnostics(&d);
        w.truth(&tr);
    }
    w.finish().unwrap();
    let out = exo(&["--json".as_ref(), a.as_os_str(), b.as_os_str()]);
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("different scenarios"), "{err}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["warnings"][0].as_str().unwrap().contains("walk"), "{v}");
    // The same scenario: no warning.
    let out = exo(&[a.as_os_str(), a.as_os_str()]);
    assert!(!String::from_utf8_lossy(&out.stderr).contains("different scenarios"));
}
