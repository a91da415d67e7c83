//! `exo design …`.

use std::process::ExitCode;

/// The design subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum Command {
    /// Least-squares identification (seed 000 eq (2)–(8)).
    Identify {
        /// CSV file with columns t, angle, torque.
        data: String,
    },
}

/// Runs `exo design …`.
pub fn run(_cmd: Command) -> anyhow::Result<ExitCode> {
    anyhow::bail!("design tools are not built yet")
}
