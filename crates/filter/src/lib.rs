//! # odocab-filter
//!
//! Localization estimators, all behind one [`Estimator`] trait so that the scenario
//! runner, replay and the onboard runtime treat them alike. Each reads only what a real
//! vehicle gives ([`SensorFrame`](odocab_model::SensorFrame), the drive command in force)
//! plus a calibration; never a simulator's truth.
//!
//! - [`odometry`]: `odometry`, the seed's rear-encoder odometry (digest §6), and
//!   [`WheelDeadReckoning`] on every encoder (what the odometry calibration replays).
//! - [`seed_ekf`]: `seed-ekf`, the seed's filter exactly as written (digest §7), flaw
//!   included: the gyro corrects a rate that nothing couples to the heading.
//! - [`model_ekf`]: `model-ekf`, the seed's second design: kinematic-model prediction
//!   from the commands, odometry as the measurement.
//! - [`ekf`]: `ekf`, the project's best online estimator: heading propagated with
//!   the gyro, bias, odometry scale and yaw bias in the state, standstill detection,
//!   gyro saturation and dropout handled, gated odometry, optional compass.
//! - [`ekf_smoother`]: `ekf-smoother`, `ekf` smoothed backward over a fixed lag
//!   ([`smoother`], Rauch–Tung–Striebel in blocks), for campaigns and replayed logs.
//! - [`calibration`]: what an estimator is told (geometry, gyro characteristic, priors).
//!
//! The EKF core the filters are built on (equations in `docs/estimation.md`):
//!
//! - [`gaussian`]: [`Gaussian`], the belief (x, P) as one `Copy` value.
//! - [`kalman`]: [`ExtendedKalman`], predict with f(x, u), F, Q; Joseph-form update returning an
//!   [`UpdateOutcome`]; per-filter [`UpdateCounts`]. Sizes are const generics; no
//!   allocation per step.
//! - [`measurement`]: the [`Measurement`] trait (h, H, R, its own angle-wrapping
//!   innovation, its gate) and [`LinearMeasurement`].
//! - [`gate`]: the chi-square Mahalanobis [`Gate`] and chi-square quantiles.
//!
//! ```
//! use odocab_filter::{Estimator, OdometryEstimator};
//! use odocab_model::{DriveCommand, Pose2, SensorFrame, Time, Vehicle, WheelId};
//!
//! // The seed's odometry on the Cycab: both rear encoders count 10 per 2 ms frame,
//! // the steering straight.
//! let cycab = Vehicle::cycab();
//! let mut odometry = OdometryEstimator::new(&cycab, Pose2::default())?;
//! let frame = |k: u64| SensorFrame {
//!     time: Time::from_nanos(k as i64 * 2_000_000),
//!     encoders: cycab.per_wheel(|w| w.has_encoder.then_some(1000 + 10 * k)),
//!     steer_rad: 0.0,
//!     gyro_v: 2.5,
//!     compass_rad: None,
//!     battery_v: 48.0,
//!     fix: None,
//! };
//! for k in 0..=50 {
//!     odometry.update(&frame(k), &DriveCommand::default())?;
//! }
//! // 500 counts of each rear wheel, straight ahead: x is their travel, y stays 0.
//! let rear = cycab.wheel(WheelId::RearLeft).expect("a rear wheel");
//! let travel = 500.0 * cycab.encoder().rad_per_count() * rear.radius_m;
//! let pose = odometry.estimate().pose;
//! assert!((pose.x - travel).abs() < 1e-9, "{} against {travel}", pose.x);
//! assert!(pose.y.abs() < 1e-12 && pose.theta.abs() < 1e-12);
//! # Ok::<(), odocab_filter::FilterError>(())
//! ```

pub mod calibration;
pub mod ekf;
pub mod ekf_smoother;
pub mod error;
pub mod estimator;
pub mod gate;
pub mod gaussian;
pub mod gyro_datasheet;
mod input;
pub mod kalman;
pub mod linearized;
pub mod measurement;
pub mod model_ekf;
pub mod odometry;
pub mod seed_ekf;
pub mod smoother;

pub use calibration::{
    with_wheel_radii, Calibration, FixPrior, GyroNoise, OdometryNoise, StartPrior,
    SteerCalibration, GYRO_SAMPLE_HZ,
};
pub use ekf::{Ekf, EkfDiagnostics, EkfSettings, NoiseLearning, Prediction};
pub use ekf_smoother::EkfSmoother;
pub use error::FilterError;
pub use estimator::{Estimate, Estimator, FixGateCounts};
pub use gate::{chi_square_cdf, chi_square_quantile, Gate};
pub use gaussian::Gaussian;
pub use gyro_datasheet::{GyroDatasheet, SEED_GYRO_DATASHEET};
pub use kalman::{joseph, ExtendedKalman, Failure, UpdateCounts, UpdateOutcome};
pub use linearized::Linearized;
pub use measurement::{wrapped_difference, LinearMeasurement, Measurement};
pub use model_ekf::{ModelEkf, ModelNoise};
pub use odometry::{OdometryEstimator, WheelDeadReckoning};
pub use seed_ekf::{SeedEkf, SeedNoise};
pub use smoother::{FixedLag, Stage};
