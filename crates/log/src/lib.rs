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
//!
//! ```
//! use odocab_log::bench_csv::{
//!     read_rate_table_from, write_rate_table, BenchHeader, RateTableSample,
//! };
//! use std::path::Path;
//!
//! // A rate-table run whose 16-bit encoder counter wraps, written and read back.
//! let header = BenchHeader { counter_bits: Some(16), ..BenchHeader::default() };
//! let samples: Vec<RateTableSample> = (0..4u64)
//!     .map(|i| RateTableSample {
//!         time_s: i as f64 * 0.002,
//!         encoder_count: (65_530 + 5 * i) % 65_536,
//!         voltage_v: 2.5,
//!     })
//!     .collect();
//! let mut file = Vec::new();
//! write_rate_table(&mut file, &header, &samples)?;
//! let run = read_rate_table_from(file.as_slice(), Path::new("table.csv"))?;
//! assert_eq!(run.counts, [0, 5, 10, 15]); // unwrapped across 65 535 → 0
//! assert_eq!(run.header, header);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod bench_csv;
pub mod can;
pub mod error;
pub mod foxglove_msgs;
pub mod recording;
pub mod run_csv;
pub mod tum;

pub use error::{LogError, Result};
