//! The one error type of `odocab-runtime`.

use thiserror::Error;

/// What the runtime can fail on.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum RuntimeError {
    /// A procedure file or description is malformed, or does not compile.
    #[error("procedure {0}")]
    Procedure(String),
    /// No shipped procedure has that name.
    #[error("no procedure named {0:?} (odocab sim --list-procedures lists them)")]
    UnknownProcedure(String),
    /// The executor's period must be a positive span of time.
    #[error("executor period must be positive, got {period_ns} ns")]
    InvalidPeriod {
        /// The period that was given, in nanoseconds.
        period_ns: i64,
    },
    /// The miss policy's count of consecutive missed slots must be at least one.
    #[error("miss policy: fatal_after must be at least 1 missed slot, got 0")]
    InvalidMissPolicy,
    /// A latency histogram could not be made with the requested bounds.
    #[error("latency histogram bounds")]
    Histogram(#[from] hdrhistogram::CreationError),
    /// The monotonic clock cannot be read (a kernel without `CLOCK_MONOTONIC`).
    #[error("monotonic clock unavailable")]
    Clock(#[source] nix::errno::Errno),
}

/// Result alias of this crate.
pub type Result<T, E = RuntimeError> = std::result::Result<T, E>;
