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
//! - [`file`]: the calibration file (TOML, one section per sensor), read, written and
//!   applied to a `Calibration`; [`error`]: the one error type.
//!
//! The derivations, with this code's symbols, are in `docs/estimation.md` ("Odometry
//! calibration", "Odometry calibration from recorded runs").
//!
//! ```
//! use odocab_calib::{umbmark, Direction, UmbmarkReturn};
//!
//! // UMBmark (Borenstein): 4 m squares both ways, every return exactly home: the
//! // odometry has no systematic error, the wheels' ratio and the track are as told.
//! let home = |direction| UmbmarkReturn { direction, error_m: [0.0, 0.0] };
//! let u = umbmark(4.0, 0.65, &[home(Direction::Cw), home(Direction::Ccw)])?;
//! assert_eq!(u.e_max_syst_m, 0.0);
//! assert!((u.e_d - 1.0).abs() < 1e-12 && (u.e_b - 1.0).abs() < 1e-12);
//! # Ok::<(), odocab_calib::CalibError>(())
//! ```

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
