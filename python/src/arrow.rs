//! A dataset's variants as an Arrow PyCapsule (`__arrow_c_stream__`), the protocol pyarrow,
//! polars, pandas and DuckDB take a table through: the library's C stream
//! ([`gearsweep::dataset::ArrowStream`]) in a capsule, its buffers handed over, not copied.

use std::ffi::CString;

use pyo3::prelude::*;
use pyo3::types::PyCapsule;

use gearsweep::dataset::Dataset;

/// The capsule name the Arrow PyCapsule Interface gives a C stream.
const STREAM_CAPSULE: &str = "arrow_array_stream";

/// A study's dataset, read and checked, as an Arrow table any Arrow library takes without
/// a copy: `pyarrow.table(v)`, `polars.DataFrame(v)`, `duckdb.arrow(v)`.
#[pyclass(module = "gearsweep", frozen)]
pub struct Variants {
    dataset: Dataset,
}

impl Variants {
    pub fn new(dataset: Dataset) -> Variants {
        Variants { dataset }
    }
}

#[pymethods]
impl Variants {
    /// A fresh C stream of the table on every call (`requested_schema` is not applied: the
    /// table keeps the types of the dataset's files, as the protocol allows).
    #[pyo3(signature = (requested_schema=None))]
    fn __arrow_c_stream__<'py>(
        &self,
        py: Python<'py>,
        requested_schema: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyCapsule>> {
        let _ = requested_schema;
        let stream = self.dataset.arrow_stream().into_c_stream();
        let name = CString::new(STREAM_CAPSULE).expect("no NUL in the name");
        // A stream a consumer moved out is marked released; one never taken is released
        // when the capsule goes.
        PyCapsule::new_with_destructor(py, stream, Some(name), |stream, _| drop(stream))
    }

    fn __len__(&self) -> usize {
        self.dataset.rows()
    }

    fn __repr__(&self) -> String {
        format!("<gearsweep.Variants: {}>", self.dataset.describe())
    }
}
