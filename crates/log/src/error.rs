//! The one error type of the crate.

use std::path::PathBuf;

/// What can go wrong writing or reading a log.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// The file could not be created, written or read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The log file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The MCAP library refused a record.
    #[error("{context}: {source}")]
    Mcap {
        /// What was being done.
        context: String,
        /// The MCAP library's error.
        source: mcap::McapError,
    },
    /// The run metadata cannot be written (a reserved key in `extra`).
    #[error("run metadata: {0}")]
    Metadata(String),
    /// Nothing in the file could be read as an exo log.
    #[error("{reason}")]
    Unreadable {
        /// Why, in words a user can act on.
        reason: String,
    },
    /// The logger thread stopped writing: the first error and how many messages it could not
    /// write after it. The file was still finalised as far as possible.
    #[error("log writer failed: {first} ({unwritten} messages not written)")]
    WriteFailed {
        /// The first error, as text.
        first: String,
        /// Messages received after the failure and not written.
        unwritten: u64,
    },
}
