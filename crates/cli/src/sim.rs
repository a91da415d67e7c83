//! `exo sim SCENARIO`: runs a simulated scenario in lockstep with the host controller process,
//! writes the MCAP log, and prints its review.
//!
//! The controller process is, in order of preference: `$EXO_CONTROLLER`, the `exo-controller`
//! binary next to this executable, or this very executable as `exo sim --controller-process`
//! (so `cargo run -p exo-cli --bin exo -- sim …` needs nothing else built). With
//! `--controller qemu` it is this executable as the processor-in-the-loop bridge
//! (`exo_sim::pil`), which runs the firmware image under QEMU.

use crate::exit::{Status, usage};
use crate::out::{out, outln};
use crate::output::Output;
use anyhow::Context;
use exo_sim::run::{ControllerCommand, Options, RunFailed, Summary};
use exo_sim::scenario::{RaceMode, Scenario, ScenarioOptions, StairSpec};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

/// Assistance switch.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum OnOff {
    /// The controller's torques are applied.
    On,
    /// The controller runs and is logged, its torques are not applied.
    Off,
}

/// The race condition of Aguirre-Ollinger et al. 2010 §8.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Race {
    /// Leg without the exoskeleton.
    Uncoupled,
    /// Exoskeleton with admittance control, no inertia compensation.
    Baseline,
    /// Admittance control with emulated inertia compensation.
    Assist,
}

/// Which controller runs beside the simulator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ControllerKind {
    /// The host build of the controller in its own process (`exo-controller`).
    Host,
    /// The firmware image under QEMU (mps2-an386), processor-in-the-loop over the exo link.
    Qemu,
}

/// Arguments of `exo sim`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario: knee-swing, knee-swing-identify, knee-swing-race, walk, sit-to-stand, stairs,
    /// walk-support, and the hazard scenarios sit-back, stand-still, stand-still-stand-up,
    /// stairs-top, stumble (docs/simulator.md lists what each does).
    #[arg(required_unless_present = "controller_process")]
    pub scenario: Option<String>,
    /// Apply the controller's torques.
    #[arg(long, value_enum, default_value_t = OnOff::On)]
    pub assist: OnOff,
    /// Simulated duration, s (default: the scenario's own).
    #[arg(long)]
    pub duration: Option<f32>,
    /// The MCAP log (default: out/SCENARIO.mcap). An existing file is kept unless --force.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace an existing --out file (never a symbolic link, never the --profile).
    #[arg(long)]
    pub force: bool,
    /// Subject profile TOML (exo-profile); the papers' defaults without one.
    #[arg(long)]
    pub profile: Option<PathBuf>,
    /// Seed of the sensor noise and of the subject (0: the reference subject; others vary its
    /// strength ±5 %, cadence and step length ±3 %): the same seed gives the same log.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Pace the loop at 1 kHz wall clock and report jitter and deadline misses.
    #[arg(long)]
    pub realtime: bool,
    /// knee-swing-race condition (default: assist with --assist on, baseline with off).
    #[arg(long, value_enum)]
    pub race: Option<Race>,
    /// Stair riser height, m.
    #[arg(long)]
    pub step_height: Option<f32>,
    /// Stair tread depth, m.
    #[arg(long)]
    pub step_depth: Option<f32>,
    /// Scale of the trunk stabiliser's gains and weight support (1 = as the scenario declares
    /// it; 0.2 lets a push the wrong way show as a fall or a stumble).
    #[arg(long, default_value_t = 1.0)]
    pub stabiliser: f32,
    /// Walking speed of `walk`, m/s (0.8–1.4; cadence and step length follow it at the 0.9 m/s
    /// walk's walk ratio; from 1.2 m/s the plan is beyond the legs' reach and the wearer falls,
    /// docs/simulator.md). Default: the validated 0.9 m/s walk.
    #[arg(long)]
    pub speed: Option<f32>,
    /// A silent controller is declared hung after this long, ms (at least 1; default 250, or
    /// `EXO_PEER_TIMEOUT_MS` for machines so loaded that a healthy process can stall longer).
    #[arg(long, default_value_t = default_peer_timeout_ms(), value_parser = clap::value_parser!(u64).range(1..))]
    pub peer_timeout_ms: u64,
    /// The controller: the host process, or the firmware image under QEMU
    /// (processor-in-the-loop; the profile is uploaded to the image over the link).
    #[arg(long, value_enum, default_value_t = ControllerKind::Host)]
    pub controller: ControllerKind,
    /// The QEMU firmware image for `--controller qemu` (default: `$EXO_FIRMWARE`, else
    /// target/fw/qemu/exo-firmware.elf, built by `cargo xtask fw build --board qemu`).
    #[arg(long)]
    pub firmware: Option<PathBuf>,
    /// Print the review as JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Logging profile: full (every channel at 1 kHz) or compact (sensor and torque at 1 kHz,
    /// truth 50 Hz, no diagnostics); docs/log-format.md.
    #[arg(long, default_value = "full", value_parser = ["full", "compact"])]
    pub log_profile: String,
    /// Serve the run live to Foxglove (Foxglove WebSocket) on ADDR while it goes on [default
    /// address: 127.0.0.1:8765]. A slow viewer loses messages; the log keeps all of them.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = "127.0.0.1:8765")]
    pub live: Option<String>,
    /// Inject a fault, on the simulator's side of the wire (repeatable):
    /// PART:KIND[=VALUE]@START[+DURATION], e.g. frf.left.heel:stuck@2.0+1.5,
    /// encoder.right.knee:jump=0.3@3, frames.sensor:drop=0.05@1+2, controller:kill@2.5,
    /// log:full@3 (docs/reliability.md lists every part and kind).
    #[arg(long = "fault", value_name = "SPEC")]
    pub faults: Vec<String>,
    /// Change a field of the profile (repeatable): PATH=VALUE for the whole run, e.g.
    /// walk.hip_assist=12 (applied together, validated as a whole, recorded as the run's
    /// profile); PATH=VALUE@SECONDS at run time, sent to the controller at that time (those
    /// at the same time form one set, applied whole or refused; each is an audit event in the
    /// log; docs/control/parameters.md).
    #[arg(long = "set", value_name = "PATH=VALUE[@SECONDS]")]
    pub set: Vec<String>,
    /// The interlock of run-time changes: safe-phase (only while the sequence is in its safe
    /// phase) or any (any phase; the change is ramped).
    #[arg(long, value_enum, default_value_t = crate::param_set::InterlockArg::SafePhase)]
    pub set_interlock: crate::param_set::InterlockArg,
    /// Internal: act as the host controller process.
    #[arg(long, hide = true)]
    pub controller_process: bool,
    /// Internal: the run's service prefix (controller process only).
    #[arg(long, hide = true)]
    pub run_id: Option<String>,
    /// Internal: startup timeout of the controller process, ms.
    #[arg(long, hide = true, default_value_t = 10_000)]
    pub startup_timeout_ms: u64,
    /// Internal: realtime tick period after which a missing frame is a stale tick, µs
    /// (controller process only; 0 = lockstep).
    #[arg(long, hide = true, default_value_t = 0)]
    pub tick_timeout_us: u64,
}

/// Runs `exo sim`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    if args.controller_process {
        let Some(run_id) = args.run_id.clone() else {
            return Err(usage("--controller-process needs --run-id"));
        };
        if args.controller == ControllerKind::Qemu {
            return Ok(exo_sim::pil::main_with(&exo_sim::pil::Args {
                run_id,
                profile: args.profile.clone(),
                peer_timeout_ms: args.peer_timeout_ms,
                startup_timeout_ms: args.startup_timeout_ms,
                firmware: args
                    .firmware
                    .clone()
                    .unwrap_or_else(exo_sim::pil::default_firmware),
            }));
        }
        return Ok(exo_sim::controller_process::main_with(
            &exo_sim::controller_process::Args {
                run_id,
                profile: args.profile.clone(),
                peer_timeout_ms: args.peer_timeout_ms,
                startup_timeout_ms: args.startup_timeout_ms,
                tick_timeout_us: args.tick_timeout_us,
            },
        ));
    }
    let name = args.scenario.clone().unwrap_or_default();
    let assist = args.assist == OnOff::On;
    let race = match args.race {
        Some(Race::Uncoupled) => RaceMode::Uncoupled,
        Some(Race::Baseline) => RaceMode::Baseline,
        Some(Race::Assist) => RaceMode::Assist,
        None if assist => RaceMode::Assist,
        None => RaceMode::Baseline,
    };
    let mut stairs = StairSpec::default();
    if let Some(h) = args.step_height {
        if !(0.02..=0.30).contains(&h) {
            return Err(usage(format_args!(
                "--step-height {h} m is outside 0.02–0.30 m"
            )));
        }
        stairs.step_height = h;
    }
    if let Some(d) = args.step_depth {
        if !(0.15..=0.60).contains(&d) {
            return Err(usage(format_args!(
                "--step-depth {d} m is outside 0.15–0.60 m"
            )));
        }
        stairs.step_depth = d;
    }
    if !(args.stabiliser.is_finite() && (0.0..=1.0).contains(&args.stabiliser)) {
        return Err(usage(format_args!(
            "--stabiliser {} is outside 0–1",
            args.stabiliser
        )));
    }
    if let Some(v) = args.speed
        && !(v.is_finite() && exo_sim::scenario::WALK_SPEEDS.contains(&v))
    {
        return Err(usage(format_args!(
            "--speed {v} m/s is outside 0.8–1.4 m/s"
        )));
    }
    let scenario = Scenario::named(
        &name,
        &ScenarioOptions {
            race,
            stairs,
            stabiliser: args.stabiliser,
            speed: args.speed,
        },
    )
    .map_err(|e| usage(format_args!("{e}")))?;
    let duration = args.duration.unwrap_or(scenario.default_duration);
    check_duration(duration)?;
    let mut events = fault_events(&args.faults, args.controller)?;
    let config = match &args.profile {
        Some(p) => exo_profile::load(p)?,
        None => exo_control::Config::default(),
    };
    let sets = crate::param_set::SetArgs::parse(&args.set, args.set_interlock, duration)?;
    // The `PATH=VALUE` changes are applied by the run on top of the scenario's condition (so
    // they win over it, as the race's I_c); checked here the same way, so a bad one is a usage
    // error before anything starts.
    let overrides = sets.overrides().to_vec();
    exo_sim::run::run_config(&scenario, assist, &config, &overrides)
        .map_err(|e| usage(format_args!("--set {e}")))?;
    events.extend(sets.timed());
    let out_path = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("out/{name}.mcap")));
    let inputs: Vec<&Path> = args.profile.iter().map(PathBuf::as_path).collect();
    let out = Output::prepare(&out_path, args.force, &inputs)?;
    let opts = Options {
        scenario,
        assist,
        duration,
        out: out.temp().to_owned(),
        config,
        seed: args.seed,
        realtime: args.realtime,
        controller: controller_command(args.controller, args.firmware.clone())?,
        peer_timeout: Duration::from_millis(args.peer_timeout_ms),
        noise: true,
        events,
        overrides,
    };

    let ticks = (duration * 1000.0).round() as u64;
    let (log_options, live) = crate::live::log_options(&args.log_profile, args.live.as_deref())?;
    let bar = progress_bar(ticks);
    let result = exo_sim::run::run_with(&opts, log_options, |k, _| {
        if let Some(b) = bar.as_ref().filter(|_| k % 100 == 0) {
            b.set_position(k);
        }
    });
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    crate::live::report(live);
    let interrupted = exo_sim::signals::received();
    match result {
        Ok(summary) if interrupted.is_none() => {
            let path = out.publish()?;
            // With --json, stdout is the JSON document alone; the summary goes to stderr.
            let summary = summary_text(&summary, &opts, &path);
            if args.json {
                eprint!("{summary}");
            } else {
                out!("{summary}");
            }
            print_review(&path, args.json)?;
            Ok(Status::Success.into())
        }
        Ok(_) => {
            // A signal after the last tick: the log is complete, the command still failed.
            let path = out.publish()?;
            eprintln!(
                "exo sim: interrupted after the last tick; the log {} is complete",
                path.display()
            );
            Ok(Status::Signal(interrupted.unwrap_or(0)).into())
        }
        Err(e) => {
            let Some(f) = e.downcast_ref::<RunFailed>() else {
                return Err(e);
            };
            eprintln!("exo sim: {}", f.message);
            if f.summary.ticks == 0 {
                eprintln!(
                    "exo sim: no tick ran, so no log was written{}",
                    if out_path.exists() {
                        format!(" ({} is unchanged)", out_path.display())
                    } else {
                        String::new()
                    }
                );
            } else if f.log_failed {
                let path = out.publish()?;
                eprintln!(
                    "exo sim: the log {} holds what reached the disk before the failure \
                     ({} ticks ran); `exo review {}` reads it and says what is missing",
                    path.display(),
                    f.summary.ticks,
                    path.display()
                );
            } else {
                let path = out.publish()?;
                eprintln!(
                    "exo sim: the log {} is finalised ({} ticks); `exo review {}` reads it",
                    path.display(),
                    f.summary.ticks,
                    path.display()
                );
            }
            Ok(match interrupted {
                Some(signal) => Status::Signal(signal),
                None if f.log_failed => Status::Output,
                None => Status::Failed,
            }
            .into())
        }
    }
}

/// `--peer-timeout-ms` unless given: `EXO_PEER_TIMEOUT_MS` if it holds a positive integer,
/// else 250 ms.
fn default_peer_timeout_ms() -> u64 {
    std::env::var("EXO_PEER_TIMEOUT_MS")
        .ok()
        .and_then(|v| v.trim().parse::<u64>().ok())
        .filter(|ms| *ms >= 1)
        .unwrap_or(250)
}

/// The `--fault` specs as events of the run's schedule; a bad spec is a usage error naming
/// the part that is wrong.
fn fault_events(
    specs: &[String],
    controller: ControllerKind,
) -> anyhow::Result<Vec<exo_sim::run::schedule::Timed>> {
    use exo_sim::run::faults::{FaultKind, FaultSpec};
    let mut out = Vec::new();
    for text in specs {
        let spec = FaultSpec::parse(text).map_err(usage)?;
        if controller == ControllerKind::Qemu && matches!(spec.kind, FaultKind::SensorFrames(_)) {
            return Err(usage(format_args!(
                "--fault {text}: sensor-stream faults need --controller host (the exo link has \
                 no stale-tick message for a lockstep tick without a frame)"
            )));
        }
        out.push(spec.timed());
    }
    Ok(out)
}

/// The `--set PATH=VALUE` profile changes of a sweep or a tune, parsed; a malformed one is a
/// usage error that names the field (a run-time `@SECONDS` set is not one: a trial's sets are
/// its profile).
pub fn parse_set(set: &[String]) -> anyhow::Result<Vec<(String, exo_frames::ParamValue)>> {
    set.iter()
        .map(|s| exo_profile::parse_override(s))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| usage(format_args!("--set {e}")))
}

/// A duration must hold at least one 1 ms tick and at most an hour.
pub fn check_duration(duration: f32) -> anyhow::Result<()> {
    if !duration.is_finite() || !(0.001..=3600.0).contains(&duration) {
        return Err(usage(format_args!(
            "--duration {duration} s: a run is 0.001 s (one tick) to 3600 s"
        )));
    }
    Ok(())
}

/// Finds the controller process to start (see the module doc); for `qemu`, this executable
/// as the processor-in-the-loop bridge.
fn controller_command(
    kind: ControllerKind,
    firmware: Option<PathBuf>,
) -> anyhow::Result<ControllerCommand> {
    if kind == ControllerKind::Qemu {
        let me = std::env::current_exe().context("locating the exo executable")?;
        let firmware = firmware.unwrap_or_else(exo_sim::pil::default_firmware);
        let firmware = std::fs::canonicalize(&firmware).map_err(|e| {
            anyhow::anyhow!(
                "no QEMU firmware image at {} ({e}): build it with `cargo xtask fw build --board qemu` \
                 or name one with --firmware",
                firmware.display()
            )
        })?;
        return Ok(ControllerCommand {
            program: me,
            args: vec![
                "sim".into(),
                "--controller-process".into(),
                "--controller".into(),
                "qemu".into(),
                "--firmware".into(),
                firmware.display().to_string(),
            ],
        });
    }
    if let Some(p) = std::env::var_os("EXO_CONTROLLER") {
        return Ok(ControllerCommand {
            program: PathBuf::from(p),
            args: Vec::new(),
        });
    }
    let me = std::env::current_exe().context("locating the exo executable")?;
    let sibling = me.with_file_name(format!("exo-controller{}", std::env::consts::EXE_SUFFIX));
    if sibling.is_file() {
        return Ok(ControllerCommand {
            program: sibling,
            args: Vec::new(),
        });
    }
    Ok(ControllerCommand {
        program: me,
        args: vec!["sim".into(), "--controller-process".into()],
    })
}

/// A progress bar on stderr for runs longer than a few seconds, only on a terminal.
fn progress_bar(ticks: u64) -> Option<indicatif::ProgressBar> {
    if ticks < 3000 {
        return None;
    }
    crate::progress::bar(
        ticks,
        "{spinner} simulating [{bar:40}] {pos}/{len} ticks, {per_sec}, eta {eta}",
    )
}

/// The run's summary lines.
fn summary_text(s: &Summary, opts: &Options, log: &Path) -> String {
    use std::fmt::Write; // into a String: cannot fail
    let mut t = String::new();
    let _ = writeln!(
        t,
        "exo sim {}: {} ticks ({:.1} s simulated) in {:.2} s wall, real-time factor {:.1}",
        opts.scenario.name,
        s.ticks,
        s.ticks as f64 / 1000.0,
        s.wall_s,
        s.realtime_factor
    );
    let _ = writeln!(
        t,
        "  assist {}, seed {}, lockstep misses {}, late frames {}",
        if opts.assist { "on" } else { "off" },
        opts.seed,
        s.lockstep_misses,
        s.late_frames
    );
    if s.drive_holds > 0 {
        let _ = writeln!(
            t,
            "  the drives held their torque for {} ticks without a new torque frame",
            s.drive_holds
        );
    }
    if let Some([p50, p99, max]) = s.jitter_us {
        let _ = writeln!(
            t,
            "  realtime: tick jitter median {p50:.0} µs, p99 {p99:.0} µs, max {max:.0} µs; deadline misses {}",
            s.deadline_misses
        );
        if !s.pacing.is_empty() {
            let _ = writeln!(t, "  pacing: {}", s.pacing.join(", "));
        }
        if let Some(cpu) = &s.cpu {
            let _ = writeln!(t, "  realtime: {}", cpu.describe());
        }
        let _ = writeln!(
            t,
            "  realtime: lockstep misses at ticks that started late {}, the controller's or \
             the transport's {}",
            s.late_start_lockstep_misses,
            s.lockstep_misses
                .saturating_sub(s.late_start_lockstep_misses)
        );
    }
    if let Some(l) = &s.log {
        let _ = writeln!(
            t,
            "  log {} ({:.1} MB, {} messages)",
            log.display(),
            l.bytes as f64 / 1e6,
            l.messages.total()
        );
    }
    t
}

fn print_review(path: &Path, json: bool) -> anyhow::Result<()> {
    // Streamed, like `exo review`: memory stays flat however long the run was.
    let review = exo_log::review::review_file(path)
        .with_context(|| format!("reading {}", path.display()))?;
    if json {
        outln!("{}", serde_json::to_string_pretty(&review)?);
    } else {
        outln!("{review}");
    }
    Ok(())
}
