//! # odocab-calib
//!
//! Calibrations made on a desk from recorded data, whose results an estimator is given
//! through its [`Calibration`](odocab_filter::Calibration):
//!
//! - [`odometry`]: the wheels' effective rolling radii (a common scale and a left/right
//!   difference) fitted by Gauss-Newton to runs whose end points were surveyed, with the
//!   fit's covariance; straight runs between marks determine both.
//!
//! - [`odometry_fit`]: `odocab calibrate odometry`'s robust fit of every odometry
//!   parameter (radii or speed scales, tracks, steering gain and offset, k, the tracked
//!   point's offset, the truth's clock offset) to recorded runs with a truth, with the
//!   observability test that refuses what the runs do not determine, the noise
//!   constants, and [`umbmark`](mod@umbmark)'s squares; [`plot`] draws them as SVG.
//!
//! - [`gyro`]: the gyro's characteristic from rate-table runs: the seed's chain (fit,
//!   far points replaced, refit) and, beyond it, robust fits, the linear range,
//!   nonlinearity, asymmetry and the mounting tilt; [`allan`]: the overlapping Allan
//!   deviation of a static recording and its noise figures (`docs/gyro.md`).
//!
//! The derivations, with this code's symbols, are in `docs/estimation.md` ("Odometry
//! calibration", "Odometry calibration from recorded runs").

pub mod allan;
pub mod error;
pub mod file;
pub mod gyro;
pub mod odometry;
pub mod odometry_fit;
mod parallel;
pub mod plot;
pub mod umbmark;

pub use error::{CalibError, Result};
pub use file::CalibrationFile;
pub use odometry::{fit_odometry, OdometryFit, SurveyedRun, DEFAULT_SCALE_DRIFT};
pub use odometry_fit::{
    calibrate_odometry, EndError, HoldOut, OdometryCalibration, OdometryFitSettings,
    ParameterEstimate, RefusedParameter, ResidualSample, RobustLoss, RunReport, RunTrack,
};
pub use umbmark::{umbmark, Direction, Umbmark, UmbmarkReturn};
