//! Rust values as Python ones: serde values (the commands' JSON answers) through pythonize,
//! vectors as numpy arrays that take over the vector's buffer (no copy).

use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;

/// A serialisable answer as Python dicts, lists, floats and strings.
pub fn to_python<'py, T: serde::Serialize + ?Sized>(
    py: Python<'py>,
    value: &T,
) -> PyResult<Bound<'py, PyAny>> {
    pythonize::pythonize(py, value).map_err(crate::error::other)
}

/// `values` as a numpy array owning their buffer.
pub fn array(py: Python<'_>, values: Vec<f64>) -> Bound<'_, PyArray1<f64>> {
    values.into_pyarray(py)
}
