//! Recorded runs in CSV: the native columns, or a foreign file's through a TOML
//! [`Mapping`]; read streaming into an [`odocab_model::run::RecordedRun`], written back
//! in the native columns.
//!
//! - Native columns (SI units in the name): `time_s`; `enc_{fl,fr,f,rl,rr}` raw 32-bit
//!   wrapping counters; `speed_{..}_m_s`; `steer_rad` or `steer_counts`; `gyro_v`,
//!   `gyro_dps` or `gyro_rad_s`; `compass_rad`; truth `truth_x_m`, `truth_y_m`,
//!   `truth_theta_rad` in the same file, or in its own file with its own `time_s`;
//!   position fixes `fix_x_m`, `fix_y_m`, `fix_sigma_m`.
//! - An empty cell is a value absent from that row; time increases strictly; a counter
//!   is unwrapped into a continuous count starting at its first reading.
//! - Through a mapping, also: increments per cycle summed, a wrapping or signed
//!   absolute steering encoder, a file without a header, integer times read exactly
//!   from an epoch shared with the truth, GPS fixes projected onto a local plane, a
//!   travelled distance as counts on the wheel's nominal radius, position fixes (the
//!   truth's keys, in `[fix]`) in the run file or a file of their own, each on the first
//!   sample at or after its time.
//! - Every error names the file and the line (`FILE:LINE: message`), or the mapping file
//!   and its key.
//!
//! Columns, mapping keys, examples: `docs/formats.md`, "Recorded runs (CSV)".
//!
//! ```
//! use odocab_log::run_csv::{read_run, write_run, ReadOptions};
//! # let dir = std::env::temp_dir().join(format!("odocab-log-doc-{}", std::process::id()));
//! # std::fs::create_dir_all(&dir).unwrap();
//! let path = dir.join("run.csv");
//! std::fs::write(&path, "time_s,enc_rl,enc_rr,steer_rad\n0,4294967290,10,0.01\n0.002,3,20,\n")?;
//! let options = ReadOptions { counts_per_rev: Some(1024.0), ..ReadOptions::default() };
//! let run = read_run(&path, None, &options)?;
//! assert_eq!(run.samples[1].wheels[3], 4294967299.0); // rl: wrapped by 9 counts
//! assert!(run.samples[1].steer.is_nan()); // empty cell: absent
//! write_run(&path, None, &run)?; // the native columns again
//! # std::fs::remove_dir_all(&dir).unwrap();
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub(crate) mod convert;
mod layout;
mod local_plane;
pub(crate) mod mapping;
mod reader;
mod source;
mod time;
mod writer;

pub use convert::CounterKind;
pub use mapping::Mapping;

use crate::error::Result;
use odocab_model::run::RecordedRun;
use odocab_model::Vehicle;
use std::path::{Path, PathBuf};

/// What the caller knows that the file may not say.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ReadOptions {
    /// Counts per wheel revolution of the encoders, from the vehicle's configuration;
    /// used where neither the file nor the mapping gives it (a native file never does).
    pub counts_per_rev: Option<f64>,
    /// A native truth file (`time_s,truth_x_m,truth_y_m[,truth_theta_rad]`) on the
    /// log's clock, as [`write_run`] writes it; a mapping names its own truth instead.
    pub truth_path: Option<PathBuf>,
    /// Nominal wheel radii, m, in [`odocab_model::run::RUN_WHEELS`] order, from the
    /// vehicle's configuration: a wheel logged as a travelled distance is read as
    /// counts of `counts_per_rev` per turn of this radius.
    pub wheel_radius_m: [Option<f64>; 5],
}

impl ReadOptions {
    /// The options a vehicle's configuration gives: its encoders' counts per
    /// revolution and its wheels' nominal radii.
    pub fn for_vehicle(vehicle: &Vehicle) -> ReadOptions {
        let mut wheel_radius_m = [None; 5];
        for w in vehicle.wheels() {
            wheel_radius_m[odocab_model::run::wheel_index(w.id)] = Some(w.radius_m);
        }
        ReadOptions {
            counts_per_rev: Some(f64::from(vehicle.encoder().counts_per_rev)),
            truth_path: None,
            wheel_radius_m,
        }
    }
}

/// Reads a recorded run from `path`: native columns when `mapping` is `None`, else the
/// mapping's columns and units (and its truth file, if it names one).
///
/// Streams the file row by row into one `Vec` of samples. Refuses, naming file and
/// line: an unknown or repeated column, text that is not a number, a time that does not
/// increase, a counter value outside its width, an empty file or one with no rows, a
/// truth on the log's clock that never overlaps the samples, a delta counter's empty
/// cell in a row with other odometry, a truth position without its time, a fix outside
/// ±90°/−180 … 360°, a row whose length differs from the mapping's `columns`, a fix
/// column without its partner, a fix's σ that is not positive.
/// Refuses, naming the mapping file and key: a mapped column the header lacks, a
/// distance wheel without its nominal radius.
pub fn read_run(
    path: impl AsRef<Path>,
    mapping: Option<&Mapping>,
    options: &ReadOptions,
) -> Result<RecordedRun> {
    reader::read_run(path.as_ref(), mapping, options)
}

/// Writes `run` in the native columns to `samples_path`, and its truth (which must then
/// be given a file) to `truth_path`.
///
/// Counts are written as the 32-bit wrapping values of the continuous counts (a long
/// run really wraps); they read back to the same counts when the first one is in
/// 0 … 2³² − 1. Other values are written in the shortest form that reads back to the
/// same `f64`; absent values (`NaN`) as empty cells. Every I/O error is returned (a full
/// disk too); a count that is not an integer, or a step of 2³¹ counts or more, is
/// refused.
pub fn write_run(
    samples_path: impl AsRef<Path>,
    truth_path: Option<&Path>,
    run: &RecordedRun,
) -> Result<()> {
    writer::write_run(samples_path.as_ref(), truth_path, run)
}

/// Writes `run`'s truth alone in the native truth columns (`time_s,truth_x_m,
/// truth_y_m[,truth_theta_rad]`), as [`write_run`] writes it beside the samples: the
/// truth of a run whose samples are in another format (a candump log).
pub fn write_run_truth(truth_path: impl AsRef<Path>, run: &RecordedRun) -> Result<()> {
    writer::write_truth(truth_path.as_ref(), run)
}
