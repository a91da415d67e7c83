//! The one pool of child `exo` processes: `exo faults`, `exo sweep` and `exo tune` each run
//! their `exo sim` children through [`run`], `jobs` at a time, with the one progress bar.
//!
//! Each child's stdout and stderr are drained by their own threads while it runs, so a child
//! that prints more than a pipe holds (a long review as JSON) never blocks. On SIGINT/SIGTERM
//! the running children are sent SIGTERM and waited for (each finalises its log), then the
//! signal is returned as the error.

use anyhow::Context;
use std::ffi::OsString;
use std::io::Read;
use std::process::{Child, Command, Stdio};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// What a finished child did.
#[derive(Clone, Debug, Default)]
pub struct Finished {
    /// Its exit status (`-1` when ended by a signal).
    pub code: i32,
    /// Its standard output.
    pub stdout: String,
    /// Its standard error.
    pub stderr: String,
    /// Wall time from its start to its end, s.
    pub wall_s: f64,
}

impl Finished {
    /// The first line of stderr that says why the child failed (`exo: error: …` or
    /// `exo sim: …`), else empty.
    pub fn reason(&self) -> String {
        self.stderr
            .lines()
            .find(|l| l.starts_with("exo sim: ") || l.starts_with("exo: error"))
            .unwrap_or("")
            .to_string()
    }
}

/// A child running, with the threads reading its output.
struct Running {
    index: usize,
    child: Child,
    started: Instant,
    stdout: JoinHandle<String>,
    stderr: JoinHandle<String>,
}

fn drain(mut pipe: impl Read + Send + 'static) -> JoinHandle<String> {
    std::thread::spawn(move || {
        let mut bytes = Vec::new();
        let _ = pipe.read_to_end(&mut bytes);
        String::from_utf8_lossy(&bytes).into_owned()
    })
}

/// Runs this executable once per entry of `argv` (each its arguments), at most `jobs` at a
/// time, drawing a bar of `template` (the progress bar's indicatif template) on a terminal.
/// `done(i, finished)` is called as each child ends, in the order they end, so a caller can
/// record each result at once (a sweep stays resumable if it is stopped midway).
pub fn run(
    argv: &[Vec<OsString>],
    jobs: usize,
    template: &str,
    mut done: impl FnMut(usize, Finished) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let me = std::env::current_exe().context("locating the exo executable")?;
    let bar = crate::progress::bar(argv.len() as u64, template);
    let mut running: Vec<Running> = Vec::new();
    let mut next = 0;
    let result = (|| -> anyhow::Result<()> {
        while next < argv.len() || !running.is_empty() {
            exo_sim::signals::check()?;
            while running.len() < jobs.max(1) && next < argv.len() {
                let mut child = Command::new(&me)
                    .args(&argv[next])
                    .stdin(Stdio::null())
                    .stdout(Stdio::piped())
                    .stderr(Stdio::piped())
                    .spawn()
                    .context("starting exo")?;
                let stdout = drain(child.stdout.take().context("the child's stdout")?);
                let stderr = drain(child.stderr.take().context("the child's stderr")?);
                running.push(Running {
                    index: next,
                    child,
                    started: Instant::now(),
                    stdout,
                    stderr,
                });
                next += 1;
            }
            let mut i = 0;
            while i < running.len() {
                if let Some(status) = running[i].child.try_wait()? {
                    let r = running.swap_remove(i);
                    let finished = Finished {
                        code: status.code().unwrap_or(-1),
                        wall_s: r.started.elapsed().as_secs_f64(),
                        stdout: r.stdout.join().unwrap_or_default(),
                        stderr: r.stderr.join().unwrap_or_default(),
                    };
                    done(r.index, finished)?;
                    if let Some(b) = &bar {
                        b.inc(1);
                    }
                } else {
                    i += 1;
                }
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        Ok(())
    })();
    if result.is_err() {
        // A signal (or a failure to record a result): stop the children that still run, each
        // finalising its log, and wait for them so none is left behind.
        for r in &mut running {
            terminate(&r.child);
        }
        for mut r in running {
            let _ = r.child.wait();
        }
    }
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    result
}

/// Sends SIGTERM to a child (its own handler finalises its log and stops its controller).
fn terminate(child: &Child) {
    if let Ok(pid) = libc::pid_t::try_from(child.id()) {
        // SAFETY: kill(2) takes a pid and a signal number and touches no memory of ours; the
        // pid is that of our own child, not yet waited for, so it cannot have been reused.
        unsafe {
            libc::kill(pid, libc::SIGTERM);
        }
    }
}
