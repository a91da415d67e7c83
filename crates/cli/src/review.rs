//! `exo review FILE.mcap [B.mcap] [--json] [--strict]`: the review of one run, or two side by
//! side. The metrics are computed by `exo_log::review`; this module reads, prints and chooses
//! the exit code.
//!
//! Exit statuses (docs/exit-codes.md): 0 when every file was reviewed (an incomplete file is
//! reviewed as far as it could be read, with a warning on stderr); 3 when a file could not be
//! opened or had no readable message; 5 with `--strict` when a file was incomplete (the review
//! is still printed).

use crate::exit::{Status, StatusExt};
use crate::out::{out, outln};
use anyhow::{Context, anyhow};
use exo_log::review::{self, Review};
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `exo review`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Log file to review; with a second file, the two runs are compared (B relative to A).
    #[arg(value_name = "FILE.mcap", num_args = 1..=2, required = true)]
    pub files: Vec<PathBuf>,
    /// Print JSON instead of text (one review, or `{a, b, differences, warnings}` for two files).
    #[arg(long)]
    pub json: bool,
    /// Exit with status 5 if a log is truncated or damaged (the review is printed anyway).
    #[arg(long)]
    pub strict: bool,
    /// Print the run's figures beside normative human data instead (docs/validation.md).
    #[arg(long)]
    pub normative: bool,
    /// With --normative: start of the steady-state window, s (default 5 s or a quarter of the run).
    #[arg(long, requires = "normative", value_name = "S")]
    pub from: Option<f64>,
}

/// Reviews one file, streaming it (`review::review_file`: memory flat with its length).
fn load(path: &std::path::Path) -> anyhow::Result<Review> {
    let mut r =
        review::review_file(path).with_context(|| format!("cannot review {}", path.display()))?;
    if let Some(why) = &r.truncated {
        eprintln!(
            "exo review: warning: {} is incomplete; reviewing what was readable: {why}",
            path.display()
        );
    }
    if r.messages.total() == 0 {
        return Err(anyhow!(
            "{}: no readable message, nothing to review{}",
            path.display(),
            r.truncated
                .as_ref()
                .map(|t| format!(" ({t})"))
                .unwrap_or_default()
        ))
        .status(Status::BadInput);
    }
    for gap in &r.gaps {
        eprintln!("exo review: warning: {}: {gap}", path.display());
    }
    r.file = Some(path.display().to_string());
    Ok(r)
}

/// Runs `exo review`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    if args.normative {
        return crate::normative::run(&args.files, args.from, args.json);
    }
    let reviews = args
        .files
        .iter()
        .map(|p| load(p))
        .collect::<anyhow::Result<Vec<Review>>>()?;
    let incomplete = reviews.iter().any(|r| r.truncated.is_some());
    match reviews.as_slice() {
        [one] => {
            if args.json {
                outln!("{}", serde_json::to_string_pretty(one)?);
            } else {
                out!("{one}");
            }
        }
        [a, b] => {
            let c = review::compare(a, b);
            for w in &c.warnings {
                eprintln!("exo review: warning: {w}");
            }
            if args.json {
                outln!("{}", serde_json::to_string_pretty(&c)?);
            } else {
                outln!("A = {}", args.files[0].display());
                outln!("B = {}", args.files[1].display());
                outln!();
                out!("{c}");
            }
        }
        _ => {
            return Err(crate::exit::usage(
                "give one log to review or two to compare",
            ));
        }
    }
    Ok(if args.strict && incomplete {
        Status::Incomplete
    } else {
        Status::Success
    }
    .into())
}
