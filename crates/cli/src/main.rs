//! `exo`: the project's command line. Each subcommand lives in its own module and only parses
//! arguments and prints; the work is done by the library crates. Exit statuses follow one
//! table (docs/exit-codes.md, [`exit::Status`]); output goes through [`out`], which never
//! panics on a closed or full stdout.

use clap::{Parser, Subcommand};
use std::process::ExitCode;

mod design;
mod exit;
mod export;
mod faults;
mod live;
mod normative;
mod out;
mod output;
mod plot;
mod pool;
mod progress;
mod record;
mod review;
mod sim;
mod sweep;
mod tune;

/// exo: an open-source control stack for powered lower-limb exoskeletons.
#[derive(Debug, Parser)]
#[command(name = "exo", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run a simulated scenario in lockstep with the host controller process.
    Sim(sim::Args),
    /// Fault-injection campaign: every fault kind at three levels on each scenario, each an
    /// `exo sim --fault` process, measured from the logs (docs/reliability.md).
    Faults(faults::Args),
    /// Parameter sweep: a grid of `--param PATH=START:STOP:N` × seeds, each trial an `exo sim`
    /// process with its log and row, resumable, gathered into a table and plots
    /// (docs/tuning.md).
    Sweep(sweep::Args),
    /// Auto-tuning: the parameters that minimise the wearer's effort, with argmin (Brent or
    /// Nelder–Mead), the profile's rules and the safety monitor as constraints (docs/tuning.md).
    Tune(tune::Args),
    /// Record a board's telemetry (the exo link on a serial port) into an MCAP log.
    Record(record::Args),
    /// Review one MCAP log, or compare two.
    Review(review::Args),
    /// Plot a log (or two, assisted vs unassisted) as PNG, SVG or HTML.
    Plot(plot::Args),
    /// Export a log's channels as CSV or Parquet tables, one per channel.
    Export(export::Args),
    /// Off-line design: identification, LQ and Kalman gains, filters, stability, calibration.
    #[command(subcommand)]
    Design(design::Command),
}

fn main() -> ExitCode {
    // First thing: from here on SIGINT/SIGTERM only set a flag that a run checks every tick
    // (and at every stage before its loop), so a signal at any moment ends the run with a
    // finalised log and no orphan controller. The controller process keeps iceoryx2's own
    // handling (it is stopped by the simulator's command).
    let controller_mode = std::env::args().any(|a| a == "--controller-process");
    if !controller_mode {
        exo_sim::signals::install();
    }
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        // Help and version go to stdout through `out` (a closed or full stdout is handled
        // like any other output); usage errors to stderr with clap's status, 2.
        Err(e) if !e.use_stderr() => {
            return match out::write(format_args!("{e}")).and_then(|()| out::flush()) {
                Ok(()) => exit::Status::Success.into(),
                Err(err) => exit::report(&err).into(),
            };
        }
        Err(e) => {
            eprint!("{e}");
            return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2));
        }
    };
    let result = match cli.command {
        Command::Sim(args) => sim::run(args),
        Command::Faults(args) => faults::run(args),
        Command::Sweep(args) => sweep::run(args),
        Command::Tune(args) => tune::run(args),
        Command::Record(args) => record::run(args),
        Command::Review(args) => review::run(args),
        Command::Plot(args) => plot::run(args),
        Command::Export(args) => export::run(args),
        Command::Design(cmd) => design::run(cmd),
    };
    match result.and_then(|code| out::flush().map(|()| code)) {
        Ok(code) => code,
        Err(e) => exit::report(&e).into(),
    }
}
