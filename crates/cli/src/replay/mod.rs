//! `exo replay LOG [--profile P] [--out NEW.mcap] [--force] [--json]`: the controller again on
//! a log's inputs, open-loop (docs/replay.md).
//!
//! With the logged profile it says whether every logged torque frame is reproduced bit for bit
//! (status 6 when one is not). With `--profile` it also runs the controller with that profile on
//! the same inputs and prints what changed against the logged profile's replay; `--out` writes
//! the replay as a log (`/sensor` and `/input` as logged, the new `/torque`, `/diagnostics` and
//! `/events`; no `/truth`: the wearer did not respond to these torques).

mod changes;
mod engine;

use crate::exit::{Status, StatusExt};
use crate::out::outln;
use crate::output::Output;
use anyhow::{Context, anyhow};
use exo_control::Config;
use exo_log::{ControllerInput, Event, LogOptions, LogProfile, LogWriter, RunMetadata};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `exo replay`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The log to replay (from `exo sim`, lockstep).
    #[arg(value_name = "LOG.mcap")]
    pub log: PathBuf,
    /// Replay with this subject profile (TOML) instead of the logged one, and print what changed.
    #[arg(long)]
    pub profile: Option<PathBuf>,
    /// Write the replay as a new log (an existing file is refused unless --force).
    #[arg(long, value_name = "NEW.mcap")]
    pub out: Option<PathBuf>,
    /// Replace an existing --out file.
    #[arg(long, requires = "out")]
    pub force: bool,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// What `--json` prints.
#[derive(Debug, serde::Serialize)]
struct Report<'a> {
    log: String,
    ticks: u64,
    steps: usize,
    stale_ticks: usize,
    logged_profile: engine::Check,
    identical: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    profile: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    changes: Option<&'a changes::Changes>,
    #[serde(skip_serializing_if = "Option::is_none")]
    out: Option<String>,
    notes: &'a [String],
}

/// Runs `exo replay`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let log = engine::read(&args.log).with_context(|| format!("reading {}", args.log.display()))?;
    if let Some(why) = &log.truncated {
        return Err(anyhow!(
            "{} is incomplete ({why}); replay needs the whole run",
            args.log.display()
        ))
        .status(Status::Incomplete);
    }
    let inputs = engine::inputs(&log).with_context(|| format!("{}", args.log.display()))?;
    for n in &inputs.notes {
        eprintln!("exo replay: note: {}: {n}", args.log.display());
    }
    let meta = log.metadata.clone().unwrap_or_default();
    let logged: Config = exo_profile::from_toml_str(&meta.profile_toml, "the log's profile_toml")
        .with_context(|| format!("{}: the logged profile", args.log.display()))
        .status(Status::BadInput)?;
    let output = match &args.out {
        Some(p) => {
            let mut ins: Vec<&Path> = vec![args.log.as_path()];
            ins.extend(args.profile.as_deref());
            Some(Output::prepare(p, args.force, &ins)?)
        }
        None => None,
    };
    let new: Option<Config> = match &args.profile {
        Some(p) => Some(exo_profile::load(p)?),
        None => None,
    };
    if log.torques.is_empty() {
        let why = "the log has no /torque frame to compare the replay with";
        if new.is_none() {
            return Err(anyhow!("{}: {why}", args.log.display())).status(Status::BadInput);
        }
        eprintln!("exo replay: warning: {}: {why}", args.log.display());
    }

    let started = std::time::Instant::now();
    let write = args.out.is_some();
    let baseline = engine::run(&logged, &inputs, write && new.is_none())?;
    let check = engine::check(&log, &inputs, &baseline);
    let replayed = match &new {
        Some(c) => Some(engine::run(c, &inputs, write)?),
        None => None,
    };
    let wall = started.elapsed().as_secs_f64();
    let changes = match (&new, &replayed) {
        (Some(c), Some(r)) => Some(changes::compare(
            &baseline.ticks,
            &r.ticks,
            u64::from(c.debounce.ticks),
        )),
        _ => None,
    };
    let published = match output {
        Some(o) => {
            let (config, run) = match (&new, &replayed) {
                (Some(c), Some(r)) => (c, r),
                _ => (&logged, &baseline),
            };
            write_log(&o, &args, &log, &meta, &inputs, config, run)?;
            Some(o.publish()?)
        }
        None => None,
    };
    let identical = check.first_difference.is_none();
    let stale = inputs
        .sequence
        .iter()
        .filter(|i| i.input == ControllerInput::StaleTick)
        .count();
    let steps_per_s =
        inputs.sequence.len() as f64 * (1 + usize::from(new.is_some())) as f64 / wall.max(1e-9);
    if args.json {
        let report = Report {
            log: args.log.display().to_string(),
            ticks: inputs.ticks,
            steps: inputs.sequence.len(),
            stale_ticks: stale,
            logged_profile: check.clone(),
            identical,
            profile: args.profile.as_ref().map(|p| p.display().to_string()),
            changes: changes.as_ref(),
            out: published.as_ref().map(|p| p.display().to_string()),
            notes: &inputs.notes,
        };
        outln!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        outln!(
            "exo replay: {}: {} ticks, {} controller steps ({} of them stale ticks), open-loop",
            args.log.display(),
            inputs.ticks,
            inputs.sequence.len(),
            stale,
        );
        match &check.first_difference {
            None => outln!(
                "logged profile: bit-identical: {} of {} logged torque frames compared, all equal",
                check.compared,
                log.torques.len()
            ),
            Some(d) => outln!(
                "logged profile: DIFFERENT: first at tick {} (controller tick {}, seq {}) after {} \
                 equal frames: logged {:?}, replayed {:?}",
                d.tick,
                d.controller_tick,
                d.seq,
                check.compared,
                d.logged_torque,
                d.replayed_torque
            ),
        }
        if let (Some(p), Some(c)) = (&args.profile, &changes) {
            print_changes(p, c)?;
        }
        if let Some(p) = &published {
            outln!("replay log: {}", p.display());
        }
        eprintln!(
            "exo replay: {:.0} controller steps/s ({:.3} s)",
            steps_per_s, wall
        );
    }
    if !identical {
        if args.profile.is_some() {
            eprintln!(
                "exo replay: warning: the logged profile does not reproduce the log, so the \
                 changes above are against its replay, not against the run"
            );
        }
        return Ok(Status::ReplayDiffers.into());
    }
    Ok(Status::Success.into())
}

fn print_changes(profile: &Path, c: &changes::Changes) -> anyhow::Result<()> {
    outln!(
        "with {} (against the logged profile, {} ticks; debounce {} ticks):",
        profile.display(),
        c.ticks,
        c.debounce_ticks
    );
    outln!(
        "  torque difference  {:>12} {:>12} {:>10}",
        "RMS N m",
        "peak N m",
        "at tick"
    );
    for j in &c.joints {
        outln!(
            "    {:<16} {:>12.4} {:>12.4} {:>10}",
            j.joint,
            j.rms_nm,
            j.peak_nm,
            j.peak_tick
        );
    }
    for l in &c.legs {
        outln!(
            "  {} leg phase transitions: {} logged; {} added, {} lost, {} moved > {} ticks",
            l.leg,
            l.transitions,
            l.added.len(),
            l.lost.len(),
            l.moved.len(),
            c.debounce_ticks
        );
        for t in &l.added {
            outln!("    added at {}: {} -> {}", t.tick, t.from, t.to);
        }
        for t in &l.lost {
            outln!("    lost at {}: {} -> {}", t.tick, t.from, t.to);
        }
        for m in &l.moved {
            outln!(
                "    moved {} -> {}: {} -> {} ({:+} ticks)",
                m.was.from,
                m.was.to,
                m.was.tick,
                m.now_tick,
                m.now_tick as i64 - m.was.tick as i64
            );
        }
    }
    if c.faults.is_empty() {
        outln!("  faults: unchanged");
    }
    for f in &c.faults {
        outln!(
            "  fault {} {}: set {} ticks -> {}; onsets added {:?}, lost {:?}",
            f.fault,
            f.change,
            f.ticks_before,
            f.ticks_after,
            f.onsets_added,
            f.onsets_lost
        );
    }
    Ok(())
}

/// The replay as a log: the logged `/sensor` and `/input`, the replay's `/torque` (each tick's
/// last step, as the simulator logs it), `/diagnostics` and derived `/events`.
fn write_log(
    out: &Output,
    args: &Args,
    log: &exo_log::LogContents,
    meta: &RunMetadata,
    inputs: &engine::Inputs,
    config: &Config,
    run: &engine::Replayed,
) -> anyhow::Result<()> {
    const REPLAY_KEYS: [&str; 3] = ["replay_of", "replay", exo_log::CONTROLLER_INPUTS];
    let mut extra: Vec<(String, String)> = meta
        .extra
        .iter()
        .filter(|(k, _)| !REPLAY_KEYS.contains(&k.as_str()))
        .cloned()
        .collect();
    extra.push(("replay_of".into(), args.log.display().to_string()));
    extra.push((
        "replay".into(),
        "open-loop: the controller on the logged inputs; the wearer did not respond to these \
         torques (no /truth)"
            .into(),
    ));
    extra.push((
        exo_log::CONTROLLER_INPUTS.into(),
        exo_log::INPUTS_RECORDED.into(),
    ));
    let new_meta = RunMetadata {
        profile_toml: exo_profile::to_toml_string(config),
        extra,
        ..meta.clone()
    };
    let profile = log
        .profile
        .as_deref()
        .and_then(LogProfile::parse)
        .unwrap_or_default();
    let writer = LogWriter::create_with(out.temp(), &new_meta, LogOptions { profile, tap: None })
        .with_context(|| format!("creating {}", out.temp().display()))
        .status(Status::Output)?;
    writer.event(&Event::Message {
        tick: 0,
        text: format!(
            "open-loop replay of {} with {}",
            args.log.display(),
            args.profile
                .as_ref()
                .map_or("the logged profile".into(), |p| p.display().to_string())
        ),
    });
    let mut records = log.inputs.iter().peekable();
    let mut prev = None;
    for (k, (sensor, torque)) in log.sensors.iter().zip(&run.ticks).enumerate() {
        let k = k as u64;
        writer.sensor(sensor);
        while let Some(r) = records.next_if(|r| r.tick == k) {
            writer.input(r);
        }
        writer.torque(torque);
        for e in exo_log::derive_events(prev.as_ref(), torque) {
            writer.event(&e);
        }
        prev = Some(*torque);
        if let Some(d) = run.diagnostics.get(k as usize) {
            writer.diagnostics(d);
        }
    }
    debug_assert_eq!(run.ticks.len() as u64, inputs.ticks);
    writer
        .finish()
        .with_context(|| format!("writing {}", out.temp().display()))
        .status(Status::Output)?;
    Ok(())
}
