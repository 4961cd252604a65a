//! The files the jobs share: a calibration file read (or empty) and written, a
//! recorded run read with its truth beside it, and the `DX,DY` of a tracked point.

use crate::error::{Context, Result};
use odocab_calib::file::CalibrationFile;
use odocab_log::run_csv::{read_run, Mapping, ReadOptions};
use odocab_model::run::RecordedRun;
use odocab_model::Vehicle;
use std::io;
use std::path::{Path, PathBuf};

/// The calibration file at `path`, or an empty one when there is none yet.
pub fn read_calibration(path: &Path) -> Result<CalibrationFile> {
    match std::fs::read_to_string(path) {
        Ok(text) => CalibrationFile::from_toml(&text).with_context(|| path.display().to_string()),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(CalibrationFile::default()),
        Err(e) => Err(e).with_context(|| path.display().to_string()),
    }
}

/// Writes `file` to `path`.
pub fn write_calibration(path: &Path, file: &CalibrationFile) -> Result<()> {
    let text = file.to_toml().with_context(|| path.display().to_string())?;
    std::fs::write(path, text).with_context(|| path.display().to_string())
}

/// `run.csv` → `run.truth.csv`, the name `bench-data run` gives a native run's truth.
pub fn truth_beside(path: &Path) -> PathBuf {
    let stem = path
        .file_stem()
        .map_or("run".into(), |s| s.to_string_lossy().into_owned());
    path.with_file_name(format!("{stem}.truth.csv"))
}

/// Reads one run: native (its truth beside it when there) or through `mapping`.
pub fn read_run_beside(
    path: &Path,
    mapping: Option<&Mapping>,
    vehicle: &Vehicle,
) -> Result<RecordedRun> {
    let mut options = ReadOptions::for_vehicle(vehicle);
    if mapping.is_none() {
        let beside = truth_beside(path);
        if beside.exists() {
            options.truth_path = Some(beside);
        }
    }
    Ok(read_run(path, mapping, &options)?)
}

/// Parses `DX,DY` (m).
pub fn parse_offset(text: &str) -> Result<[f64; 2], String> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    match parts.as_slice() {
        [x, y] => match (x.parse::<f64>(), y.parse::<f64>()) {
            (Ok(x), Ok(y)) if x.is_finite() && y.is_finite() => Ok([x, y]),
            _ => Err(format!("{text:?}: expected two numbers DX,DY in m")),
        },
        _ => Err(format!("{text:?}: expected DX,DY in m")),
    }
}

/// The file's own name for a report (the whole path when it has none).
pub(crate) fn file_name(path: &Path) -> String {
    path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}
