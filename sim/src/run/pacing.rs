//! Real-time pacing of the loop (`--realtime`): each tick starts at its deadline.
//!
//! Linux's default timer slack lets a `sleep` end up to 50 µs late, and a loop that naps in
//! 50 µs steps up to the deadline inherits that as jitter. So the pacer sets this thread's
//! timer slack to 1 ns, sleeps until [`SPIN`] before the deadline, and spins the rest. Two
//! options, each with a fallback, are read from the environment (they need privileges or a
//! machine to spare, so they are never the default):
//!
//! - `EXO_RT_PIN=1`: the loop's thread on the last CPU, the controller process on the first
//!   (where the machine has at least two);
//! - `EXO_RT_FIFO=PRIO`: the loop's thread under `SCHED_FIFO` at PRIO (1–99); without the
//!   privilege (`EPERM`) it stays under the normal scheduler and says so.
//!
//! The logger thread is left to the normal scheduler: its queue holds seconds, and it never
//! drops a record (a full queue makes the loop wait, counted as a blocked send).

use std::time::{Duration, Instant};

/// How long before a deadline the pacer stops sleeping and spins.
pub const SPIN: Duration = Duration::from_micros(150);

/// What the pacer could set up, for the run's report.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Setup {
    /// Notes: what was set, what fell back.
    pub notes: Vec<String>,
    /// The CPU the controller process should be pinned to.
    pub controller_cpu: Option<usize>,
}

/// Prepares the calling thread for pacing.
pub fn prepare() -> Setup {
    let mut setup = Setup::default();
    // SAFETY: prctl(PR_SET_TIMERSLACK) changes only this thread's timer slack; no memory is
    // passed.
    if unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, 1 as libc::c_ulong, 0, 0, 0) } == 0 {
        setup.notes.push("timer slack 1 ns".into());
    }
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    if std::env::var("EXO_RT_PIN").is_ok_and(|v| v == "1") {
        if cpus >= 2 {
            // SAFETY: a zeroed cpu_set_t is a valid empty set; CPU_SET writes inside it;
            // sched_setaffinity(0, …) acts on this thread and reads the set we own.
            let ok = unsafe {
                let mut set: libc::cpu_set_t = std::mem::zeroed();
                libc::CPU_SET(cpus - 1, &mut set);
                libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) == 0
            };
            if ok {
                setup.notes.push(format!("loop pinned to CPU {}", cpus - 1));
                setup.controller_cpu = Some(0);
            } else {
                setup.notes.push(format!(
                    "pinning refused ({}): not pinned",
                    std::io::Error::last_os_error()
                ));
            }
        } else {
            setup.notes.push("one CPU: not pinned".into());
        }
    }
    if let Some(prio) = std::env::var("EXO_RT_FIFO")
        .ok()
        .and_then(|v| v.parse::<i32>().ok())
    {
        let prio = prio.clamp(1, 99);
        let param = libc::sched_param {
            sched_priority: prio,
        };
        // SAFETY: sched_setscheduler(0, …) acts on this thread and only reads `param`.
        if unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) } == 0 {
            setup.notes.push(format!("SCHED_FIFO priority {prio}"));
        } else {
            setup.notes.push(format!(
                "SCHED_FIFO refused ({}): normal scheduler",
                std::io::Error::last_os_error()
            ));
        }
    }
    setup
}

/// Pins another process (the controller) to `cpu`; a refusal is returned as a note.
pub fn pin_process(pid: u32, cpu: usize) -> String {
    let Ok(pid) = libc::pid_t::try_from(pid) else {
        return "controller not pinned (pid)".into();
    };
    // SAFETY: as in `prepare`, on a set we own; the pid is our own child's.
    let ok = unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(cpu, &mut set);
        libc::sched_setaffinity(pid, std::mem::size_of::<libc::cpu_set_t>(), &set) == 0
    };
    if ok {
        format!("controller pinned to CPU {cpu}")
    } else {
        format!(
            "controller not pinned ({})",
            std::io::Error::last_os_error()
        )
    }
}

/// Waits until `deadline`: sleeps to [`SPIN`] before it, then spins.
pub fn wait_until(deadline: Instant) {
    loop {
        let now = Instant::now();
        if now >= deadline {
            return;
        }
        let left = deadline - now;
        if left > SPIN {
            std::thread::sleep(left - SPIN);
        } else {
            std::hint::spin_loop();
        }
    }
}
