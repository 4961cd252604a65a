//! # odocab-eval

//! How well the estimators do against the simulator's ground truth:

//! - [`calibration_drive`]: the odometry calibration a lab makes before its test
//!   runs (straight runs between surveyed marks), on the simulated vehicle.
//! - [`bench_run`]: a simulated test run recorded as a lab records one (frames, and a
//!   tracked point's truth at its own rate), for `odocab bench-data run`.
//! - [`registry`]: every estimator, each behind `odocab_filter::Estimator`; adding one
//!   is one line.
//! - [`runner`]: an [`Experiment`](runner::Experiment) (vehicle, simulator settings, wheel law, scenario,
//!   the estimators' calibration)
//!   run once, observed frame by frame, or Monte-Carlo over seeds on a few threads with
//!   results independent of the thread count.
//! - [`end_error`]: the seed's measure, estimate minus truth at the end of a run.
//! - [`metrics`]: ATE, RPE per distance and NEES of each run, sampled at 10 Hz, and
//!   the NEES test over runs (the interval of its expectation from the runs' spread
//!   against a tolerance band).
//! - [`tracks`]: every estimator's [`Track`](metrics::Track) sampled at the same truth
//!   instants, a delayed estimator's (`ekf-smoother`) matched when it settles them.
//! - [`stats`] and [`report`]: medians and 95th percentiles over runs.
//! - [`mismatch`]: grids of simulated vehicles that differ from what the estimators
//!   were told, for mismatch campaigns; [`pooled`]: the NEES test pooled over the
//!   scenarios of a cell.
//! - [`run_serde`]: a run's result written to a shard file and read back exactly;
//!   [`error`]: the one error type.
//!
//! ```
//! use odocab_eval::runner::Experiment;
//! use odocab_filter::Calibration;
//! use odocab_model::{Vehicle, WheelLaw};
//! use odocab_sim::{scenario, SimSettings};
//!
//! // One run of `straight50` on a quiet simulator, the estimators told the nominal Cycab.
//! let cycab = Vehicle::cycab();
//! let settings = SimSettings::quiet();
//! let nominal = Calibration::nominal(&cycab);
//! let experiment = Experiment {
//!     vehicle: &cycab,
//!     calibration: &nominal,
//!     settings: &settings,
//!     law: WheelLaw::Separate,
//!     scenario: scenario("straight50")?,
//! };
//! let result = experiment.run(&experiment.script()?, 1)?;
//! // 50 m driven, and every registered estimator measured at the end.
//! assert!((result.distance_m - 50.0).abs() < 1.0, "{}", result.distance_m);
//! assert_eq!(result.end_errors.len(), result.metrics.len());
//! let (name, odometry) = &result.end_errors[0];
//! assert_eq!(*name, "odometry");
//! assert!(odometry.x_m.abs() < 1.0 && odometry.y_m.abs() < 1.0, "{odometry:?}");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod bench_run;
pub mod calibration_drive;
pub mod end_error;
pub mod error;
pub mod metrics;
pub mod mismatch;
pub mod pooled;
pub mod registry;
pub mod report;
pub mod run_serde;
pub mod runner;
pub mod stats;
pub mod tracks;
