//! The jobs that end in a report: the report's JSON document (what `--json` prints) as
//! a dict.

use crate::{py_error, to_dict};
use odocab_jobs::report::{write, Report};
use odocab_jobs::vehicle::{CalibrationMethod, SimulatedVehicle};
use odocab_jobs::{allan as allan_job, calibrate, campaign};
use odocab_model::WheelLaw;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyString;
use std::path::PathBuf;

/// A job run without the GIL; its report's JSON document, byte for byte what the
/// command prints with `--json`: as that text with `json`, else parsed into a dict.
fn report<R: Report, E: Into<anyhow::Error>>(
    py: Python<'_>,
    json: bool,
    job: impl FnOnce() -> Result<R, E> + Send,
) -> PyResult<Bound<'_, PyAny>> {
    let text = py
        .detach(|| {
            let mut out = Vec::new();
            write(&job().map_err(Into::into)?, true, &mut out)?;
            Ok::<_, anyhow::Error>(String::from_utf8(out)?)
        })
        .map_err(py_error)?;
    if json {
        Ok(PyString::new(py, &text).into_any())
    } else {
        to_dict(py, &text)
    }
}

/// `odocab calibrate odometry`: the odometry fitted on recorded runs (CSV files with
/// their truth), held-out runs evaluated; the report.
#[pyfunction]
#[pyo3(signature = (runs, config=None, hold_out=vec![], mapping=None, tracker=None,
    window=None, loss="huber", fit_time_offset=false, plot=None, write_calibration=None))]
#[allow(clippy::too_many_arguments)]
pub fn calibrate_odometry<'py>(
    py: Python<'py>,
    runs: Vec<PathBuf>,
    config: Option<String>,
    hold_out: Vec<PathBuf>,
    mapping: Option<PathBuf>,
    tracker: Option<(f64, f64)>,
    window: Option<f64>,
    loss: &str,
    fit_time_offset: bool,
    plot: Option<PathBuf>,
    write_calibration: Option<PathBuf>,
) -> PyResult<Bound<'py, PyAny>> {
    let loss = calibrate::odometry::parse_loss(loss).map_err(PyValueError::new_err)?;
    let settings = calibrate::odometry::OdometrySettings {
        files: runs,
        mapping,
        config,
        hold_out,
        umbmark_cw: Vec::new(),
        umbmark_ccw: Vec::new(),
        umbmark_side: 4.0,
        tracker: tracker.map(|(x, y)| [x, y]),
        steer_rad_per_count: None,
        fit_time_offset,
        window,
        loss,
        plot,
        write_calibration,
    };
    report(py, false, || {
        calibrate::odometry::run(&settings, &odocab_jobs::progress::Quiet)
    })
}

/// `odocab calibrate gyro`: the gyro's characteristic from rate-table runs (each
/// `FILE` or `FILE@ANGLE`); the report.
#[pyfunction]
#[pyo3(signature = (runs, counts_per_rev=None, plot=None, write_calibration=None))]
pub fn calibrate_gyro<'py>(
    py: Python<'py>,
    runs: Vec<String>,
    counts_per_rev: Option<u64>,
    plot: Option<PathBuf>,
    write_calibration: Option<PathBuf>,
) -> PyResult<Bound<'py, PyAny>> {
    let settings = calibrate::gyro::GyroSettings {
        files: runs,
        counts_per_rev,
        plot,
        write_calibration,
    };
    report(py, false, || calibrate::gyro::run(&settings))
}

/// `odocab allan`: the gyro's noise (overlapping Allan deviation) from a static
/// recording; the report.
#[pyfunction]
#[pyo3(signature = (path, calibration=None, scale_v_per_dps=None, plot=None, write_calibration=None))]
pub fn allan<'py>(
    py: Python<'py>,
    path: PathBuf,
    calibration: Option<PathBuf>,
    scale_v_per_dps: Option<f64>,
    plot: Option<PathBuf>,
    write_calibration: Option<PathBuf>,
) -> PyResult<Bound<'py, PyAny>> {
    let settings = allan_job::Settings {
        file: path,
        plot,
        write_calibration,
        calibration,
        scale_v_per_dps,
    };
    report(py, false, || allan_job::run(&settings))
}

/// `odocab scenario`: a Monte-Carlo campaign (`runs` seeds from `seed`) on the
/// simulated vehicle; with `shard=(I, N)` and `out`, only shard I of N, its runs written
/// to `out` for `merge`. The report (or the shard's note).
#[pyfunction]
#[pyo3(signature = (name, runs=1, seed=0, mismatch=None, config=None, sim_config=None,
    wheel_law="separate", calibration="drive", surveyed_start=false, record=None,
    shard=None, out=None, json=false))]
#[allow(clippy::too_many_arguments)]
pub fn scenario<'py>(
    py: Python<'py>,
    name: String,
    runs: usize,
    seed: u64,
    mismatch: Option<String>,
    config: Option<String>,
    sim_config: Option<String>,
    wheel_law: &str,
    calibration: &str,
    surveyed_start: bool,
    record: Option<PathBuf>,
    shard: Option<(usize, usize)>,
    out: Option<PathBuf>,
    json: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let wheel_law: WheelLaw = wheel_law
        .parse()
        .map_err(|e| PyValueError::new_err(format!("wheel_law: {e}")))?;
    let calibration = match calibration {
        "drive" => CalibrationMethod::Drive,
        "nominal" => CalibrationMethod::Nominal,
        "" => {
            return Err(PyValueError::new_err(
                "calibration: expected drive, nominal or a calibration file",
            ))
        }
        file => CalibrationMethod::File(file.to_string()),
    };
    let shard = match (shard, out) {
        (None, None) => None,
        (Some((i, n)), Some(out)) => {
            let shard = campaign::plan::parse_shard(&format!("{i}/{n}"))
                .map_err(|e| PyValueError::new_err(format!("shard: {e}")))?;
            Some((shard, out))
        }
        _ => return Err(PyValueError::new_err("shard and out go together")),
    };
    // What a recording's header says asked for it.
    let command_line = format!("odocab.scenario({name:?}, runs={runs}, seed={seed}) in Python");
    let settings = campaign::Settings {
        name,
        runs,
        seed,
        vehicle: SimulatedVehicle {
            config,
            sim_config,
            wheel_law,
            calibration,
            surveyed_start,
        },
        record,
        mismatch,
        shard,
        // What a recording's header says asked for it.
        command_line,
    };
    report(py, json, || {
        campaign::run(&settings, &odocab_jobs::progress::Quiet)
    })
}

/// `odocab merge`: the report of the campaign whose shard files are `files` (all N);
/// with `json`, its JSON text, byte for byte the single run's (`scenario(json=True)`).
#[pyfunction]
#[pyo3(signature = (files, json=false))]
pub fn merge(py: Python<'_>, files: Vec<PathBuf>, json: bool) -> PyResult<Bound<'_, PyAny>> {
    if files.is_empty() {
        return Err(PyValueError::new_err("merge: no shard files given"));
    }
    let settings = campaign::shard::MergeSettings { files };
    report(py, json, || campaign::shard::merge(&settings))
}
