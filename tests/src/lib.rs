//! Helpers shared by the closed-loop integration tests in `tests/tests/`: run a scenario
//! through the real transport (this package's controller process over iceoryx2), read its log
//! back, and compute the seed metrics the assertions need straight from the logged frames.

use exo_frames::{JOINTS, TruthFrame};
use exo_log::LogContents;
use exo_sim::run::{ControllerCommand, Options, Summary};
use exo_sim::scenario::{Kind, Scenario};
use std::path::PathBuf;
use std::time::Duration;

/// A finished (or failed) run and its log.
#[derive(Debug)]
pub struct Run {
    /// The run's outcome.
    pub result: anyhow::Result<Summary>,
    /// The log, read back.
    pub log: LogContents,
    /// Where the log is.
    pub path: PathBuf,
}

/// The controller process of these tests.
pub fn controller(program: &str) -> ControllerCommand {
    ControllerCommand {
        program: PathBuf::from(program),
        args: Vec::new(),
    }
}

/// A fresh log path in the temporary directory.
pub fn log_path(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join("exo-tests");
    let _ = std::fs::create_dir_all(&dir);
    dir.join(format!("{name}-{}.mcap", std::process::id()))
}

/// Runs `kind` for `duration` s with the seed defaults and noise seed `seed`.
pub fn run(program: &str, name: &str, kind: Kind, assist: bool, duration: f32, seed: u64) -> Run {
    let path = log_path(name);
    let opts = Options {
        scenario: Scenario::new(kind, None),
        assist,
        duration,
        out: path.clone(),
        config: exo_control::Config::default(),
        seed,
        realtime: false,
        controller: controller(program),
        // Long enough that a loaded machine never looks hung; a dead controller is seen at once
        // from its exit status whatever this is.
        peer_timeout: Duration::from_secs(5),
        noise: true,
    };
    let result = exo_sim::run::run(&opts, |_, _| {});
    let log = exo_log::read(&path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    Run { result, log, path }
}

/// Wearer effort J_τm per joint (seed 000 eq (12)): the mean absolute muscle torque over the
/// truth frames from `from_tick` on, N m.
pub fn effort(truths: &[TruthFrame], from_tick: u64) -> [f64; JOINTS] {
    let mut sum = [0.0f64; JOINTS];
    let mut n = 0usize;
    for t in truths.iter().filter(|t| t.tick >= from_tick) {
        for (acc, m) in sum.iter_mut().zip(t.muscle_torque) {
            *acc += f64::from(m).abs();
        }
        n += 1;
    }
    sum.map(|s| s / n.max(1) as f64)
}

/// Checks the MCAP file with Python's `mcap` package (tests/python/check_mcap.py), in the
/// project's on-demand Python environment (`exo-pyenv`). Returns the script's complaint if it
/// failed, `None` if it passed.
pub fn python_check(path: &std::path::Path) -> Option<String> {
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("python/check_mcap.py");
    let env = match exo_pyenv::get() {
        Ok(env) => env,
        Err(e) => return Some(e.to_string()),
    };
    match env.command().arg(&script).arg(path).output() {
        Ok(o) if o.status.success() => None,
        Ok(o) => Some(format!(
            "check_mcap.py failed ({}): {}",
            o.status,
            String::from_utf8_lossy(&o.stderr)
        )),
        Err(e) => Some(format!("cannot run {}: {e}", env.python().display())),
    }
}

/// Activation level A of one muscle group in one phase (seed 000 eq (1), the muscle torque as
/// the activation proxy): the mean over the ticks a leg spends in `phase` of the part of the
/// joint's muscle torque in direction `sign` (+1 flexor, −1 extensor), N m. Phases are the
/// controller's, logged in the torque frames (also in unassisted runs, where the controller
/// runs but its torque is not applied).
pub fn activation(
    log: &LogContents,
    leg: exo_frames::Leg,
    phase: exo_frames::Phase,
    joint: exo_frames::Joint,
    sign: f64,
) -> Option<f64> {
    let (mut sum, mut n) = (0.0, 0usize);
    for (t, tr) in log.torques.iter().zip(&log.truths) {
        if t.seq == tr.seq && t.phase[leg as usize] == phase.code() {
            sum += (sign * f64::from(tr.muscle_torque[joint as usize])).max(0.0);
            n += 1;
        }
    }
    (n > 0).then(|| sum / n as f64)
}
