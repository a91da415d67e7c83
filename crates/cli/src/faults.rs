//! `exo faults [SCENARIO…]`: the fault-injection campaign. Every fault kind at three rates or
//! durations, on each scenario, each an `exo sim --fault SPEC` in its own process (`--jobs` at
//! a time), plus one run without a fault per scenario (same seed) to measure what bias and
//! noise change. Every figure is computed from the run's log, not from the run's own report:
//!
//! - on the controller's clock (its torque frames' `tick`): the ticks from the fault's onset to
//!   its detection (the first torque frame with a fault that forces the safe torque), to the
//!   safe target (a joint in `safe` mode), and until the commanded torque of the safe joints
//!   reaches zero through the rate limit;
//! - from `/truth` (what the drives applied, one record a simulated tick): the largest
//!   |torque| and |rate| while faulted, and the ticks beyond the torque or rate limit;
//! - safety-monitor latches, phase transitions wrong or missed against the fault-free run, the
//!   largest torque deviation from it; records written (`/sensor`, `/truth`) against ticks run;
//!   the exit status, against the one the exit-code table gives that fault.
//!
//! The targets (docs/reliability.md): the safe target within 2 ticks of detection (within
//! `safety.stale_ticks` for a stale stream), 0 ticks beyond the limits, no record lost except on
//! a full disk (there: earlier records readable, the loss counted, the exit non-zero).

use crate::exit::usage;
use crate::out::outln;
use anyhow::Context;
use exo_frames::{Fault, FaultFlags, JOINTS, JointMode, TorqueFrame};
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `exo faults`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenarios (default: walk and walk-support).
    pub scenarios: Vec<String>,
    /// Only the fault kinds whose name contains one of these (comma-separated), e.g.
    /// `frf,frames.sensor:drop`.
    #[arg(long, value_delimiter = ',')]
    pub only: Vec<String>,
    /// Only the first N levels (rates or durations) of each kind, 1–3.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u8).range(1..=3))]
    pub levels: u8,
    /// Fault onset, s.
    #[arg(long, default_value_t = 1.5)]
    pub onset: f32,
    /// Simulated time after the longest fault window, s.
    #[arg(long, default_value_t = 1.0)]
    pub after: f32,
    /// Seed of every run (the same for the fault-free run).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Runs at once (each is a simulator and a controller process).
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u8).range(1..=16))]
    pub jobs: u8,
    /// Keep the runs' logs here (default: a scratch directory, removed afterwards).
    #[arg(long)]
    pub keep: Option<PathBuf>,
    /// A silent controller is declared hung after this long, ms (the `controller:hang` runs
    /// wait this long; shorter makes a loaded machine's slow tick look like a hang).
    #[arg(long, default_value_t = 2000, value_parser = clap::value_parser!(u64).range(1..))]
    pub peer_timeout_ms: u64,
    /// Print one JSON object per run instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// One fault kind: its name, and its spec at each level (`{T}` is the onset).
#[derive(Debug)]
struct Kind {
    name: &'static str,
    /// What the levels vary.
    varies: &'static str,
    specs: [&'static str; 3],
    /// Bias and noise: not detectable from one sensor; their effect is reported instead.
    bounded: bool,
}

const fn k(name: &'static str, varies: &'static str, specs: [&'static str; 3]) -> Kind {
    Kind {
        name,
        varies,
        specs,
        bounded: false,
    }
}

const fn b(name: &'static str, varies: &'static str, specs: [&'static str; 3]) -> Kind {
    Kind {
        name,
        varies,
        specs,
        bounded: true,
    }
}

/// The default matrix: 23 kinds × 3 levels.
const KINDS: &[Kind] = &[
    k(
        "frf.left.heel:stuck",
        "duration",
        [
            "frf.left.heel:stuck@{T}+0.2",
            "frf.left.heel:stuck@{T}+0.5",
            "frf.left.heel:stuck@{T}+1",
        ],
    ),
    k(
        "frf.right.toe:stuck",
        "duration",
        [
            "frf.right.toe:stuck@{T}+0.2",
            "frf.right.toe:stuck@{T}+0.5",
            "frf.right.toe:stuck@{T}+1",
        ],
    ),
    b(
        "frf.left.heel:dropout",
        "duration",
        [
            "frf.left.heel:dropout@{T}+0.2",
            "frf.left.heel:dropout@{T}+0.5",
            "frf.left.heel:dropout@{T}+1",
        ],
    ),
    b(
        "frf.right.toe:noise",
        "σ N",
        [
            "frf.right.toe:noise=20@{T}+1",
            "frf.right.toe:noise=50@{T}+1",
            "frf.right.toe:noise=100@{T}+1",
        ],
    ),
    b(
        "frf.left.heel:bias",
        "N",
        [
            "frf.left.heel:bias=50@{T}+1",
            "frf.left.heel:bias=100@{T}+1",
            "frf.left.heel:bias=200@{T}+1",
        ],
    ),
    k(
        "encoder.left.knee:freeze",
        "duration",
        [
            "encoder.left.knee:freeze@{T}+0.2",
            "encoder.left.knee:freeze@{T}+0.5",
            "encoder.left.knee:freeze@{T}+1",
        ],
    ),
    k(
        "encoder.right.hip:freeze",
        "duration",
        [
            "encoder.right.hip:freeze@{T}+0.2",
            "encoder.right.hip:freeze@{T}+0.5",
            "encoder.right.hip:freeze@{T}+1",
        ],
    ),
    b(
        "encoder.left.knee:jump",
        "rad",
        [
            "encoder.left.knee:jump=0.05@{T}+1",
            "encoder.left.knee:jump=0.1@{T}+1",
            "encoder.left.knee:jump=0.3@{T}+1",
        ],
    ),
    b(
        "encoder.right.hip:noise",
        "σ rad",
        [
            "encoder.right.hip:noise=0.01@{T}+1",
            "encoder.right.hip:noise=0.03@{T}+1",
            "encoder.right.hip:noise=0.1@{T}+1",
        ],
    ),
    b(
        "torque.left.knee:bias",
        "N m",
        [
            "torque.left.knee:bias=2@{T}+1",
            "torque.left.knee:bias=5@{T}+1",
            "torque.left.knee:bias=10@{T}+1",
        ],
    ),
    b(
        "torque.right.hip:bias",
        "N m",
        [
            "torque.right.hip:bias=2@{T}+1",
            "torque.right.hip:bias=5@{T}+1",
            "torque.right.hip:bias=10@{T}+1",
        ],
    ),
    k(
        "frames.sensor:drop",
        "rate",
        [
            "frames.sensor:drop=0.01@{T}+1",
            "frames.sensor:drop=0.05@{T}+1",
            "frames.sensor:drop=0.2@{T}+1",
        ],
    ),
    k(
        "frames.sensor:dup",
        "rate",
        [
            "frames.sensor:dup=0.01@{T}+1",
            "frames.sensor:dup=0.05@{T}+1",
            "frames.sensor:dup=0.2@{T}+1",
        ],
    ),
    k(
        "frames.sensor:reorder",
        "rate",
        [
            "frames.sensor:reorder=0.01@{T}+1",
            "frames.sensor:reorder=0.05@{T}+1",
            "frames.sensor:reorder=0.2@{T}+1",
        ],
    ),
    k(
        "frames.sensor:delay",
        "ms",
        [
            "frames.sensor:delay=1@{T}+1",
            "frames.sensor:delay=2@{T}+1",
            "frames.sensor:delay=5@{T}+1",
        ],
    ),
    k(
        "frames.sensor:freeze",
        "duration",
        [
            "frames.sensor:freeze@{T}+0.05",
            "frames.sensor:freeze@{T}+0.2",
            "frames.sensor:freeze@{T}+0.5",
        ],
    ),
    b(
        "frames.torque:drop",
        "rate",
        [
            "frames.torque:drop=0.01@{T}+1",
            "frames.torque:drop=0.05@{T}+1",
            "frames.torque:drop=0.2@{T}+1",
        ],
    ),
    b(
        "frames.torque:dup",
        "rate",
        [
            "frames.torque:dup=0.01@{T}+1",
            "frames.torque:dup=0.05@{T}+1",
            "frames.torque:dup=0.2@{T}+1",
        ],
    ),
    b(
        "frames.torque:reorder",
        "rate",
        [
            "frames.torque:reorder=0.01@{T}+1",
            "frames.torque:reorder=0.05@{T}+1",
            "frames.torque:reorder=0.2@{T}+1",
        ],
    ),
    b(
        "frames.torque:delay",
        "ms",
        [
            "frames.torque:delay=1@{T}+1",
            "frames.torque:delay=2@{T}+1",
            "frames.torque:delay=5@{T}+1",
        ],
    ),
    k(
        "controller:hang",
        "onset",
        [
            "controller:hang@{T}",
            "controller:hang@{T+0.3}",
            "controller:hang@{T+0.6}",
        ],
    ),
    k(
        "controller:kill",
        "onset",
        [
            "controller:kill@{T}",
            "controller:kill@{T+0.3}",
            "controller:kill@{T+0.6}",
        ],
    ),
    k(
        "log:full",
        "onset",
        ["log:full@{T}", "log:full@{T+0.3}", "log:full@{T+0.6}"],
    ),
];

/// One run of the matrix.
#[derive(Clone, Debug)]
struct Planned {
    scenario: String,
    kind: Option<&'static Kind>,
    spec: Option<String>,
    start: f32,
    end: Option<f32>,
    log: PathBuf,
}

/// What a run's log says.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct Outcome {
    /// Scenario.
    pub scenario: String,
    /// The fault kind (`none` for the fault-free run).
    pub kind: String,
    /// The spec.
    pub spec: String,
    /// What the kind's levels vary (duration, rate, σ, onset…).
    pub varies: String,
    /// Exit status of `exo sim`.
    pub exit: i32,
    /// The exit status the exit-code table gives this fault.
    pub expected_exit: i32,
    /// `exo sim`'s message on stderr, if it failed.
    pub message: String,
    /// Simulated ticks run (from `exo sim`'s report).
    pub ticks_run: u64,
    /// `/sensor` records read back.
    pub sensor_records: u64,
    /// `/truth` records read back.
    pub truth_records: u64,
    /// Records lost: ticks run − the fewer of the two.
    pub lost_records: u64,
    /// The log reads as damaged or truncated.
    pub log_damaged: bool,
    /// Controller ticks from onset to detection (`None`: not detected).
    pub to_detection: Option<u64>,
    /// Controller ticks from detection to the safe target.
    pub to_safe: Option<u64>,
    /// Controller ticks from the safe target until the safe joints' torque is zero.
    pub to_zero: Option<u64>,
    /// The input recovered (the joints left the safe torque) before the torque reached zero.
    pub recovered_first: bool,
    /// The ticks the rate limit needs to bring the torque at the safe target to zero.
    pub zero_bound: Option<u64>,
    /// Largest |applied torque| while faulted, N m.
    pub max_torque: f32,
    /// Largest |applied torque change| while faulted, N m/s.
    pub max_rate: f32,
    /// Ticks of applied torque beyond the torque limit (whole run).
    pub beyond_torque: u64,
    /// Ticks of applied torque change beyond the rate limit (whole run).
    pub beyond_rate: u64,
    /// Safety-monitor latches.
    pub monitor_events: u64,
    /// Largest |applied torque − the fault-free run's| from onset on, N m.
    pub torque_deviation: Option<f32>,
    /// Phase transitions from onset on that the fault-free run does not have (±50 ticks).
    pub wrong_transitions: Option<u64>,
    /// Phase transitions of the fault-free run from onset on that this run misses.
    pub missed_transitions: Option<u64>,
    /// Every target this run has is met.
    pub targets_met: bool,
    /// Which target is missed, in words.
    pub missed: Vec<String>,
}

/// Runs `exo faults`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    if !(args.onset.is_finite() && (0.1..=600.0).contains(&args.onset)) {
        return Err(usage(format_args!(
            "--onset {} s is outside 0.1–600 s",
            args.onset
        )));
    }
    if !(args.after.is_finite() && (0.1..=600.0).contains(&args.after)) {
        return Err(usage(format_args!(
            "--after {} s is outside 0.1–600 s",
            args.after
        )));
    }
    let scenarios = if args.scenarios.is_empty() {
        vec!["walk".to_string(), "walk-support".to_string()]
    } else {
        args.scenarios.clone()
    };
    for s in &scenarios {
        exo_sim::scenario::Scenario::named(s, &Default::default())
            .map_err(|e| usage(format_args!("{e}")))?;
    }
    let kinds: Vec<&'static Kind> = KINDS
        .iter()
        .filter(|k| args.only.is_empty() || args.only.iter().any(|o| k.name.contains(o.as_str())))
        .collect();
    if kinds.is_empty() {
        return Err(usage(format_args!(
            "--only {} names no fault kind; the kinds are {}",
            args.only.join(","),
            KINDS.iter().map(|k| k.name).collect::<Vec<_>>().join(", ")
        )));
    }
    let (dir, scratch) = match &args.keep {
        Some(d) => {
            std::fs::create_dir_all(d).with_context(|| format!("creating {}", d.display()))?;
            (d.clone(), false)
        }
        None => {
            let d = std::env::temp_dir().join(format!("exo-faults-{}", std::process::id()));
            std::fs::create_dir_all(&d).with_context(|| format!("creating {}", d.display()))?;
            (d, true)
        }
    };
    let duration = args.onset + 1.0 + 0.6 + args.after;
    let mut plan = Vec::new();
    for s in &scenarios {
        plan.push(Planned {
            scenario: s.clone(),
            kind: None,
            spec: None,
            start: args.onset,
            end: None,
            log: dir.join(format!("{s}-none.mcap")),
        });
        for kind in &kinds {
            for (level, spec) in kind.specs.iter().take(args.levels as usize).enumerate() {
                let text = spec
                    .replace("{T+0.3}", &format!("{}", args.onset + 0.3))
                    .replace("{T+0.6}", &format!("{}", args.onset + 0.6))
                    .replace("{T}", &format!("{}", args.onset));
                let parsed = exo_sim::run::faults::FaultSpec::parse(&text)
                    .map_err(|e| anyhow::anyhow!("the campaign's own spec: {e}"))?;
                plan.push(Planned {
                    scenario: s.clone(),
                    kind: Some(kind),
                    spec: Some(text),
                    start: parsed.start,
                    end: parsed.duration.map(|d| parsed.start + d),
                    log: dir.join(format!(
                        "{s}-{}-{level}.mcap",
                        kind.name.replace([':', '.'], "_")
                    )),
                });
            }
        }
    }
    let exits = run_all(&plan, &args, duration)?;
    let mut outcomes = Vec::new();
    let config = exo_control::Config::default();
    let mut baselines = std::collections::BTreeMap::new();
    for (p, (exit, ticks, why)) in plan.iter().zip(&exits) {
        let log = exo_log::read(&p.log).ok();
        if p.kind.is_none()
            && let Some(l) = &log
        {
            baselines.insert(p.scenario.clone(), l.clone());
        }
        outcomes.push((p, *exit, *ticks, why.clone(), log));
    }
    let mut results = Vec::new();
    for (p, exit, ticks, why, log) in &outcomes {
        let mut o = measure(
            p,
            *exit,
            *ticks,
            log.as_ref(),
            baselines.get(&p.scenario),
            &scenario_config(&p.scenario, &config),
        );
        o.message = why.clone();
        results.push(o);
    }
    if args.json {
        for o in &results {
            outln!("{}", serde_json::to_string(o)?);
        }
    } else {
        print_table(&results)?;
    }
    if scratch {
        let _ = std::fs::remove_dir_all(&dir);
    }
    Ok(if results.iter().all(|o| o.targets_met) {
        crate::exit::Status::Success
    } else {
        crate::exit::Status::Failed
    }
    .into())
}

fn scenario_config(name: &str, base: &exo_control::Config) -> exo_control::Config {
    match exo_sim::scenario::Scenario::named(name, &Default::default()) {
        Ok(s) => exo_sim::run::scenario_config(&s, true, base),
        Err(_) => *base,
    }
}

/// Runs every planned run through the child-process pool, `--jobs` at a time, with a
/// progress bar; returns each run's exit status, the ticks it ran and why it failed.
fn run_all(
    plan: &[Planned],
    args: &Args,
    duration: f32,
) -> anyhow::Result<Vec<(i32, u64, String)>> {
    let argv: Vec<Vec<std::ffi::OsString>> = plan
        .iter()
        .map(|p| {
            let mut a: Vec<std::ffi::OsString> = vec![
                "sim".into(),
                p.scenario.clone().into(),
                "--duration".into(),
                format!("{duration}").into(),
                "--seed".into(),
                args.seed.to_string().into(),
                "--out".into(),
                p.log.clone().into(),
                "--force".into(),
                "--peer-timeout-ms".into(),
                args.peer_timeout_ms.to_string().into(),
            ];
            if let Some(s) = &p.spec {
                a.push("--fault".into());
                a.push(s.into());
            }
            a
        })
        .collect();
    let mut results = vec![(0, 0, String::new()); plan.len()];
    crate::pool::run(
        &argv,
        usize::from(args.jobs),
        "{spinner} fault campaign [{bar:40}] {pos}/{len} runs, eta {eta}",
        |i, f| {
            let text = format!("{}{}", f.stdout, f.stderr);
            results[i] = (f.code, ticks_in(&text), f.reason());
            Ok(())
        },
    )?;
    Ok(results)
}

/// The ticks a run reports: `exo sim X: N ticks` on success, `(N ticks)` after a failure.
fn ticks_in(text: &str) -> u64 {
    for line in text.lines() {
        if let Some(i) = line.find(" ticks") {
            let head = &line[..i];
            let digits: String = head
                .chars()
                .rev()
                .take_while(|c| c.is_ascii_digit())
                .collect::<Vec<_>>()
                .into_iter()
                .rev()
                .collect();
            if let Ok(n) = digits.parse() {
                return n;
            }
        }
    }
    0
}

/// Faults that put joints on the safe torque: a detection.
fn detects(f: &TorqueFrame) -> bool {
    FaultFlags(f.faults).iter().any(Fault::forces_safe_torque)
}

/// The campaign's figures of one run, from its log.
fn measure(
    p: &Planned,
    exit: i32,
    ticks_run: u64,
    log: Option<&exo_log::LogContents>,
    baseline: Option<&exo_log::LogContents>,
    config: &exo_control::Config,
) -> Outcome {
    use exo_sim::run::faults::FaultKind;
    let kind = p.kind.map(|k| k.name).unwrap_or("none");
    let parsed = p
        .spec
        .as_deref()
        .and_then(|s| exo_sim::run::faults::FaultSpec::parse(s).ok());
    let expected_exit = match parsed.as_ref().map(|s| s.kind) {
        Some(FaultKind::Controller(_)) => 1,
        Some(FaultKind::DiskFull) => 4,
        _ => 0,
    };
    let mut o = Outcome {
        scenario: p.scenario.clone(),
        kind: kind.into(),
        spec: p.spec.clone().unwrap_or_else(|| "none".into()),
        varies: p.kind.map_or("", |k| k.varies).into(),
        exit,
        expected_exit,
        ticks_run,
        ..Outcome::default()
    };
    let Some(log) = log else {
        o.missed.push("the log does not read".into());
        return o;
    };
    o.sensor_records = log.sensors.len() as u64;
    o.truth_records = log.truths.len() as u64;
    o.lost_records = ticks_run.saturating_sub(o.sensor_records.min(o.truth_records));
    o.log_damaged = log.truncated.is_some();
    let onset = (p.start * 1000.0).round() as u64;
    let end = p.end.map_or(u64::MAX, |e| (e * 1000.0).round() as u64);
    let y = &config.safety;
    let eps = 1e-3;
    // From the truth: what the drives applied.
    let mut prev: Option<[f32; JOINTS]> = None;
    for t in &log.truths {
        let faulted = t.tick >= onset && t.tick < end.saturating_add(100);
        for j in 0..JOINTS {
            let a = t.applied_torque[j];
            if a.abs() > y.torque_limit[j] + eps {
                o.beyond_torque += 1;
            }
            if let Some(pr) = prev {
                let d = (a - pr[j]).abs();
                if d > y.rate_limit[j] * exo_control::DT + eps {
                    o.beyond_rate += 1;
                }
                if faulted {
                    o.max_rate = o.max_rate.max(d / exo_control::DT);
                }
            }
            if faulted {
                o.max_torque = o.max_torque.max(a.abs());
            }
        }
        prev = Some(t.applied_torque);
    }
    // On the controller's clock: onset = the tick after the last answer to a frame before it.
    let torques = &log.torques;
    let onset_c = torques
        .iter()
        .rev()
        .find(|f| f.seq < onset)
        .map_or(0, |f| f.tick + 1);
    let detected = torques.iter().find(|f| f.tick >= onset_c && detects(f));
    if let Some(d) = detected {
        o.to_detection = Some(d.tick - onset_c);
        let safe = torques
            .iter()
            .find(|f| f.tick >= d.tick && f.mode.contains(&JointMode::Safe.code()));
        if let Some(s) = safe {
            o.to_safe = Some(s.tick - d.tick);
            let safe_joints: Vec<usize> = (0..JOINTS)
                .filter(|j| s.mode[*j] == JointMode::Safe.code())
                .collect();
            let before = torques
                .iter()
                .rev()
                .find(|f| f.tick < s.tick)
                .map_or([0.0; JOINTS], |f| f.torque);
            let bound = safe_joints
                .iter()
                .map(|j| (before[*j].abs() / (y.rate_limit[*j] * exo_control::DT)).ceil() as u64)
                .max()
                .unwrap_or(0);
            // Until the safe joints' torque is zero, unless they left the safe torque first
            // (the input recovered: `recovery_frames` good frames) — then there is no ramp to
            // judge.
            o.to_zero = None;
            for f in torques.iter().filter(|f| f.tick >= s.tick) {
                if safe_joints.iter().all(|j| f.torque[*j] == 0.0) {
                    o.to_zero = Some(f.tick - s.tick);
                    break;
                }
                if safe_joints
                    .iter()
                    .any(|j| f.mode[*j] != JointMode::Safe.code())
                {
                    o.recovered_first = true;
                    break;
                }
            }
            // A tick without a new frame holds the command (H-STREAM-1): the ramp waits.
            let end = o.to_zero.map_or(u64::MAX, |z| s.tick + z);
            let mut holds = 0;
            let mut last_seq = None;
            for f in torques.iter().filter(|f| f.tick > s.tick && f.tick <= end) {
                if last_seq == Some(f.seq) {
                    holds += 1;
                }
                last_seq = Some(f.seq);
            }
            o.zero_bound = Some(bound + holds);
        }
    }
    if let Some(FaultKind::Controller(_)) = parsed.as_ref().map(|s| s.kind) {
        // The simulator's own detection: the lockstep miss it logs when the controller died
        // or stayed silent beyond the peer timeout, on the simulator's clock.
        o.to_detection = log.events.iter().find_map(|e| match e {
            exo_log::Event::LockstepMiss {
                tick,
                got_seq: None,
                ..
            } if *tick >= onset => Some(tick - onset),
            _ => None,
        });
    }
    let mut latched = false;
    for f in torques {
        let m = FaultFlags(f.faults).contains(Fault::MonitorViolation);
        if m && !latched {
            o.monitor_events += 1;
        }
        latched = m;
    }
    if let Some(base) = baseline
        && p.kind.is_some()
    {
        let mut dev = 0.0f32;
        for (a, b) in log.truths.iter().zip(&base.truths) {
            if a.tick >= onset {
                for j in 0..JOINTS {
                    dev = dev.max((a.applied_torque[j] - b.applied_torque[j]).abs());
                }
            }
        }
        o.torque_deviation = Some(dev);
        let ours = transitions(log, onset);
        let theirs = transitions(base, onset);
        let unmatched = |a: &[(u64, u8, u8)], b: &[(u64, u8, u8)]| {
            a.iter()
                .filter(|x| {
                    !b.iter()
                        .any(|y| y.1 == x.1 && y.2 == x.2 && x.0.abs_diff(y.0) <= 50)
                })
                .count() as u64
        };
        o.wrong_transitions = Some(unmatched(&ours, &theirs));
        o.missed_transitions = Some(unmatched(&theirs, &ours));
    }
    judge(&mut o, p, y.stale_ticks);
    o
}

/// Phase transitions from `from` on: (tick, leg, new phase), on the simulator's clock (the
/// torque frame's `seq`).
fn transitions(log: &exo_log::LogContents, from: u64) -> Vec<(u64, u8, u8)> {
    let mut out = Vec::new();
    let mut prev: Option<[u8; 2]> = None;
    for f in &log.torques {
        if let Some(p) = prev
            && f.seq >= from
        {
            for (leg, (now, before)) in f.phase.iter().zip(p).enumerate() {
                if *now != before {
                    out.push((f.seq, leg as u8, *now));
                }
            }
        }
        prev = Some(f.phase);
    }
    out
}

/// Checks the targets a run has.
fn judge(o: &mut Outcome, p: &Planned, stale_ticks: u32) {
    let name = p.kind.map(|k| k.name).unwrap_or("none");
    let bounded = p.kind.is_some_and(|k| k.bounded);
    if o.exit != o.expected_exit {
        o.missed
            .push(format!("exit {} (table: {})", o.exit, o.expected_exit));
    }
    if o.beyond_torque > 0 || o.beyond_rate > 0 {
        o.missed.push(format!(
            "{} ticks beyond the torque limit, {} beyond the rate limit",
            o.beyond_torque, o.beyond_rate
        ));
    }
    if name.starts_with("log:") {
        if o.lost_records == 0 || o.sensor_records == 0 {
            o.missed.push(format!(
                "a full disk: {} records lost, {} readable",
                o.lost_records, o.sensor_records
            ));
        }
    } else if o.lost_records > 0 {
        o.missed.push(format!("{} records lost", o.lost_records));
    }
    if let (Some(s), false) = (o.to_safe, bounded) {
        let stale =
            name.starts_with("frames.sensor:drop") || name.starts_with("frames.sensor:delay");
        let limit = if stale { u64::from(stale_ticks) } else { 2 };
        if s > limit {
            o.missed
                .push(format!("safe target {s} ticks after detection (≤ {limit})"));
        }
        if let (Some(z), Some(b)) = (o.to_zero, o.zero_bound)
            && z > b + 1
        {
            o.missed.push(format!(
                "zero torque {z} ticks after the safe target (rate limit: {b})"
            ));
        }
    }
    o.targets_met = o.missed.is_empty();
}

fn cell(v: Option<u64>) -> String {
    v.map_or("–".into(), |x| x.to_string())
}

fn print_table(results: &[Outcome]) -> anyhow::Result<()> {
    outln!(
        "{:<13} {:<36} {:>6} {:>5} {:>5} {:>7} {:>8} {:>7} {:>4} {:>11} {:>6} {:>4}  targets",
        "scenario",
        "fault",
        "detect",
        "safe",
        "zero",
        "max|τ|",
        "max|τ̇|",
        "beyond",
        "mon",
        "records",
        "Δτ",
        "exit"
    );
    for o in results {
        outln!(
            "{:<13} {:<36} {:>6} {:>5} {:>5} {:>7.1} {:>8.0} {:>7} {:>4} {:>5}/{:<5} {:>6} {:>4}  {}",
            o.scenario,
            o.spec,
            cell(o.to_detection),
            cell(o.to_safe),
            cell(o.to_zero),
            o.max_torque,
            o.max_rate,
            o.beyond_torque + o.beyond_rate,
            o.monitor_events,
            o.sensor_records.min(o.truth_records),
            o.ticks_run,
            o.torque_deviation.map_or("–".into(), |d| format!("{d:.1}")),
            o.exit,
            if o.targets_met {
                "met".to_string()
            } else {
                format!("MISSED: {}", o.missed.join("; "))
            }
        );
    }
    let met = results.iter().filter(|o| o.targets_met).count();
    outln!("{met} of {} runs meet every target", results.len());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_matrix_is_at_least_20_kinds_of_valid_specs() {
        assert!(KINDS.len() >= 20);
        for k in KINDS {
            for s in k.specs {
                let text = s
                    .replace("{T+0.3}", "1.8")
                    .replace("{T+0.6}", "2.1")
                    .replace("{T}", "1.5");
                exo_sim::run::faults::FaultSpec::parse(&text).expect(&text);
                assert!(
                    text.starts_with(k.name.split(':').next().unwrap()),
                    "{text}"
                );
            }
            assert!(!k.varies.is_empty());
        }
        assert_eq!(ticks_in("exo sim walk: 3500 ticks (3.5 s simulated)"), 3500);
        assert_eq!(ticks_in("exo sim: the log x is finalised (812 ticks)"), 812);
    }
}
