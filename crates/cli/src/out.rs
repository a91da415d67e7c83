//! Standard output that can fail: every `exo` command prints through [`outln!`] / [`out!`],
//! which return an error (tagged [`Status::Output`]) instead of panicking like `println!` when
//! stdout is closed or full. `main` turns a broken pipe into a quiet exit 141 and a full disk
//! into a printed error with status 4.

use crate::exit::{Status, StatusExt};
use std::io::Write;

/// Writes formatted text to stdout.
pub fn write(args: std::fmt::Arguments<'_>) -> anyhow::Result<()> {
    std::io::stdout()
        .lock()
        .write_fmt(args)
        .map_err(|e| anyhow::Error::new(e).context("cannot write to standard output"))
        .status(Status::Output)
}

/// Flushes stdout (at the end of a command: a full disk shows here at the latest).
pub fn flush() -> anyhow::Result<()> {
    std::io::stdout()
        .lock()
        .flush()
        .map_err(|e| anyhow::Error::new(e).context("cannot write to standard output"))
        .status(Status::Output)
}

/// `println!` that returns from the calling function with an error when stdout fails.
macro_rules! outln {
    () => { $crate::out::write(format_args!("\n"))? };
    ($($t:tt)*) => { $crate::out::write(format_args!("{}\n", format_args!($($t)*)))? };
}

/// `print!` that returns from the calling function with an error when stdout fails.
macro_rules! out {
    ($($t:tt)*) => { $crate::out::write(format_args!($($t)*))? };
}

pub(crate) use {out, outln};
