//! The mapping of a CSV run file: its `[csv]` dialect, `[time]` column, odometry
//! signals, and `[truth]` and `[fix]` in its columns or files of their own.

use super::checked::Mapping;
use super::columns::{csv_settings, no_header_columns, time_column, CsvSettings, Epoch, TimeUnit};
use super::errors::{err, toml_error};
use super::signals::{check_signals, RawCompass, RawEncoders, RawGyro, RawSteer, RawWheels};
use super::truth::{RawTruth, Section, TruthMap, TruthPosition};
use crate::error::Result;
use serde::Deserialize;
use std::path::Path;

/// A CSV mapping's text, parsed and checked; `path` names it in messages.
pub(super) fn from_toml_str(text: &str, path: &Path) -> Result<Mapping> {
    let raw: RawMapping = toml::from_str(text).map_err(|e| toml_error(text, path, e))?;
    raw.check(path)
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMapping {
    #[serde(default)]
    csv: RawCsv,
    time: RawTime,
    #[serde(default)]
    encoders: RawEncoders,
    #[serde(default)]
    wheels: RawWheels,
    steer: Option<RawSteer>,
    gyro: Option<RawGyro>,
    compass: Option<RawCompass>,
    truth: Option<RawTruth>,
    fix: Option<RawTruth>,
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCsv {
    delimiter: Option<String>,
    comment: Option<String>,
    skip_lines: Option<u64>,
    header: Option<bool>,
    columns: Option<Vec<String>>,
    #[serde(default)]
    ignore: Vec<String>,
    #[serde(default)]
    ignore_other: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTime {
    column: String,
    unit: Option<TimeUnit>,
    factor: Option<f64>,
    epoch: Option<Epoch>,
}

impl RawMapping {
    fn check(self, path: &Path) -> Result<Mapping> {
        let columns = no_header_columns(path, "csv.", self.csv.header, self.csv.columns)?;
        let csv = csv_settings(
            path,
            "csv.",
            self.csv.delimiter.as_deref(),
            self.csv.comment.as_deref(),
            self.csv.skip_lines,
            columns,
            &CsvSettings::default(),
        )?;
        let time = time_column(
            path,
            "time",
            "time.column",
            self.time.column,
            self.time.unit,
            self.time.factor,
        )?;
        let signals = check_signals(
            path,
            &self.encoders,
            self.wheels,
            self.steer,
            self.gyro,
            self.compass,
        )?;
        let truth = self
            .truth
            .map(|t| t.check(Section::Truth, path, &csv))
            .transpose()?;
        let mut fix = self
            .fix
            .map(|f| f.check(Section::Fix, path, &csv))
            .transpose()?;
        share_the_plane(path, truth.as_ref(), fix.as_mut())?;
        let epoch_first = self.time.epoch == Some(Epoch::First);
        Ok(Mapping {
            ignore: self.csv.ignore,
            ignore_other: self.csv.ignore_other,
            truth,
            fix,
            ..Mapping::new(path, csv, time, epoch_first, signals)
        })
    }
}

/// Fixes in lat and lon are projected onto the truth's plane when the truth is in lat
/// and lon too, so the two compare: the fixes take `truth.origin`; without an origin
/// each would start its plane at its own first fix, so one is required.
fn share_the_plane(
    path: &Path,
    truth: Option<&TruthMap>,
    fix: Option<&mut TruthMap>,
) -> Result<()> {
    let Some(TruthPosition::Geodetic {
        origin: fix_origin, ..
    }) = fix.map(|f| &mut f.position)
    else {
        return Ok(());
    };
    let Some(TruthPosition::Geodetic { origin, .. }) = truth.map(|t| &t.position) else {
        return Ok(());
    };
    match (*origin, *fix_origin) {
        (Some(o), None) => *fix_origin = Some(o),
        (Some(o), Some(f)) if o != f => {
            return Err(err(path, "fix.origin", "differs from truth.origin: the fixes and the truth share one plane (give it once, in truth.origin)"))
        }
        (None, _) => {
            return Err(err(path, "truth.origin", "lat and lon fixes and a lat and lon truth share one plane: give its origin (lat, lon)"))
        }
        _ => {}
    }
    Ok(())
}
