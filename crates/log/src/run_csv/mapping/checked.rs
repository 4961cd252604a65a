//! The checked mapping both readers make: the [`Mapping`] the run reader reads by, and
//! what a CAN mapping adds to it.

use super::columns::{Column, CsvSettings, TimeColumn};
use super::signals::{GyroRead, Signals, SteerMap, WheelMap};
use super::truth::TruthMap;
use crate::can::dbc::Dbc;
use std::path::{Path, PathBuf};

/// A checked mapping: how to read a foreign run file (and its truth file) as a run.
///
/// Made by [`Mapping::from_file`] or [`Mapping::from_toml_str`] (in `mapping.rs`, which
/// picks the CSV or the CAN reader); the reader checks it against the file's header when
/// it reads.
#[derive(Clone, Debug, PartialEq)]
pub struct Mapping {
    pub(crate) path: PathBuf,
    pub(crate) csv: CsvSettings,
    pub(crate) ignore: Vec<String>,
    pub(crate) ignore_other: bool,
    pub(crate) time: TimeColumn,
    /// Times are seconds since the run file's first row (`time.epoch = "first"`).
    pub(crate) epoch_first: bool,
    pub(crate) wheels: [Option<WheelMap>; 5],
    /// The rear-right slot holds the rear axle's centre (`[wheels.rear]`).
    pub(crate) rear_axle_mean: bool,
    pub(crate) steer: Option<SteerMap>,
    pub(crate) gyro: Option<(Column, GyroRead)>,
    pub(crate) compass: Option<Column>,
    pub(crate) truth: Option<TruthMap>,
    /// Position fixes, on the log's clock: the same keys as the truth's, less the
    /// heading and the tracked point, plus their σ.
    pub(crate) fix: Option<TruthMap>,
    /// A CAN mapping: the run file is a candump log, its columns the DBC's signals.
    pub(crate) can: Option<CanSignals>,
}

/// A signal of the DBC: (message index, signal index).
pub(crate) type SignalIndex = (usize, usize);

/// What a CAN mapping adds to a [`Mapping`]: its DBC, the signal of each column after
/// the time, the actuators' signals.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct CanSignals {
    pub dbc: Dbc,
    pub columns: Vec<SignalIndex>,
    pub actuators: ActuatorMap,
}

/// The signals of the actuators' commands (in rad/s, rad, and 0 or 1).
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct ActuatorMap {
    pub wheels: [Option<SignalIndex>; 5],
    pub steer: Option<SignalIndex>,
    pub brake: Option<SignalIndex>,
}

impl Mapping {
    /// A mapping of `signals`, from the run file read as `csv` with its `time`; no
    /// columns ignored, no truth, no fixes, not CAN: each reader sets what it adds.
    pub(super) fn new(
        path: &Path,
        csv: CsvSettings,
        time: TimeColumn,
        epoch_first: bool,
        signals: Signals,
    ) -> Mapping {
        let Signals {
            wheels,
            rear_axle_mean,
            steer,
            gyro,
            compass,
        } = signals;
        Mapping {
            path: path.to_path_buf(),
            csv,
            ignore: Vec::new(),
            ignore_other: false,
            time,
            epoch_first,
            wheels,
            rear_axle_mean,
            steer,
            gyro,
            compass,
            truth: None,
            fix: None,
            can: None,
        }
    }

    /// The mapping file, as given.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Whether it maps a candump log's DBC signals (its `dbc` key), not CSV columns.
    pub fn is_can(&self) -> bool {
        self.can.is_some()
    }

    /// The truth file the mapping names for the run file `run` (resolved against the
    /// mapping's folder, or the run file's with `truth.file_relative_to = "run"`), if
    /// the truth has its own file.
    pub fn truth_file(&self, run: impl AsRef<Path>) -> Option<PathBuf> {
        let file = self.truth.as_ref()?.file.as_ref()?;
        Some(file.resolve(&self.path, run.as_ref()))
    }

    /// The tracked point in the body frame (x forward, y left, m, from the reference
    /// point R), when the mapping states it (`truth.point_m`). The reader does not use
    /// it; the odometry calibration does (a tracker well ahead of R).
    pub fn truth_point_m(&self) -> Option<[f64; 2]> {
        self.truth.as_ref()?.point_m
    }

    /// The fix file the mapping names for the run file `run`, if the fixes have their
    /// own file (resolved as [`Mapping::truth_file`]).
    pub fn fix_file(&self, run: impl AsRef<Path>) -> Option<PathBuf> {
        let file = self.fix.as_ref()?.file.as_ref()?;
        Some(file.resolve(&self.path, run.as_ref()))
    }

    /// Whether the truth is on the log's clock (after the mapping's `time_offset_s`), so
    /// the reader checks that the two overlap. A CAN mapping's truth is a native truth
    /// file beside the log, on its clock.
    pub fn truth_on_log_clock(&self) -> bool {
        self.can.is_some() || self.truth.as_ref().is_some_and(|t| t.offset_s.is_some())
    }
}
