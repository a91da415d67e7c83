//! Where the time went when a real-time tick started late (`--realtime`), from what Linux
//! accounts: a thread's CPU time and its wait on the run queue (`/proc/…/schedstat`, nanoseconds),
//! and the CPU time the hypervisor took from the virtual machine (`steal` in `/proc/stat`).
//!
//! A tick that starts more than a period late (a deadline miss) is late by what the ticks
//! before it left over plus a new delay, the part of its lateness above the previous tick's.
//! The loop does not skip ticks, so after a stall of a few milliseconds the next ticks start
//! late too while it catches up, each less late than the one before: those misses are
//! **inherited** and take the cause of the miss that began the stall. A new delay was taken,
//! in the interval since the previous tick's start, by one of three things:
//!
//! - **its own work**: the loop thread ran for at least half the delay (the previous tick's
//!   step ran long);
//! - **the guest's scheduler**: the thread was runnable but waited on the run queue for at least
//!   half of it (another thread of this machine had the CPU);
//! - **neither**: the thread neither ran nor waited in the guest's view, so it was not running
//!   or runnable in this machine at all: on a virtual machine the host took the virtual CPU
//!   (steal; with `CONFIG_PARAVIRT_TIME_ACCOUNTING`, as on KVM guests, stolen time is charged to
//!   no task), or the process was stopped (`SIGSTOP`).
//!
//! A lockstep miss at a tick that started on time is the controller's (or the transport's): the
//! controller process's main thread is read at each tick start and again at the miss, and the
//! window between is charged by the same rule: its own work (it ran, yet no answer came),
//! the guest's run queue, or neither (it slept through the window, or its vCPU was the host's).
//!
//! Only Linux has these files; elsewhere the accounts are empty and say so.

use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::time::Duration;

/// One reading of a thread's scheduler statistics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SchedStat {
    /// CPU time the thread has run, ns.
    pub ran_ns: u64,
    /// Time it has waited on a run queue while runnable, ns.
    pub queued_ns: u64,
}

/// Parses a `schedstat` line: `ran_ns queued_ns timeslices`.
pub fn parse_schedstat(text: &str) -> Option<SchedStat> {
    let mut f = text.split_whitespace().map(str::parse::<u64>);
    Some(SchedStat {
        ran_ns: f.next()?.ok()?,
        queued_ns: f.next()?.ok()?,
    })
}

/// The machine's total steal time from `/proc/stat`'s first line (`cpu user nice system idle
/// iowait irq softirq steal …`, in `user_hz` units), ns.
pub fn parse_steal(stat: &str, user_hz: u64) -> Option<u64> {
    let line = stat.lines().next()?;
    let mut f = line.split_whitespace();
    if f.next()? != "cpu" || user_hz == 0 {
        return None;
    }
    let steal: u64 = f.nth(7)?.parse().ok()?;
    Some(steal.saturating_mul(1_000_000_000 / user_hz))
}

/// The machine's total steal time now, ns (`None` where `/proc/stat` has none).
pub fn steal_ns() -> Option<u64> {
    // SAFETY: sysconf only reads a configuration value.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) };
    parse_steal(
        &std::fs::read_to_string("/proc/stat").ok()?,
        u64::try_from(hz).ok()?,
    )
}

/// A thread's `schedstat` file, kept open and read again from its start each time.
#[derive(Debug)]
pub struct ThreadClock {
    file: File,
    text: String,
}

impl ThreadClock {
    /// The calling thread's.
    pub fn this_thread() -> Option<Self> {
        Self::open("/proc/thread-self/schedstat")
    }

    /// The main thread of process `pid` (the controller process steps on its main thread).
    pub fn process(pid: u32) -> Option<Self> {
        Self::open(&format!("/proc/{pid}/task/{pid}/schedstat"))
    }

    fn open(path: &str) -> Option<Self> {
        let mut c = Self {
            file: File::open(path).ok()?,
            text: String::with_capacity(64),
        };
        c.read().map(|_| c)
    }

    /// The statistics now (`None` if the file cannot be read, e.g. the process has ended).
    pub fn read(&mut self) -> Option<SchedStat> {
        self.text.clear();
        self.file.seek(SeekFrom::Start(0)).ok()?;
        self.file.read_to_string(&mut self.text).ok()?;
        parse_schedstat(&self.text)
    }
}

/// What took a late tick's time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cause {
    /// The thread itself ran.
    OwnWork,
    /// The thread waited on the guest's run queue.
    GuestScheduler,
    /// Neither: the virtual CPU was not running (the host's steal).
    Neither,
}

/// The cause of a new delay `delay` in a tick's start, from the thread's statistics at the
/// previous tick's start (`before`) and at this one's (`after`).
pub fn cause(delay: Duration, before: SchedStat, after: SchedStat) -> Cause {
    let half = delay.as_nanos() as u64 / 2;
    if after.ran_ns.saturating_sub(before.ran_ns) >= half {
        Cause::OwnWork
    } else if after.queued_ns.saturating_sub(before.queued_ns) >= half {
        Cause::GuestScheduler
    } else {
        Cause::Neither
    }
}

impl Cause {
    /// What took the time, in words.
    pub fn describe(self) -> &'static str {
        match self {
            Cause::OwnWork => "its own work",
            Cause::GuestScheduler => "the guest's run queue (another thread had the CPU)",
            Cause::Neither => {
                "neither its own work nor the guest's run queue (the host's steal, a stopped \
                 process, or sleep)"
            }
        }
    }
}

/// A tick that started more than a period after its deadline.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DeadlineMiss {
    /// How late it started.
    pub late: Duration,
    /// What took the time (`None`: the thread's statistics were unreadable).
    pub cause: Option<Cause>,
}

impl DeadlineMiss {
    /// One line for the log's events.
    pub fn describe(&self) -> String {
        format!(
            "deadline miss: the tick started {} µs late; the loop's time went to {}",
            self.late.as_micros(),
            self.cause.map_or("an unknown cause", Cause::describe)
        )
    }
}

/// The reason a lockstep miss gives in the log: the tick started late (`late_start`), or it
/// started on time and the controller process's time went to `controller` (when read).
pub fn lockstep_miss_reason(
    late_start: Option<&DeadlineMiss>,
    controller: Option<Cause>,
) -> String {
    match (late_start, controller) {
        (Some(m), _) => format!(
            "no torque frame by the tick's deadline, which had passed when the tick started \
             ({} µs late)",
            m.late.as_micros()
        ),
        (None, Some(c)) => format!(
            "no torque frame by the tick's deadline; the controller's time went to {}",
            c.describe()
        ),
        (None, None) => "no torque frame by the tick's deadline".into(),
    }
}

/// Deadline misses by cause.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MissCauses {
    /// The loop's own work ran long.
    pub own_work: u64,
    /// The loop waited on the guest's run queue.
    pub guest_scheduler: u64,
    /// Neither: the host took the virtual CPU, or the process was stopped.
    pub neither: u64,
}

impl MissCauses {
    /// Counts one miss.
    pub fn add(&mut self, c: Cause) {
        match c {
            Cause::OwnWork => self.own_work += 1,
            Cause::GuestScheduler => self.guest_scheduler += 1,
            Cause::Neither => self.neither += 1,
        }
    }
}

/// A real-time run's account, for its report.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CpuAccount {
    /// Deadline misses by cause (`None`: the loop thread's statistics were unreadable).
    pub misses: Option<MissCauses>,
    /// The controller's lockstep misses (at ticks that started on time) by the cause of the
    /// controller's window (`None`: its statistics were unreadable).
    pub controller_misses: Option<MissCauses>,
    /// Steal time of the whole machine (all its CPUs) over the run, ms.
    pub steal_ms: Option<f64>,
    /// The loop thread's run-queue wait over the run, ms.
    pub loop_queued_ms: Option<f64>,
    /// The controller process's run-queue wait over the run, ms.
    pub controller_queued_ms: Option<f64>,
}

impl CpuAccount {
    /// One line for the run's report.
    pub fn describe(&self) -> String {
        let ms = |v: Option<f64>| v.map_or_else(|| "unknown".to_owned(), |v| format!("{v:.0} ms"));
        let by_cause = |m: Option<MissCauses>| {
            m.map_or_else(
                || "causes unknown".to_owned(),
                |m| {
                    format!(
                        "{} own work, {} the guest's run queue, {} neither",
                        m.own_work, m.guest_scheduler, m.neither
                    )
                },
            )
        };
        format!(
            "deadline misses by cause: {} (the host's steal, or the process stopped); the \
             controller's lockstep misses by cause: {} (asleep, or the host's steal); steal over \
             the run {} (all CPUs); run-queue waits: loop {}, controller {}",
            by_cause(self.misses),
            by_cause(self.controller_misses),
            ms(self.steal_ms),
            ms(self.loop_queued_ms),
            ms(self.controller_queued_ms)
        )
    }
}

/// Watches the loop thread and the controller process's main thread through a real-time run
/// (one `schedstat` read of each a tick, ≈ 3 µs apiece).
#[derive(Debug)]
pub struct CpuWatch {
    loop_clock: Option<ThreadClock>,
    controller: Option<ThreadClock>,
    loop_start: Option<SchedStat>,
    controller_start: Option<SchedStat>,
    steal_start: Option<u64>,
    last: Option<SchedStat>,
    /// The previous tick's lateness, and its miss's cause if it was one.
    last_late: Duration,
    last_cause: Option<Cause>,
    misses: MissCauses,
    /// The controller's statistics at this tick's start.
    controller_last: Option<SchedStat>,
    controller_misses: MissCauses,
}

impl CpuWatch {
    /// Starts watching the calling (loop) thread and, if given, the controller process.
    pub fn start(controller_pid: Option<u32>) -> Self {
        let mut loop_clock = ThreadClock::this_thread();
        let mut controller = controller_pid.and_then(ThreadClock::process);
        let loop_start = loop_clock.as_mut().and_then(ThreadClock::read);
        let controller_start = controller.as_mut().and_then(ThreadClock::read);
        Self {
            controller_start,
            controller_last: controller_start,
            controller_misses: MissCauses::default(),
            loop_clock,
            controller,
            last: loop_start,
            loop_start,
            steal_start: steal_ns(),
            last_late: Duration::ZERO,
            last_cause: None,
            misses: MissCauses::default(),
        }
    }

    /// At a tick's start, `late` after its deadline; `missed` if that is a deadline miss, whose
    /// cause it returns: an inherited miss (its new delay less than half its lateness, after a
    /// miss) takes the previous miss's cause, any other the cause of its new delay.
    pub fn tick(&mut self, late: Duration, missed: bool) -> Option<Cause> {
        let clock = self.loop_clock.as_mut()?;
        let now = clock.read();
        let delay = late.saturating_sub(self.last_late);
        let found = match (missed, self.last_cause, self.last, now) {
            (false, ..) => None,
            (true, Some(earlier), ..) if delay < late / 2 => Some(earlier),
            (true, _, Some(before), Some(after)) => Some(cause(delay, before, after)),
            (true, ..) => None,
        };
        if let Some(c) = found {
            self.misses.add(c);
        }
        self.last = now;
        self.last_late = late;
        self.last_cause = found;
        self.controller_last = self.controller.as_mut().and_then(ThreadClock::read);
        found
    }

    /// A lockstep miss at a tick that started on time, `window` after the tick's start (when the
    /// answer was due): the cause of the controller's window, counted and returned.
    pub fn controller_miss(&mut self, window: Duration) -> Option<Cause> {
        let now = self.controller.as_mut().and_then(ThreadClock::read)?;
        let c = cause(window, self.controller_last?, now);
        self.controller_misses.add(c);
        Some(c)
    }

    /// The account at the run's end.
    pub fn finish(mut self) -> CpuAccount {
        let ms = |a: u64, b: u64| a.saturating_sub(b) as f64 / 1e6;
        let queued = |c: &mut Option<ThreadClock>, start: Option<SchedStat>| {
            let end = c.as_mut().and_then(ThreadClock::read)?;
            Some(ms(end.queued_ns, start?.queued_ns))
        };
        CpuAccount {
            misses: self.loop_clock.is_some().then_some(self.misses),
            controller_misses: self.controller.is_some().then_some(self.controller_misses),
            steal_ms: steal_ns().zip(self.steal_start).map(|(e, s)| ms(e, s)),
            loop_queued_ms: queued(&mut self.loop_clock, self.loop_start),
            controller_queued_ms: queued(&mut self.controller, self.controller_start),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedstat_and_proc_stat_lines_parse() {
        assert_eq!(
            parse_schedstat("1208585 1650335 4\n"),
            Some(SchedStat {
                ran_ns: 1_208_585,
                queued_ns: 1_650_335
            })
        );
        assert_eq!(parse_schedstat("12 x 4"), None);
        assert_eq!(parse_schedstat(""), None);
        let stat = "cpu  82475 0 70623 205787 1075 0 267 19119 0 0\ncpu0 1 2 3 4 5 6 7 8 9 10\n";
        assert_eq!(parse_steal(stat, 100), Some(191_190_000_000));
        assert_eq!(parse_steal("cpu0 1 2 3 4 5 6 7 8\n", 100), None);
        assert_eq!(parse_steal("cpu 1 2 3\n", 100), None);
        assert_eq!(parse_steal(stat, 0), None);
    }

    #[test]
    fn a_new_delay_is_given_the_cause_that_accounts_for_half_of_it() {
        let at = |ran_ns, queued_ns| SchedStat { ran_ns, queued_ns };
        let late = Duration::from_micros(2000);
        let before = at(10_000_000, 5_000_000);
        assert_eq!(
            cause(late, before, at(11_500_000, 5_000_000)),
            Cause::OwnWork
        );
        assert_eq!(
            cause(late, before, at(10_060_000, 6_900_000)),
            Cause::GuestScheduler
        );
        assert_eq!(
            cause(late, before, at(10_060_000, 5_100_000)),
            Cause::Neither
        );
        // Counters that went backwards (a reused pid) count as nothing.
        assert_eq!(cause(late, before, at(0, 0)), Cause::Neither);
    }

    /// After a stall the ticks that catch up inherit its cause; a fresh delay is judged anew.
    #[cfg(target_os = "linux")]
    #[test]
    fn misses_while_catching_up_inherit_the_stalls_cause() {
        let mut w = CpuWatch::start(None);
        let ms = Duration::from_millis;
        // The first miss: 3 ms of new delay in which this thread did not run: neither.
        let first = w.tick(ms(3), true);
        assert_eq!(first, Some(Cause::Neither));
        // Catching up: 2 ms and 1.1 ms late, no new delay: the same cause.
        assert_eq!(w.tick(ms(2), true), first);
        assert_eq!(w.tick(Duration::from_micros(1100), true), first);
        // On time again, then a fresh 4 ms stall while this thread works: its own work.
        assert_eq!(w.tick(Duration::ZERO, false), None);
        // Work until this thread has run 4 ms (by its own clock, whatever the load).
        let mut clock = ThreadClock::this_thread().expect("schedstat");
        let t0 = clock.read().expect("read").ran_ns;
        while clock.read().map_or(0, |s| s.ran_ns) < t0 + 4_000_000 {
            std::hint::spin_loop();
        }
        assert_eq!(w.tick(ms(4), true), Some(Cause::OwnWork));
        let m = w.finish().misses.expect("Linux");
        assert_eq!((m.own_work, m.guest_scheduler, m.neither), (1, 0, 3));
    }

    /// A controller asleep through its window (here this process's main thread, which waits for
    /// the test threads) is charged to neither, and counted.
    #[cfg(target_os = "linux")]
    #[test]
    fn a_controller_asleep_through_its_window_is_neither() {
        let mut w = CpuWatch::start(Some(std::process::id()));
        assert_eq!(w.tick(Duration::ZERO, false), None);
        std::thread::sleep(Duration::from_millis(2));
        assert_eq!(
            w.controller_miss(Duration::from_millis(2)),
            Some(Cause::Neither)
        );
        let m = w.finish().controller_misses.expect("the main thread reads");
        assert_eq!((m.own_work, m.guest_scheduler, m.neither), (0, 0, 1));
    }

    /// On Linux the calling thread's clock reads, and its CPU time grows with work done.
    #[cfg(target_os = "linux")]
    #[test]
    fn this_threads_clock_counts_its_work() {
        let mut c = ThreadClock::this_thread().expect("/proc/thread-self/schedstat");
        let a = c.read().expect("read");
        let mut x = 0u64;
        for i in 0..20_000_000u64 {
            x = x.wrapping_add(std::hint::black_box(i));
        }
        std::hint::black_box(x);
        let b = c.read().expect("read again");
        assert!(b.ran_ns > a.ran_ns, "{a:?} -> {b:?}");
        assert!(steal_ns().is_some(), "/proc/stat has a steal column");
    }
}
