//! # odocab-jobs
//!
//! The jobs behind odocab's commands. Each takes checked settings (plain values, no
//! flags), reads and writes its files through `odocab_log`, runs the libraries
//! (`odocab_eval`, `odocab_calib`, `odocab_runtime`) and returns a [`Report`](report::Report): one typed
//! value that the binary renders as the table or the JSON document.
//!
//! - [`replay`]: a recording's (or a CSV run's) estimators built again, fed its
//!   frames, compared with its estimates bit for bit and with its truth.
//! - [`campaign`]: Monte-Carlo campaigns (`scenario`): scenarios × seeds, mismatch
//!   grids, shards written and merged into the one report, each run recorded.
//! - [`sim`]: the onboard runtime on the simulated vehicle, headless, and what the
//!   dashboard's run starts from.
//! - [`record`]: a recording's header and start, the runtime's tap attached.
//! - [`calibrate`]: the gyro's characteristic from rate-table runs, the odometry from
//!   recorded runs; [`allan`]: the gyro's noise from a static recording.
//! - [`bench_data`]: the bench's files and logged test runs from the simulator.
//! - [`kinematics`]: the model's answer for one drive command; [`procedure`]: the
//!   procedures' automata checked or drawn.
//! - [`vehicle`], [`files`]: the vehicle, simulator settings and calibration files
//!   read and checked, the files the jobs share.
//! - [`error`]: the one error type, [`JobsError`](error::JobsError), each message its
//!   own part and its cause the source.
//! - [`report`]: the [`Report`] trait; [`progress`]: how a long job tells its progress.
//!
//! ```
//! use odocab_jobs::kinematics::{run, Settings};
//! use odocab_jobs::report::{write, Report};
//! use odocab_model::WheelLaw;
//!
//! // The Cycab at 2 m/s, steering 10° left: the report's JSON document.
//! let settings = Settings {
//!     config: None,
//!     speed: 2.0,
//!     steer: 10f64.to_radians(),
//!     wheel_law: WheelLaw::Separate,
//! };
//! let report = run(&settings).expect("a command the Cycab can drive");
//! let mut json = Vec::new();
//! write(&report, true, &mut json).expect("written");
//! let doc: serde_json::Value = serde_json::from_slice(&json).expect("JSON");
//! assert!(doc["yaw_rate_rad_s"].as_f64().expect("a yaw rate") > 0.0);
//! ```

pub mod allan;
pub mod bench_data;
pub mod calibrate;
pub mod campaign;
pub mod error;
pub mod files;
pub mod kinematics;
pub mod procedure;
pub mod progress;
pub mod record;
pub mod replay;
pub mod report;
pub mod sim;
pub mod vehicle;
