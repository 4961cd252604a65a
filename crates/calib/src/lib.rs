//! # odocab-calib
//!
//! Calibrations made on a desk from recorded data, whose results an estimator is given
//! through its [`Calibration`](odocab_filter::Calibration):
//!
//! - [`odometry`]: the wheels' effective rolling radii (a common scale and a left/right
//!   difference) fitted by Gauss-Newton to runs whose end points were surveyed, with the
//!   fit's covariance; straight runs between marks determine both.
//!
//! The derivation, with this code's symbols, is in `docs/estimation.md` ("Odometry
//! calibration").

pub mod error;
pub mod odometry;

pub use error::{CalibError, Result};
pub use odometry::{fit_odometry, OdometryFit, SurveyedRun, DEFAULT_SCALE_DRIFT};
