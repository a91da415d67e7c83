//! The one error type of exo-design: every bad input is named with what was wrong and where,
//! so the `exo design` command line can print it as it is.

use std::path::PathBuf;

/// Why a design computation could not be done.
#[derive(Debug, thiserror::Error)]
pub enum DesignError {
    /// A file could not be read.
    #[error("cannot read {path}: {source}")]
    Read {
        /// The file's path.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A model file is malformed (syntax, a missing or unknown key).
    #[error("model {origin}: {message}")]
    Model {
        /// Where the model came from (a path or `<string>`).
        origin: String,
        /// What is wrong, with line and column where the parser gives them.
        message: String,
    },
    /// Matrix dimensions do not fit together.
    #[error("dimension mismatch: {0}")]
    Dimension(String),
    /// A value is NaN or infinite.
    #[error("non-finite value: {0}")]
    NonFinite(String),
    /// A weight or covariance matrix is not symmetric, or not (semi-)definite as required.
    #[error("bad weight matrix: {0}")]
    Weight(String),
    /// No feedback can stabilise the pair (A, B) (or, for an observer, (A, C) is not detectable).
    #[error("{0}")]
    Unstabilisable(String),
    /// The Riccati solver did not converge to a stabilising solution.
    #[error("Riccati equation has no stabilising solution: {0}")]
    NoSolution(String),
    /// A filter specification is out of range.
    #[error("bad filter specification: {0}")]
    Filter(String),
    /// Measured data (CSV or log) are malformed or unusable.
    #[error("{origin}: {message}")]
    Data {
        /// Where the data came from.
        origin: String,
        /// What is wrong.
        message: String,
    },
    /// A parameter of an analysis is out of range.
    #[error("bad parameter: {0}")]
    Parameter(String),
}

/// Result alias of exo-design.
pub type Result<T> = std::result::Result<T, DesignError>;
