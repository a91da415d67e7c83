//! `exo sim --realtime` with the simulator's process stopped (`SIGSTOP`) for 60 ms in the middle
//! of a 2 s walk: the ticks that start late are deadline misses, each charged to a cause (a
//! stopped process neither runs nor waits on a run queue), each logged as an event, and the
//! lockstep misses they cause are told apart from the controller's.

use std::process::{Command, Stdio};
use std::time::Duration;

const EXO: &str = env!("CARGO_BIN_EXE_exo");

/// The number after `key` in `text`.
fn number_after(text: &str, key: &str) -> Option<u64> {
    let rest = &text[text.find(key)? + key.len()..];
    rest.trim_start()
        .split(|c: char| !c.is_ascii_digit())
        .next()?
        .parse()
        .ok()
}

#[test]
fn a_stopped_loop_gives_deadline_misses_that_are_counted_explained_and_logged() {
    let dir = std::env::temp_dir().join(format!("exo-realtime-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("test dir");
    let log = dir.join("stopped.mcap");
    let child = Command::new(EXO)
        .args(["sim", "walk", "--realtime", "--duration", "2", "--out"])
        .arg(&log)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("exo runs");
    let pid = child.id().to_string();
    // Start-up (the controller process, the services) takes well under a second; the walk's
    // 2 s of real time run after it.
    std::thread::sleep(Duration::from_millis(1200));
    let signal = |s: &str| {
        let ok = Command::new("kill")
            .args([s, pid.as_str()])
            .status()
            .is_ok_and(|st| st.success());
        assert!(ok, "kill {s} {pid}");
    };
    signal("-STOP");
    std::thread::sleep(Duration::from_millis(60));
    signal("-CONT");
    let out = child.wait_with_output().expect("exo ends");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stdout}{stderr}");

    let misses = number_after(&stdout, "deadline misses").expect("deadline misses reported");
    assert!(misses >= 1, "a 60 ms stop must make ticks late: {stdout}");
    let neither = number_after(&stdout, "the guest's run queue,").expect("misses by cause");
    assert!(neither >= 1, "the stop is neither the loop's work nor a queue: {stdout}");
    let late_start = number_after(&stdout, "lockstep misses at ticks that started late")
        .expect("the lockstep split");
    assert!(late_start >= 1, "{stdout}");
    assert!(late_start <= number_after(&stdout, "lockstep misses").unwrap_or(0));

    // Every counted miss is an event of the log, with its lateness and cause.
    let read = exo_log::read(&log).expect("the log reads");
    let logged: Vec<String> = read
        .events
        .iter()
        .map(|e| e.describe())
        .filter(|d| d.starts_with("deadline miss: the tick started "))
        .collect();
    assert_eq!(logged.len() as u64, misses, "{logged:?}");
    assert!(
        logged.iter().any(|d| d.contains("neither the loop nor")),
        "{logged:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
