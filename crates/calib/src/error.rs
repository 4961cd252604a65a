//! The one error type of `odocab-calib`.

use odocab_filter::FilterError;
use odocab_model::ModelError;
use thiserror::Error;

/// What a calibration refuses.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum CalibError {
    /// No runs, or a run with fewer than two frames.
    #[error("{0}")]
    NotEnoughData(String),
    /// A surveyed coordinate or a setting that is NaN, infinite or out of range.
    #[error("{what} must be {expected}, got {value}")]
    Invalid {
        /// Which quantity.
        what: &'static str,
        /// The accepted range.
        expected: &'static str,
        /// The value given.
        value: f64,
    },
    /// The runs cannot separate the parameters (e.g. only closed loops, which hide the
    /// distance scale).
    #[error("the runs do not determine the {0}: add straight runs between surveyed marks")]
    Undetermined(&'static str),
    /// A run's frame refused by the dead reckoning (time backwards, counter out of range).
    #[error("run {run}, frame {frame}")]
    Frame {
        /// Index of the run.
        run: usize,
        /// Index of the frame in the run.
        frame: usize,
        /// Why.
        source: FilterError,
    },
    /// A calibration file that cannot be read as one (the message says where).
    #[error("{0}")]
    File(String),
    /// The calibrated vehicle is not a valid vehicle.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The calibrated vehicle could not be made into an estimator's calibration.
    #[error(transparent)]
    Filter(#[from] FilterError),
    /// A worker thread of a parallel computation panicked: its share of the results is
    /// missing, so there is no result (`parallel.rs`).
    #[error("a worker thread of the {what} panicked (a bug): {message}")]
    WorkerPanicked {
        /// What was being computed.
        what: &'static str,
        /// The panic's message.
        message: String,
    },
}

/// Result alias of this crate.
pub type Result<T, E = CalibError> = std::result::Result<T, E>;
