//! Rust values as Python ones: serde values (the commands' JSON answers) through pythonize,
//! vectors as numpy arrays that take over the vector's buffer (no copy).

use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;

/// A serialisable answer as Python dicts, lists, floats and strings: exactly the JSON the
/// command line prints, read by `json.loads` (through serde_json's value, so a pair is a list
/// as in the JSON, not a tuple, and a NaN is None as the JSON's null).
pub fn to_python<'py, T: serde::Serialize + ?Sized>(
    py: Python<'py>,
    value: &T,
) -> PyResult<Bound<'py, PyAny>> {
    let json = serde_json::to_value(value).map_err(crate::error::other)?;
    pythonize::pythonize(py, &json).map_err(crate::error::other)
}

/// `values` as a numpy array owning their buffer.
pub fn array(py: Python<'_>, values: Vec<f64>) -> Bound<'_, PyArray1<f64>> {
    values.into_pyarray(py)
}
