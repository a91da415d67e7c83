//! The host controller process for the closed-loop tests. With `EXO_TEST_KILL_AFTER_TICKS=N`
//! in its environment it kills itself with SIGKILL once it has answered about N frames (a
//! controller dying mid-run, as `kill -9` would do it), for the dead-peer test.

fn main() -> std::process::ExitCode {
    if let Some(n) = std::env::var("EXO_TEST_KILL_AFTER_TICKS")
        .ok()
        .and_then(|v| v.parse::<u64>().ok())
    {
        std::thread::spawn(move || {
            // About one tick per millisecond of a debug closed loop, never sooner than N ms.
            std::thread::sleep(std::time::Duration::from_millis(n));
            let _ = std::process::Command::new("kill")
                .arg("-9")
                .arg(std::process::id().to_string())
                .status();
        });
    }
    exo_sim::controller_process::main()
}
