//! Helpers shared by the closed-loop integration tests in `tests/tests/`: run a scenario
//! through the real transport (this package's controller process over iceoryx2), read its log
//! back, and compute the papers' metrics the assertions need straight from the logged frames.

use exo_frames::{JOINTS, TruthFrame};
use exo_log::LogContents;
use exo_sim::run::{ControllerCommand, Options, Summary};
use exo_sim::scenario::{Scenario, ScenarioOptions};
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

/// The catalog's scenario `name` with the default options.
pub fn scenario(name: &str) -> Scenario {
    Scenario::named(name, &ScenarioOptions::default())
        .unwrap_or_else(|e| panic!("scenario {name}: {e}"))
}

/// The run options of a test: the papers' defaults, noise seed `seed`, the log at `log_name`.
pub fn options(
    program: &str,
    log_name: &str,
    scenario: Scenario,
    assist: bool,
    duration: f32,
    seed: u64,
) -> Options {
    Options {
        scenario,
        assist,
        duration,
        out: log_path(log_name),
        config: exo_control::Config::default(),
        seed,
        realtime: false,
        controller: controller(program),
        // Long enough that a loaded machine never looks hung; a dead controller is seen at once
        // from its exit status whatever this is.
        peer_timeout: Duration::from_secs(5),
        noise: true,
        events: Vec::new(),
        overrides: Vec::new(),
    }
}

/// Runs `opts` and reads its log back.
pub fn run_options(opts: &Options) -> Run {
    let path = opts.out.clone();
    let result = exo_sim::run::run(opts, |_, _| {});
    // A run that failed may leave no log: say why it failed, not only that the log is missing.
    let log = exo_log::read(&path)
        .unwrap_or_else(|e| panic!("reading {}: {e}; the run: {result:?}", path.display()));
    Run { result, log, path }
}

/// Runs the catalog's scenario `name` for `duration` s with the papers' defaults and noise seed
/// `seed`.
pub fn run(
    program: &str,
    name: &str,
    scenario_name: &str,
    assist: bool,
    duration: f32,
    seed: u64,
) -> Run {
    run_options(&options(
        program,
        name,
        scenario(scenario_name),
        assist,
        duration,
        seed,
    ))
}

/// Wearer effort J_τm per joint (Lee & Sankai 2005 eq (12)): the mean absolute muscle torque over the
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

/// A muscle group of one joint: the flexors (positive direction) or the extensors.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Group {
    /// Flexors (hip, knee): the joint's positive direction.
    Flexors,
    /// Extensors (hip, knee): the joint's negative direction.
    Extensors,
}

/// Activation level A of one muscle group in one phase (Kawamoto & Sankai 2005 eq (1)): the
/// mean over the ticks the leg spends in `phase` of the group's logged activation (0–1, the
/// simulated muscle's activation, which eq (1) estimates from calibrated EMG). Phases are the
/// controller's, logged in the torque frames (also in unassisted runs, where the controller runs
/// but its torque is not applied). Ticks before `from_tick` are left out.
pub fn activation(
    log: &LogContents,
    leg: exo_frames::Leg,
    phase: exo_frames::Phase,
    joint: exo_frames::Joint,
    group: Group,
    from_tick: u64,
) -> Option<f64> {
    let (mut sum, mut n) = (0.0, 0usize);
    for (t, tr) in log.torques.iter().zip(&log.truths) {
        if t.seq == tr.seq && tr.tick >= from_tick && t.phase[leg as usize] == phase.code() {
            let j = joint as usize;
            sum += f64::from(match group {
                Group::Flexors => tr.activation_flexor[j],
                Group::Extensors => tr.activation_extensor[j],
            });
            n += 1;
        }
    }
    (n > 0).then(|| sum / n as f64)
}
