//! Termination signals of a run (SIGINT, SIGTERM, SIGHUP): a flag, never a sudden death.
//!
//! A run must end the same way whenever the signal comes, even in its first milliseconds: stop
//! the loop, stop the controller process, finalise the log, exit non-zero (128 + the signal).
//! So the handler only records the signal ([`install`], first thing in `exo`'s `main`), and
//! the run checks [`check`] at every stage before its loop and at every tick.
//!
//! iceoryx2 installs its own handlers for these signals the first time it touches its signal
//! module (creating a node or shared memory), and resets its record of the last signal around
//! some calls: a Ctrl-C in the first 20–30 ms of a run was lost that way, and SIGTERM before it
//! killed `exo` with no log. [`install`] therefore lets iceoryx2 install its handlers first and
//! then replaces them, with the signals blocked in between, so ours are the ones in force for
//! the whole process and none is lost in the hand-over.
//!
//! The controller process is supervised by [`supervise`]: its own process group (a Ctrl-C in
//! the terminal reaches only `exo`, which stops it by command after the log's last tick), and
//! SIGKILL from the kernel if `exo` itself dies without stopping it (no orphan).

use std::sync::Once;
use std::sync::atomic::{AtomicI32, Ordering};

/// The first termination signal received, 0 for none.
static RECEIVED: AtomicI32 = AtomicI32::new(0);

/// The signals that stop a run.
const SIGNALS: [libc::c_int; 3] = [libc::SIGINT, libc::SIGTERM, libc::SIGHUP];

extern "C" fn record(signal: libc::c_int) {
    // Async-signal-safe: one atomic store.
    let _ = RECEIVED.compare_exchange(0, signal, Ordering::SeqCst, Ordering::SeqCst);
}

/// Installs the recording handlers (idempotent; see the module docs).
pub fn install() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The signals are blocked while handlers change hands: one that arrives between
        // iceoryx2's installation and ours stays pending and reaches ours on unblocking
        // (otherwise iceoryx2's handler would record it where no run looks, and it was lost).
        // SAFETY: a zeroed sigset_t is a valid argument for sigemptyset, which initialises it;
        // pthread_sigmask only changes this (the only) thread's mask.
        let blocked = unsafe {
            let mut set: libc::sigset_t = std::mem::zeroed();
            libc::sigemptyset(&mut set);
            for signal in SIGNALS {
                libc::sigaddset(&mut set, signal);
            }
            libc::pthread_sigmask(libc::SIG_BLOCK, &set, std::ptr::null_mut());
            set
        };
        // iceoryx2's handlers go in first (on its first use), so that ours replace them.
        let _ = iceoryx2_bb_posix::signal::SignalHandler::last_signal();
        for signal in SIGNALS {
            // SAFETY: a zeroed sigaction is a valid "no flags, empty mask" value; the handler
            // only performs an atomic store, which is async-signal-safe; SA_RESTART keeps
            // file I/O of the log writer from failing with EINTR.
            unsafe {
                let mut action: libc::sigaction = std::mem::zeroed();
                action.sa_sigaction = record as *const () as libc::sighandler_t;
                action.sa_flags = libc::SA_RESTART;
                libc::sigemptyset(&mut action.sa_mask);
                libc::sigaction(signal, &action, std::ptr::null_mut());
            }
        }
        // SAFETY: unblocks exactly the set blocked above; a pending signal is delivered now,
        // to `record`.
        unsafe {
            libc::pthread_sigmask(libc::SIG_UNBLOCK, &blocked, std::ptr::null_mut());
        }
    });
}

/// The termination signal received so far, if any.
pub fn received() -> Option<i32> {
    match RECEIVED.load(Ordering::SeqCst) {
        0 => None,
        s => Some(s),
    }
}

/// A run stopped by a termination signal.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("interrupted by {} (signal {signal})", signal_name(*signal))]
pub struct Interrupted {
    /// The signal number.
    pub signal: i32,
}

/// `Err` once a termination signal has been received.
pub fn check() -> Result<(), Interrupted> {
    match received() {
        None => Ok(()),
        Some(signal) => Err(Interrupted { signal }),
    }
}

fn signal_name(signal: i32) -> &'static str {
    match signal {
        libc::SIGINT => "SIGINT",
        libc::SIGTERM => "SIGTERM",
        libc::SIGHUP => "SIGHUP",
        _ => "a signal",
    }
}

/// Makes the controller process a supervised child (see the module docs).
pub fn supervise(cmd: &mut std::process::Command) {
    use std::os::unix::process::CommandExt;
    cmd.process_group(0);
    // SAFETY: the closure runs in the forked child before exec and calls only
    // async-signal-safe functions (getpid-family, prctl, _exit); it allocates nothing.
    let parent = unsafe { libc::getpid() };
    unsafe {
        cmd.pre_exec(move || {
            #[cfg(target_os = "linux")]
            {
                libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL as libc::c_ulong);
                // The parent may have died between fork and prctl.
                if libc::getppid() != parent {
                    libc::_exit(1);
                }
            }
            let _ = parent;
            Ok(())
        });
    }
}
