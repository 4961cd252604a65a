//! Rust vectors as numpy arrays (the vector becomes the array's buffer: no copy), and
//! dicts of them.

use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A 1-D array owning `values`.
pub fn column<'py>(py: Python<'py>, values: Vec<f64>) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_vec(py, values)
}

/// An (n, 3) array owning `rows`' values.
pub fn rows3<'py>(py: Python<'py>, rows: Vec<[f64; 3]>) -> PyResult<Bound<'py, PyAny>> {
    let n = rows.len();
    let flat: Vec<f64> = rows.into_iter().flatten().collect();
    let a = Array2::from_shape_vec((n, 3), flat)
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
    Ok(a.into_pyarray(py).into_any())
}

/// An (n, 3, 3) array owning `m`'s values.
pub fn mats3<'py>(py: Python<'py>, m: Vec<[f64; 9]>) -> PyResult<Bound<'py, PyAny>> {
    let n = m.len();
    let flat: Vec<f64> = m.into_iter().flatten().collect();
    let a = Array3::from_shape_vec((n, 3, 3), flat)
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
    Ok(a.into_pyarray(py).into_any())
}

/// A dict of named columns, in their order.
pub fn table<'py>(py: Python<'py>, columns: Vec<(&str, Vec<f64>)>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, values) in columns {
        d.set_item(name, column(py, values))?;
    }
    Ok(d)
}
