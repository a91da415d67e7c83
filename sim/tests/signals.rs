//! The run's signal flag (sim/src/signals.rs), alone in its own test process: raising a
//! termination signal here must not stop the runs of other tests.

use exo_sim::signals::{Interrupted, check, install};

#[test]
fn a_signal_after_iceoryx2_has_installed_its_handlers_is_recorded_not_lost() {
    install();
    // iceoryx2 touching its signal module again (as node and shared-memory creation do) must
    // neither replace our handler nor take the signal back.
    let _ = iceoryx2_bb_posix::signal::SignalHandler::last_signal();
    assert_eq!(check(), Ok(()));
    // SAFETY: raising a signal whose handler is ours (it only stores a number).
    unsafe {
        libc::raise(libc::SIGHUP);
    }
    let _ = iceoryx2_bb_posix::signal::SignalHandler::last_signal();
    assert_eq!(
        check(),
        Err(Interrupted {
            signal: libc::SIGHUP
        })
    );
    assert_eq!(
        Interrupted {
            signal: libc::SIGHUP
        }
        .to_string(),
        "interrupted by SIGHUP (signal 1)"
    );
}
