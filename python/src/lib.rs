//! `odocab` for Python: the jobs behind the commands and the metrics, numpy arrays in
//! and out, tables as dicts of arrays. Each function calls the library the command
//! calls (`odocab_jobs`, `odocab_eval`); the GIL is released around the work.
//!
//! Copies: inputs are read through numpy views (no copy, whatever the strides); outputs
//! are Rust vectors handed to numpy as the arrays' buffers (no copy). The one copy is
//! the gathering of frames and truth from Rust's records (one struct per frame) into
//! one array per column, which a dict of arrays needs.

mod arrays;
mod jobs;
mod metrics;
mod run;
mod vehicle;

use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;

/// A job's error as Python's: `OSError` when a file could not be read or written,
/// else `ValueError`, with the command's one-line message (each cause once).
pub(crate) fn py_error(e: impl Into<anyhow::Error>) -> PyErr {
    let e: anyhow::Error = e.into();
    let message = odocab_jobs::error::chain(e.as_ref());
    let io = e
        .chain()
        .any(|cause| cause.downcast_ref::<std::io::Error>().is_some());
    if io {
        PyOSError::new_err(message)
    } else {
        PyValueError::new_err(message)
    }
}

/// A report (any job's `Serialize` document) as a Python dict, through JSON: what
/// `--json` prints is what Python gets.
pub(crate) fn to_dict<'py>(py: Python<'py>, json: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (json,))
}

/// The module: see `odocab/__init__.pyi` for the documented API.
#[pymodule]
fn _odocab(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<vehicle::Vehicle>()?;
    m.add_class::<run::Run>()?;
    m.add_function(wrap_pyfunction!(run::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(run::read_run, m)?)?;
    m.add_function(wrap_pyfunction!(run::read_recording, m)?)?;
    m.add_function(wrap_pyfunction!(run::estimate, m)?)?;
    m.add_function(wrap_pyfunction!(run::ekf_inputs, m)?)?;
    m.add_function(wrap_pyfunction!(jobs::calibrate_odometry, m)?)?;
    m.add_function(wrap_pyfunction!(jobs::calibrate_gyro, m)?)?;
    m.add_function(wrap_pyfunction!(jobs::allan, m)?)?;
    m.add_function(wrap_pyfunction!(jobs::scenario, m)?)?;
    m.add_function(wrap_pyfunction!(jobs::merge, m)?)?;
    m.add_function(wrap_pyfunction!(metrics::ate, m)?)?;
    m.add_function(wrap_pyfunction!(metrics::rpe, m)?)?;
    m.add_function(wrap_pyfunction!(metrics::nees, m)?)?;
    m.add("ESTIMATORS", odocab_eval::registry::NAMES.to_vec())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
