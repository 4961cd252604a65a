//! The `[truth]` and `[fix]` sections of a mapping, one set of keys: where the positions
//! are (the run file's columns or a file of its own), x and y or lat and lon in degrees,
//! their clock; the truth's heading and tracked point, the fixes' σ.

use super::columns::{
    angle_conv, column, csv_settings, no_header_columns, positive, time_column, AngleUnit, Column,
    CsvSettings, TimeColumn, TimeUnit,
};
use super::errors::err;
use crate::error::Result;
use crate::run_csv::convert::Conv;
use crate::run_csv::local_plane;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Where a truth position is: plane coordinates, or a geodetic fix projected onto a
/// local plane.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum TruthPosition {
    Plane {
        x: Column,
        y: Column,
    },
    /// Degrees; `origin` (lat, lon) or the first fix is the plane's origin.
    Geodetic {
        lat: Column,
        lon: Column,
        origin: Option<[f64; 2]>,
    },
}

/// Where the truth (or the position fixes) is and how to read it.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct TruthMap {
    /// Its own file with its dialect, its time column and the columns it may ignore;
    /// `None`: columns of the run file.
    pub file: Option<TruthFile>,
    pub position: TruthPosition,
    pub theta: Option<Column>,
    /// `Some(offset)`: the truth's clock plus `offset` is the log's clock (checked for
    /// overlap); `None`: its own clock, left as read.
    pub offset_s: Option<f64>,
    pub point_m: Option<[f64; 2]>,
    /// The fixes' σ column, m (`[fix]` only).
    pub sigma: Option<Column>,
}

/// Which section the keys are read for.
#[derive(Clone, Copy, PartialEq)]
pub(super) enum Section {
    Truth,
    Fix,
}

impl Section {
    fn name(self) -> &'static str {
        match self {
            Section::Truth => "truth",
            Section::Fix => "fix",
        }
    }
}

/// A separate truth file.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct TruthFile {
    /// As written in the mapping.
    pub path: PathBuf,
    /// Whether `path` is relative to the run file's folder (else the mapping's).
    pub beside_run: bool,
    pub csv: CsvSettings,
    pub time: TimeColumn,
    pub ignore: Vec<String>,
    pub ignore_other: bool,
    /// Drop a row whose time repeats the previous row's (else an error).
    pub drop_repeated_times: bool,
}

impl TruthFile {
    /// The file's path for a run file at `run`, from the mapping file at `mapping`.
    pub fn resolve(&self, mapping: &Path, run: &Path) -> PathBuf {
        let base = if self.beside_run { run } else { mapping };
        match base.parent() {
            Some(dir) if self.path.is_relative() => dir.join(&self.path),
            _ => self.path.clone(),
        }
    }
}

#[derive(Clone, Copy, Deserialize, PartialEq)]
enum Clock {
    #[serde(rename = "log")]
    Log,
    #[serde(rename = "own")]
    Own,
}

#[derive(Clone, Copy, Deserialize, PartialEq)]
enum RelativeTo {
    #[serde(rename = "mapping")]
    Mapping,
    #[serde(rename = "run")]
    Run,
}

#[derive(Clone, Copy, Deserialize, PartialEq)]
enum DuplicateTime {
    #[serde(rename = "error")]
    Error,
    #[serde(rename = "drop")]
    Drop,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawTruth {
    file: Option<PathBuf>,
    file_relative_to: Option<RelativeTo>,
    x: Option<String>,
    y: Option<String>,
    lat: Option<String>,
    lon: Option<String>,
    origin: Option<[f64; 2]>,
    theta: Option<String>,
    angle_unit: Option<AngleUnit>,
    position_factor: Option<f64>,
    time: Option<String>,
    time_unit: Option<TimeUnit>,
    time_factor: Option<f64>,
    clock: Option<Clock>,
    time_offset_s: Option<f64>,
    duplicate_time: Option<DuplicateTime>,
    delimiter: Option<String>,
    comment: Option<String>,
    skip_lines: Option<u64>,
    header: Option<bool>,
    columns: Option<Vec<String>>,
    #[serde(default)]
    ignore: Vec<String>,
    #[serde(default)]
    ignore_other: bool,
    point_m: Option<[f64; 2]>,
    sigma: Option<String>,
}

impl RawTruth {
    /// The keys checked for `section`: a truth has no σ; fixes have no heading, no
    /// tracked point (the calibration's `[fix] lever_arm_m` places them) and are on the
    /// log's clock (the filters take them at their time).
    pub(super) fn check(
        self,
        section: Section,
        path: &Path,
        run_csv: &CsvSettings,
    ) -> Result<TruthMap> {
        let s = section.name();
        let key = |k: &str| format!("{s}.{k}");
        let not_for =
            |k: &str, what: &str| err(path, &key(k), format!("is not a key of [{s}]: {what}"));
        match section {
            Section::Truth if self.sigma.is_some() => {
                return Err(not_for("sigma", "a fix's σ belongs in [fix]"))
            }
            Section::Fix if self.theta.is_some() || self.angle_unit.is_some() => {
                return Err(not_for("theta", "a fix is a position"))
            }
            Section::Fix if self.point_m.is_some() => {
                return Err(not_for(
                    "point_m",
                    "the calibration's [fix] lever_arm_m places the fixes' point",
                ))
            }
            Section::Fix if self.clock == Some(Clock::Own) => {
                return Err(err(
                    path,
                    &key("clock"),
                    "fixes are on the log's clock (the filters take them at their time): give time_offset_s",
                ))
            }
            _ => {}
        }
        let angle = angle_conv(self.angle_unit);
        let pos = match self.position_factor {
            Some(f) => Conv::mul(positive(path, &key("position_factor"), f)?),
            None => Conv::IDENTITY,
        };
        // σ is in the unit of x and y; with lat and lon, in m.
        let sigma_conv = pos;
        let position = match (self.x, self.y, self.lat, self.lon) {
            (Some(x), Some(y), None, None) => {
                if self.origin.is_some() {
                    return Err(err(path, &key("origin"), "is for fixes in lat and lon"));
                }
                TruthPosition::Plane {
                    x: column(&key("x"), x, pos),
                    y: column(&key("y"), y, pos),
                }
            }
            (None, None, Some(lat), Some(lon)) => {
                if self.position_factor.is_some() {
                    return Err(err(path, &key("position_factor"), "is for x and y"));
                }
                if let Some(o) = self.origin {
                    if let Some(why) = local_plane::check_fix(o[0], o[1]) {
                        return Err(err(path, &key("origin"), why));
                    }
                }
                TruthPosition::Geodetic {
                    lat: column(&key("lat"), lat, Conv::IDENTITY),
                    lon: column(&key("lon"), lon, Conv::IDENTITY),
                    origin: self.origin,
                }
            }
            _ => {
                return Err(err(
                    path,
                    s,
                    "give the position's columns x and y (m), or lat and lon (degrees)",
                ))
            }
        };
        if let Some(o) = self.time_offset_s {
            if !o.is_finite() {
                return Err(err(path, &key("time_offset_s"), "must be a finite number"));
            }
        }
        let offset_s = match (self.clock, self.time_offset_s) {
            (Some(Clock::Own), Some(_)) => {
                return Err(err(
                    path,
                    &key("time_offset_s"),
                    "a known offset puts the truth on the log's clock: drop clock = \"own\"",
                ))
            }
            (Some(Clock::Own), None) => None,
            (_, o) => Some(o.unwrap_or(0.0)),
        };
        if let Some(p) = self.point_m {
            if !p.iter().all(|v| v.is_finite()) {
                return Err(err(path, &key("point_m"), "must be two finite numbers"));
            }
        }
        let file = match self.file {
            Some(file) => {
                let time = self.time.ok_or_else(|| {
                    err(
                        path,
                        &key("time"),
                        format!("a {s} file needs the column of its time"),
                    )
                })?;
                let columns = no_header_columns(path, &key(""), self.header, self.columns)?;
                Some(TruthFile {
                    path: file,
                    beside_run: self.file_relative_to == Some(RelativeTo::Run),
                    csv: csv_settings(
                        path,
                        &key(""),
                        self.delimiter.as_deref(),
                        self.comment.as_deref(),
                        self.skip_lines,
                        columns,
                        run_csv,
                    )?,
                    time: time_column(
                        path,
                        &key("time_unit"),
                        &key("time"),
                        time,
                        self.time_unit,
                        self.time_factor,
                    )?,
                    ignore: self.ignore,
                    ignore_other: self.ignore_other,
                    drop_repeated_times: self.duplicate_time == Some(DuplicateTime::Drop),
                })
            }
            None => {
                let own_file_only = [
                    (&key("file_relative_to"), self.file_relative_to.is_some()),
                    (&key("time"), self.time.is_some()),
                    (&key("time_unit"), self.time_unit.is_some()),
                    (&key("time_factor"), self.time_factor.is_some()),
                    (&key("duplicate_time"), self.duplicate_time.is_some()),
                    (&key("delimiter"), self.delimiter.is_some()),
                    (&key("comment"), self.comment.is_some()),
                    (&key("skip_lines"), self.skip_lines.is_some()),
                    (&key("header"), self.header.is_some()),
                    (&key("columns"), self.columns.is_some()),
                    (&key("ignore"), !self.ignore.is_empty()),
                    (&key("ignore_other"), self.ignore_other),
                    (&key("clock"), self.clock == Some(Clock::Own)),
                    (&key("time_offset_s"), self.time_offset_s.is_some()),
                ];
                if let Some((key, _)) = own_file_only.iter().find(|(_, set)| *set) {
                    return Err(err(
                        path,
                        key,
                        format!("is for a {s} in its own file ({s}.file); {s} columns of the run file share its time"),
                    ));
                }
                None
            }
        };
        Ok(TruthMap {
            file,
            position,
            theta: self.theta.map(|t| column(&key("theta"), t, angle)),
            offset_s,
            point_m: self.point_m,
            sigma: self.sigma.map(|c| column(&key("sigma"), c, sigma_conv)),
        })
    }
}
