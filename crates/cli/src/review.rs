//! `exo review FILE.mcap [B.mcap]`.

use std::process::ExitCode;

/// Arguments of `exo review`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Log file.
    pub file: String,
}

/// Runs `exo review`.
pub fn run(_args: Args) -> anyhow::Result<ExitCode> {
    anyhow::bail!("review is not built yet")
}
