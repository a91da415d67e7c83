//! Peak memory of the streamed review (`exo_log::review::review_file`, what `exo review`
//! runs) over a long log: issue 13 asks for under 200 MB for a one-hour log. The log is the
//! deterministic synthetic run (`exo_log::synthetic`, all four frame channels at 1 kHz);
//! the review runs in a child process so its peak resident set (`VmHWM`) is the review's
//! alone. Not a criterion bench: one measurement, printed.
//!
//! Run: `cargo bench -p exo-bench --bench review_memory` (an hour, ≈ 750 MB in a temporary
//! directory); `EXO_REVIEW_MEMORY_SECONDS=600` for a shorter log, to see that the peak does not
//! grow with the length.

use std::path::Path;
use std::time::Instant;

const CHILD: &str = "EXO_REVIEW_MEMORY_CHILD";

fn vm_hwm_kb() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

fn main() {
    if let Ok(path) = std::env::var(CHILD) {
        let t0 = Instant::now();
        let r = exo_log::review::review_file(Path::new(&path)).expect("review");
        println!(
            "{} ticks reviewed in {:.1} s, {} phase transitions; peak resident {} kB",
            r.ticks,
            t0.elapsed().as_secs_f64(),
            r.phase_transitions.len(),
            vm_hwm_kb().map_or("?".into(), |k| k.to_string())
        );
        return;
    }
    let seconds: u64 = std::env::var("EXO_REVIEW_MEMORY_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3600);
    let path = std::env::temp_dir().join(format!(
        "exo-bench-review-memory-{}-{seconds}s.mcap",
        std::process::id()
    ));
    let t0 = Instant::now();
    let stats = exo_log::synthetic::write(&path, seconds * 1000, false).expect("write");
    eprintln!(
        "synthetic log: {seconds} s, {:.0} MB, written in {:.1} s",
        stats.bytes as f64 / 1e6,
        t0.elapsed().as_secs_f64()
    );
    let out = std::process::Command::new(std::env::current_exe().expect("own path"))
        .env(CHILD, &path)
        .output()
        .expect("child");
    let _ = std::fs::remove_file(&path);
    print!("{}", String::from_utf8_lossy(&out.stdout));
    eprint!("{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "the review failed");
}
