//! The Python `mcap` package reads our files: `tests/python/check_mcap.py` checks the summary,
//! per-channel counts, schemas and every message of a written log.
//!
//! Python runs in the project's one on-demand environment (`exo-pyenv`, pinned by
//! `python/requirements.txt`), so these tests never skip: a missing oracle is a failure.

use std::path::PathBuf;

fn script() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/python/check_mcap.py")
}

fn python() -> std::process::Command {
    exo_pyenv::get().unwrap_or_else(|e| panic!("{e}")).command()
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("exo-log-py-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn python_mcap_reads_a_written_log_completely() {
    let path = tmp("py.mcap");
    let stats = exo_log::synthetic::write(&path, 2500, true).unwrap();
    let out = python()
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
    // Every message was also decoded with google.protobuf through the descriptor embedded in
    // the file, as Foxglove decodes it.
    assert_eq!(v["protobuf_decoded"], stats.messages.total());
}

#[test]
fn python_check_fails_on_a_truncated_log() {
    let path = tmp("py_cut.mcap");
    exo_log::synthetic::write(&path, 4000, false).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    let out = python().arg(script()).arg(&path).output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
}
