//! The metrics on arrays: ATE and RPE as `odocab scenario` computes them (through
//! `odocab_eval`'s track), NEES per sample.

use numpy::ndarray::ArrayView2;
use numpy::{AllowTypeChange, PyArray1, PyArrayLike2, PyArrayLike3};
use odocab_eval::metrics::{RunMetrics, Track};
use odocab_filter::Estimate;
use odocab_model::{Pose2, Time};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A 2-D array of floats: a float64 array is read in place (any strides); anything else
/// numpy converts (lists, other dtypes) is converted once.
type Arr2<'py> = PyArrayLike2<'py, f64, AllowTypeChange>;

/// `(n, 3)` poses (x, y, θ), or `(n, 2)` positions (θ taken as 0), read in place.
fn poses(what: &str, a: &ArrayView2<'_, f64>) -> PyResult<Vec<Pose2>> {
    match a.ncols() {
        2 | 3 => Ok(a
            .rows()
            .into_iter()
            .map(|r| Pose2::new(r[0], r[1], if r.len() == 3 { r[2] } else { 0.0 }))
            .collect()),
        n => Err(PyValueError::new_err(format!(
            "{what}: expected an (n, 3) array of x, y, θ (or (n, 2) of x, y), got {n} columns"
        ))),
    }
}

/// The run's metrics of `estimate` against `truth`, sampled at the same instants; the
/// distance along the true path is the truth's own.
fn run_metrics(truth: Arr2<'_>, estimate: Arr2<'_>, py: Python<'_>) -> PyResult<RunMetrics> {
    let truth = poses("truth", &truth.as_array())?;
    let estimate = poses("estimate", &estimate.as_array())?;
    if truth.len() != estimate.len() {
        return Err(PyValueError::new_err(format!(
            "truth and estimate differ in length: {} and {}",
            truth.len(),
            estimate.len()
        )));
    }
    if truth.is_empty() {
        return Err(PyValueError::new_err("no samples"));
    }
    Ok(py.detach(|| {
        let mut track = Track::with_capacity(truth.len());
        let mut distance = 0.0;
        for (i, (t, e)) in truth.iter().zip(&estimate).enumerate() {
            if i > 0 {
                distance += (t.x - truth[i - 1].x).hypot(t.y - truth[i - 1].y);
            }
            let e = Estimate::without_covariance(None, *e);
            // The NEES's time window does not apply: no covariance here.
            track.record(i as f64, distance, *t, &e);
        }
        track.metrics()
    }))
}

/// The RMS position error of `estimate` against `truth` ((n, 3) or (n, 2) arrays, m),
/// after the rigid alignment (rotation and translation, no scale) that minimizes it
/// when `align` (evo's `evo_ape --align`), else as they are.
#[pyfunction]
#[pyo3(signature = (truth, estimate, align=true))]
pub fn ate(py: Python<'_>, truth: Arr2<'_>, estimate: Arr2<'_>, align: bool) -> PyResult<f64> {
    let m = run_metrics(truth, estimate, py)?;
    Ok(if align { m.ate_aligned_m } else { m.ate_m })
}

/// The relative pose error over each 5 m of true path, RMS: `{"rpe_pct": translation
/// in % of the distance, "rpe_deg": rotation}` (NaN for a path shorter than that).
#[pyfunction]
pub fn rpe<'py>(
    py: Python<'py>,
    truth: Arr2<'py>,
    estimate: Arr2<'py>,
) -> PyResult<Bound<'py, PyDict>> {
    let m = run_metrics(truth, estimate, py)?;
    let d = PyDict::new(py);
    d.set_item("rpe_pct", m.rpe_pct)?;
    d.set_item("rpe_deg", m.rpe_deg)?;
    d.set_item("distance_m", odocab_eval::metrics::RPE_DISTANCE_M)?;
    Ok(d)
}

/// The normalized estimation error squared of each sample: `e P⁻¹ eᵀ` with `e` the
/// (x, y, θ) error of `estimate` (n, 3) against `truth` (n, 3), θ wrapped, and `P` the
/// (n, 3, 3) covariance; NaN where `P` is not positive definite.
#[pyfunction]
pub fn nees<'py>(
    py: Python<'py>,
    truth: Arr2<'py>,
    estimate: Arr2<'py>,
    covariance: PyArrayLike3<'py, f64, AllowTypeChange>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (t, e, p) = (truth.as_array(), estimate.as_array(), covariance.as_array());
    if t.ncols() != 3 || e.ncols() != 3 || p.shape()[1..] != [3, 3] {
        return Err(PyValueError::new_err(
            "nees: expected truth and estimate (n, 3) and covariance (n, 3, 3)",
        ));
    }
    if t.nrows() != e.nrows() || t.nrows() != p.shape()[0] {
        return Err(PyValueError::new_err(format!(
            "nees: lengths differ: truth {}, estimate {}, covariance {}",
            t.nrows(),
            e.nrows(),
            p.shape()[0]
        )));
    }
    let out: Vec<f64> = (0..t.nrows())
        .map(|i| {
            let m = nalgebra::Matrix3::from_fn(|r, c| p[[i, r, c]]);
            let estimate = Estimate {
                time: Time::ZERO,
                pose: Pose2::new(e[[i, 0]], e[[i, 1]], e[[i, 2]]),
                covariance: Some(m),
            };
            let truth = Pose2::new(t[[i, 0]], t[[i, 1]], t[[i, 2]]);
            odocab_eval::metrics::nees(&estimate, truth).unwrap_or(f64::NAN)
        })
        .collect();
    Ok(PyArray1::from_vec(py, out))
}
