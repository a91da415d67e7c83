//! Transport faults: a controller process killed mid-run.

use exo_log::Event;
use exo_sim::run::{ControllerCommand, Options, RunFailed};
use std::path::PathBuf;
use std::time::{Duration, Instant};

const CONTROLLER: &str = env!("CARGO_BIN_EXE_exo-tests-controller");

#[test]
fn a_controller_killed_mid_run_ends_the_run_with_an_error_and_a_readable_log() {
    let path = exo_tests::log_path("killed");
    // `env` execs the controller in the same process, which SIGKILLs itself after 800 ms.
    let opts = Options {
        scenario: exo_tests::scenario("walk"),
        assist: true,
        duration: 60.0,
        out: path.clone(),
        config: exo_control::Config::default(),
        seed: 0,
        realtime: false,
        controller: ControllerCommand {
            program: PathBuf::from("env"),
            args: vec!["EXO_TEST_KILL_AFTER_TICKS=800".into(), CONTROLLER.into()],
        },
        // Long: the kill must be seen from the exit status, not by a timeout.
        peer_timeout: Duration::from_secs(5),
        noise: true,
        events: Vec::new(),
        overrides: Vec::new(),
    };
    let start = Instant::now();
    let err = exo_sim::run::run(&opts, |_, _| {}).expect_err("a dead controller is an error");
    let elapsed = start.elapsed();
    let failed = err.downcast_ref::<RunFailed>().expect("a RunFailed");
    // Detected from the exit status (SIGKILL), not by waiting for a timeout.
    assert!(
        failed.message.contains("controller process exited"),
        "{}",
        failed.message
    );
    assert!(failed.summary.ticks > 0 && failed.summary.ticks < 60_000);
    eprintln!(
        "run ended {elapsed:?} after start, {} ticks",
        failed.summary.ticks
    );

    let log = exo_log::read(&path).expect("the log reads back");
    assert!(log.truncated.is_none(), "{:?}", log.truncated);
    assert_eq!(log.sensors.len() as u64, failed.summary.ticks);
    assert!(
        log.events
            .iter()
            .any(|e| matches!(e, Event::LockstepMiss { got_seq: None, .. }))
    );
    assert_eq!(exo_tests::python_check(&path), None);
}

#[test]
fn two_runs_at_once_do_not_interfere_and_a_crashed_runs_leftovers_do_not_block() {
    // Runs after (or beside) the killed one above: each run has its own service names, and node
    // creation cleans up the dead controller's node.
    let a = std::thread::spawn(|| {
        exo_tests::run(CONTROLLER, "concurrent-a", "sit-to-stand", true, 1.0, 5)
    });
    let b = exo_tests::run(CONTROLLER, "concurrent-b", "sit-to-stand", true, 1.0, 5);
    let a = a.join().expect("thread");
    a.result.as_ref().expect("run a");
    b.result.as_ref().expect("run b");
    assert_eq!(a.log.sensors.len(), 1000);
    // Same seed, same log, even side by side.
    assert_eq!(a.log.torques, b.log.torques);
    assert_eq!(a.log.truths, b.log.truths);
}
