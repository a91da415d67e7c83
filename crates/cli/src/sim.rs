//! `exo sim SCENARIO`.

use std::process::ExitCode;

/// Arguments of `exo sim`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario name.
    pub scenario: String,
}

/// Runs `exo sim`.
pub fn run(_args: Args) -> anyhow::Result<ExitCode> {
    anyhow::bail!("the simulator is not built yet")
}
