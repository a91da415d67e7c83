//! `exo sim SCENARIO`: runs a simulated scenario in lockstep with the host controller process,
//! writes the MCAP log, and prints its review.
//!
//! The controller process is, in order of preference: `$EXO_CONTROLLER`, the `exo-controller`
//! binary next to this executable, or this very executable as `exo sim --controller-process`
//! (so `cargo run -p exo-cli --bin exo -- sim …` needs nothing else built).

use anyhow::{Context, bail};
use exo_sim::run::{ControllerCommand, Options, RunFailed, Summary};
use exo_sim::scenario::{RaceMode, Scenario, ScenarioOptions, StairSpec};
use std::path::PathBuf;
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

/// The race condition of seed 002 §8.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Race {
    /// Leg without the exoskeleton.
    Uncoupled,
    /// Exoskeleton with admittance control, no inertia compensation.
    Baseline,
    /// Admittance control with emulated inertia compensation.
    Assist,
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
    /// The MCAP log (default: out/SCENARIO.mcap).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Subject profile TOML (exo-profile); seed defaults without one.
    #[arg(long)]
    pub profile: Option<PathBuf>,
    /// Seed of the sensor noise: the same seed gives the same log.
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
    /// A silent controller is declared hung after this long, ms.
    #[arg(long, default_value_t = 250)]
    pub peer_timeout_ms: u64,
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
    /// Internal: act as the host controller process.
    #[arg(long, hide = true)]
    pub controller_process: bool,
    /// Internal: the run's service prefix (controller process only).
    #[arg(long, hide = true)]
    pub run_id: Option<String>,
    /// Internal: startup timeout of the controller process, ms.
    #[arg(long, hide = true, default_value_t = 10_000)]
    pub startup_timeout_ms: u64,
}

/// Runs `exo sim`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    if args.controller_process {
        let Some(run_id) = args.run_id.clone() else {
            bail!("--controller-process needs --run-id");
        };
        return Ok(exo_sim::controller_process::main_with(
            &exo_sim::controller_process::Args {
                run_id,
                profile: args.profile.clone(),
                peer_timeout_ms: args.peer_timeout_ms,
                startup_timeout_ms: args.startup_timeout_ms,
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
            bail!("--step-height {h} m is outside 0.02–0.30 m");
        }
        stairs.step_height = h;
    }
    if let Some(d) = args.step_depth {
        if !(0.15..=0.60).contains(&d) {
            bail!("--step-depth {d} m is outside 0.15–0.60 m");
        }
        stairs.step_depth = d;
    }
    if !(args.stabiliser.is_finite() && (0.0..=1.0).contains(&args.stabiliser)) {
        bail!("--stabiliser {} is outside 0–1", args.stabiliser);
    }
    let scenario = Scenario::named(
        &name,
        &ScenarioOptions {
            race,
            stairs,
            stabiliser: args.stabiliser,
        },
    )?;
    let duration = args.duration.unwrap_or(scenario.default_duration);
    if !(duration.is_finite() && duration > 0.0 && duration <= 3600.0) {
        bail!("--duration must be in (0, 3600] s");
    }
    let config = match &args.profile {
        Some(p) => exo_profile::load(p)?,
        None => exo_control::Config::default(),
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("out/{name}.mcap")));
    let opts = Options {
        scenario,
        assist,
        duration,
        out: out.clone(),
        config,
        seed: args.seed,
        realtime: args.realtime,
        controller: controller_command()?,
        peer_timeout: Duration::from_millis(args.peer_timeout_ms.max(10)),
        noise: true,
        events: Vec::new(),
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
    match result {
        Ok(summary) => {
            print_summary(&summary, &opts);
            print_review(&out, args.json)?;
            Ok(ExitCode::SUCCESS)
        }
        Err(e) => {
            if let Some(f) = e.downcast_ref::<RunFailed>() {
                eprintln!("exo sim: {}", f.message);
                eprintln!(
                    "exo sim: the log {} is finalised ({} ticks); `exo review {}` reads it",
                    f.log.display(),
                    f.summary.ticks,
                    f.log.display()
                );
                return Ok(ExitCode::FAILURE);
            }
            Err(e)
        }
    }
}

/// Finds the controller process to start (see the module doc).
fn controller_command() -> anyhow::Result<ControllerCommand> {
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
    use std::io::IsTerminal;
    if ticks < 3000 || !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = indicatif::ProgressBar::new(ticks);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{spinner} simulating [{bar:40}] {pos}/{len} ticks, {per_sec}, eta {eta}",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    Some(bar)
}

fn print_summary(s: &Summary, opts: &Options) {
    println!(
        "exo sim {}: {} ticks ({:.1} s simulated) in {:.2} s wall, real-time factor {:.1}",
        opts.scenario.name,
        s.ticks,
        s.ticks as f64 / 1000.0,
        s.wall_s,
        s.realtime_factor
    );
    println!(
        "  assist {}, seed {}, lockstep misses {}, late frames {}",
        if opts.assist { "on" } else { "off" },
        opts.seed,
        s.lockstep_misses,
        s.late_frames
    );
    if let Some([p50, p99, max]) = s.jitter_us {
        println!(
            "  realtime: tick jitter median {p50:.0} µs, p99 {p99:.0} µs, max {max:.0} µs; deadline misses {}",
            s.deadline_misses
        );
    }
    if let Some(l) = &s.log {
        println!(
            "  log {} ({:.1} MB, {} messages)",
            l.path.display(),
            l.bytes as f64 / 1e6,
            l.messages.total()
        );
    }
}

fn print_review(path: &std::path::Path, json: bool) -> anyhow::Result<()> {
    let contents = exo_log::read(path).with_context(|| format!("reading {}", path.display()))?;
    let review = exo_log::review::review(&contents);
    if json {
        println!("{}", serde_json::to_string_pretty(&review)?);
    } else {
        println!("{review}");
    }
    Ok(())
}
