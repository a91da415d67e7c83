//! `exo sim --realtime` with the simulator's process stopped (`SIGSTOP`) for 60 ms in the middle
//! of a 3 s walk: the ticks that start late are deadline misses, each charged to a cause (a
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

/// Whether process `pid` has a child (the controller process), from `/proc/*/stat`.
fn has_child(pid: u32) -> bool {
    let Ok(dir) = std::fs::read_dir("/proc") else {
        return false;
    };
    dir.flatten().any(|e| {
        std::fs::read_to_string(e.path().join("stat")).is_ok_and(|stat| {
            // `pid (comm) state ppid …`; comm may hold spaces, so read after the last ')'.
            stat.rsplit_once(')')
                .and_then(|(_, rest)| rest.split_whitespace().nth(1)?.parse::<u32>().ok())
                == Some(pid)
        })
    })
}

#[test]
fn a_stopped_loop_gives_deadline_misses_that_are_counted_explained_and_logged() {
    let dir = std::env::temp_dir().join(format!("exo-realtime-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("test dir");
    let log = dir.join("stopped.mcap");
    let child = Command::new(EXO)
        .args(["sim", "walk", "--realtime", "--duration", "3", "--out"])
        .arg(&log)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("exo runs");
    let pid = child.id().to_string();
    // The walk starts once the controller process (a child) has connected, well under a second
    // after it appears; a stop 0.8 s after that falls inside the walk's 3 s of real time (and
    // the jitter asserted below says whether it did).
    let appeared = std::time::Instant::now();
    while !has_child(child.id()) && appeared.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(800));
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
    eprintln!("{stdout}");

    let max_jitter = number_after(&stdout, "µs, max").expect("jitter reported");
    assert!(
        max_jitter >= 50_000,
        "the 60 ms stop must fall inside the walk: {stdout}"
    );
    let misses = number_after(&stdout, "deadline misses").expect("deadline misses reported");
    assert!(misses >= 1, "a 60 ms stop must make ticks late: {stdout}");
    let neither = number_after(&stdout, "the guest's run queue,").expect("misses by cause");
    assert!(
        neither >= 1,
        "the stop is neither the loop's work nor a queue: {stdout}"
    );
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
        logged
            .iter()
            .any(|d| d.contains("the loop's time went to neither")),
        "{logged:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
