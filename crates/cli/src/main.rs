//! `exo`: the project's command line. Each subcommand lives in its own module and only parses
//! arguments and prints; the work is done by the library crates.

use clap::{Parser, Subcommand};
use std::process::ExitCode;

mod design;
mod export;
mod live;
mod plot;
mod review;
mod sim;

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
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Sim(args) => sim::run(args),
        Command::Review(args) => review::run(args),
        Command::Plot(args) => plot::run(args),
        Command::Export(args) => export::run(args),
        Command::Design(cmd) => design::run(cmd),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("exo: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
