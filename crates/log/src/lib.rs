//! # odocab-log
//!
//! Recorded data on disk, read and written streaming, every bad row refused with its
//! file and line:
//!
//! - [`run_csv`]: a vehicle's recorded run (wheel encoders or speeds, steering, gyro,
//!   compass, and the truth of a tracked point, in the same file or its own) in the
//!   native CSV columns or in a foreign file's columns through a TOML mapping, into an
//!   [`odocab_model::run::RecordedRun`]; and the native writer.
//! - [`can`]: candump logs decoded through a DBC file, as runs through a CAN mapping;
//!   a vehicle's sensor and actuator frames for a CAN backend.
//! - [`bench_csv`]: the gyro bench's files (rate-table runs, static recordings).
//! - [`recording`]: MCAP recordings of live runs (raw frames, commands, estimates,
//!   events, configuration), written without blocking the loop and read back exactly.
//! - [`foxglove_msgs`]: odocab's values on Foxglove's standard schemas.
//! - [`tum`]: planar trajectories in the TUM format, for evo (`evo_ape tum`).
//!
//! Formats, with examples: `docs/formats.md`.

pub mod bench_csv;
pub mod can;
pub mod error;
pub mod foxglove_msgs;
pub mod recording;
pub mod run_csv;
pub mod tum;

pub use error::{LogError, Result};
