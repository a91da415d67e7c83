//! `exo review --normative LOG [--from S] [--json]`: a simulated run's figures beside normative
//! human data, with their sources. The figures are computed by `exo_log::normative`
//! (docs/validation.md gives the bands); this module reads, prints and picks the exit status.
//!
//! Exit statuses (docs/exit-codes.md): 0 when the figures were printed (a figure outside its
//! band is a finding, not an error); 2 with two logs or a `--from` that is not a finite,
//! non-negative time; 3 when the log cannot be read, has no `/truth` channel (not a simulated
//! run) or no usable `total_mass_kg`, or the window is empty.

use crate::exit::{Status, StatusExt, usage};
use crate::out::{out, outln};
use anyhow::Context;
use std::path::Path;
use std::process::ExitCode;

/// Prints the normative figures of one log.
pub fn run(
    files: &[std::path::PathBuf],
    from: Option<f64>,
    json: bool,
) -> anyhow::Result<ExitCode> {
    let [path] = files else {
        return Err(usage("--normative reviews one log"));
    };
    if let Some(f) = from
        && !(f.is_finite() && f >= 0.0)
    {
        return Err(usage(format!("--from {f}: a time ≥ 0 s")));
    }
    let figures = load(path, from)?;
    if json {
        outln!("{}", serde_json::to_string_pretty(&figures)?);
    } else {
        out!("{figures}");
    }
    Ok(Status::Success.into())
}

fn load(path: &Path, from: Option<f64>) -> anyhow::Result<exo_log::normative::Normative> {
    let log = exo_log::read(path).with_context(|| format!("cannot review {}", path.display()))?;
    if let Some(why) = &log.truncated {
        eprintln!(
            "exo review: warning: {} is incomplete; the figures cover what was readable: {why}",
            path.display()
        );
    }
    exo_log::normative::figures(&log, from)
        .with_context(|| format!("{}: no normative figures", path.display()))
        .status(Status::BadInput)
}
