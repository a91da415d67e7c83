//! The Python `mcap` package reads our files: `tests/python/check_mcap.py` checks the summary,
//! per-channel counts, schemas and every message of a written log.
//!
//! Skipped (with a message) only where python3 or its `mcap` module is missing, and never when
//! the environment variable `CI` is `true`: CI installs them, so there a missing module fails.

use std::path::PathBuf;
use std::process::Command;

fn script() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/python/check_mcap.py")
}

fn python_with_mcap() -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import mcap.reader"])
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    if !ok {
        assert_ne!(
            std::env::var("CI").as_deref(),
            Ok("true"),
            "CI=true but python3 with the `mcap` module is missing (pip install mcap)"
        );
        eprintln!("SKIPPED: python3 with the `mcap` module is not available");
    }
    ok
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("exo-log-py-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn python_mcap_reads_a_written_log_completely() {
    if !python_with_mcap() {
        return;
    }
    let path = tmp("py.mcap");
    let stats = exo_log::synthetic::write(&path, 2500, true).unwrap();
    let out = Command::new("python3")
        .arg(script())
        .arg(&path)
        .args([
            "--expect",
            "/sensor=2500",
            "--expect",
            "/torque=2500",
            "--expect",
            "/diagnostics=2500",
            "--expect",
            "/truth=2500",
            "--expect",
            &format!("/events={}", stats.messages.events),
        ])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "check_mcap.py failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["ok"], true);
    assert_eq!(v["summary"], true);
    assert_eq!(v["messages"]["/truth"], 2500);
    // With google.protobuf installed (CI: pip install protobuf), every message was also decoded
    // through the descriptor embedded in the file, as Foxglove decodes it.
    let protobuf = Command::new("python3")
        .args(["-c", "import google.protobuf"])
        .status()
        .is_ok_and(|s| s.success());
    if protobuf {
        assert_eq!(v["protobuf_decoded"], stats.messages.total());
    } else {
        eprintln!(
            "note: google.protobuf not installed; schemas checked by the script's own parser"
        );
    }
}

#[test]
fn python_check_fails_on_a_truncated_log() {
    if !python_with_mcap() {
        return;
    }
    let path = tmp("py_cut.mcap");
    exo_log::synthetic::write(&path, 4000, false).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    let out = Command::new("python3")
        .arg(script())
        .arg(&path)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
}
