//! The one error type of `odocab-filter`.

use odocab_model::{ModelError, Time};
use thiserror::Error;

/// What an estimator refuses.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum FilterError {
    /// A frame older than the one before it.
    #[error("time went backwards: frame at {now:?} after one at {previous:?}")]
    TimeBackwards {
        /// The previous frame's time.
        previous: Time,
        /// This frame's time.
        now: Time,
    },
    /// The vehicle model refused an input (NaN, a counter out of range…).
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A filter input or result holds a NaN or an infinity.
    #[error("{what} is not finite (NaN or infinite entry)")]
    NonFinite {
        /// Which quantity: "predicted state", "process noise Q"…
        what: &'static str,
    },
    /// A covariance matrix that is not symmetric positive semi-definite.
    #[error("covariance refused: {reason}")]
    InvalidCovariance {
        /// What is wrong with it.
        reason: &'static str,
    },
    /// A gate setting out of its range.
    #[error("gate {what} must be {expected}, got {value}")]
    InvalidGate {
        /// "probability", "threshold" or "degrees of freedom".
        what: &'static str,
        /// The accepted range.
        expected: &'static str,
        /// The value given.
        value: f64,
    },
    /// A setting out of its range (a smoother's lag…).
    #[error("{what} must be {expected}, got {value}")]
    InvalidSetting {
        /// Which setting.
        what: &'static str,
        /// The accepted range.
        expected: &'static str,
        /// The value given.
        value: f64,
    },
    /// A component index beyond the vector's size (e.g. an angle index).
    #[error("component index {index} out of range for a vector of size {size}")]
    IndexOutOfRange {
        /// The index given.
        index: usize,
        /// The vector's size.
        size: usize,
    },
}
