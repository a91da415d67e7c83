//! The host controller process: the host build of the exo controller in its own process
//! (binary `exo-controller`, or `exo sim --controller-process`).
//!
//! Started by `exo sim`, it opens the run's iceoryx2 services, then for each sensor frame `k`
//! runs `Controller::step` and publishes torque frame `k` (and the diagnostics of the tick).
//! Sequence numbers are checked here too: a duplicated or older frame is counted and not
//! answered (the simulator already has, or has given up on, that answer), a gap is counted and
//! the newest frame is answered. If the simulator goes quiet for longer than the peer timeout
//! the process exits with status 2 and says so, instead of waiting forever.

use crate::transport::{Command, ControllerPorts, SeqChecker, SeqStatus, poll_until};
use anyhow::{Context, Result};
use clap::Parser;
use exo_control::{Config, Controller};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// The host controller process of `exo sim`.
#[derive(Clone, Debug, Parser)]
#[command(name = "exo-controller", version, about)]
pub struct Args {
    /// The run prefix of the iceoryx2 services (given by `exo sim`).
    #[arg(long)]
    pub run_id: String,
    /// Subject profile (TOML); the seed defaults without one.
    #[arg(long)]
    pub profile: Option<PathBuf>,
    /// How long the simulator may stay silent before it is declared gone, ms.
    #[arg(long, default_value_t = 1000)]
    pub peer_timeout_ms: u64,
    /// How long to wait for the simulator's services and first frame, ms.
    #[arg(long, default_value_t = 10_000)]
    pub startup_timeout_ms: u64,
}

/// Exit status when the simulator disappeared.
const EXIT_PEER_GONE: u8 = 2;

/// Parses the command line and runs the controller process.
pub fn main() -> ExitCode {
    main_with(&Args::parse())
}

/// Runs the controller process with parsed arguments; prints errors.
pub fn main_with(args: &Args) -> ExitCode {
    match run(args) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("exo-controller: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: &Args) -> Result<ExitCode> {
    let config = match &args.profile {
        Some(path) => exo_profile::load(path)?,
        None => Config::default(),
    };
    let mut controller = Controller::new(&config)
        .map_err(|e| anyhow::anyhow!("the profile's configuration is invalid: {e}"))?;
    let ports = ControllerPorts::open(&args.run_id, Duration::from_millis(args.startup_timeout_ms))
        .context("connecting to the simulator")?;

    let mut seq = SeqChecker::default();
    let mut first = true;
    loop {
        let timeout = if first {
            Duration::from_millis(args.startup_timeout_ms)
        } else {
            Duration::from_millis(args.peer_timeout_ms)
        };
        let deadline = Instant::now() + timeout;
        let mut stop = false;
        let frame = poll_until(deadline, || {
            if ports.try_command()? == Some(Command::Stop) {
                stop = true;
                return Ok(Some(None));
            }
            Ok(ports.try_sensor()?.map(Some))
        })?;
        if stop {
            report(&seq);
            return Ok(ExitCode::SUCCESS);
        }
        let Some(Some(mut frame)) = frame else {
            eprintln!(
                "exo-controller: no sensor frame from the simulator for {timeout:?} \
                 (last seq {:?}): the simulator is gone or hung; exiting",
                seq.last()
            );
            report(&seq);
            return Ok(ExitCode::from(EXIT_PEER_GONE));
        };
        first = false;
        // Behind (realtime, a busy machine): answer only the newest frame; the skipped ones
        // show as a sequence gap. In lockstep there is never more than one frame waiting.
        while let Some(newer) = ports.try_sensor()? {
            frame = newer;
        }
        match seq.check(frame.seq) {
            SeqStatus::InOrder | SeqStatus::Gap { .. } => {
                let torque = controller.step(&frame);
                ports.send(&torque, controller.diagnostics())?;
            }
            // Already answered or given up on by the simulator: answering again would only
            // put a second frame with an old seq in its queue.
            SeqStatus::Duplicate | SeqStatus::OutOfOrder => {}
        }
    }
}

fn report(seq: &SeqChecker) {
    if seq.lost + seq.duplicates + seq.out_of_order > 0 {
        eprintln!(
            "exo-controller: sensor frames lost {}, duplicated {}, out of order {}",
            seq.lost, seq.duplicates, seq.out_of_order
        );
    }
}
