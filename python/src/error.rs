//! gearsweep's errors as Python exceptions: `GearsweepError`, and its subclass `BadInput` for
//! a request at fault (nothing was computed or written). The message is the command line's,
//! with an option named as its keyword argument (`speed_range=`, `set["KEY"]`).

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

use gearsweep::error::{ErrorKind, OptionStyle};

create_exception!(
    gearsweep,
    GearsweepError,
    PyException,
    "A gearsweep computation failed; the message is the command line's."
);
create_exception!(
    gearsweep,
    BadInput,
    GearsweepError,
    "The request was at fault, and nothing was computed or written: the message names the key or argument."
);

/// Adds the exception types to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("GearsweepError", m.py().get_type::<GearsweepError>())?;
    m.add("BadInput", m.py().get_type::<BadInput>())?;
    Ok(())
}

/// A `BadInput` with `message`.
pub fn bad(message: impl Into<String>) -> PyErr {
    BadInput::new_err(message.into())
}

/// A library error as Python raises it: its one classification
/// ([`gearsweep::Error::kind`]) as the exception type, options named as keyword arguments.
pub fn library(e: impl Into<gearsweep::Error>) -> PyErr {
    let e = e.into();
    let message = e.describe(OptionStyle::Keyword);
    match e.kind() {
        ErrorKind::BadInput => BadInput::new_err(message),
        _ => GearsweepError::new_err(message),
    }
}

/// Any other error of the library, as a `GearsweepError`.
pub fn other(e: impl std::fmt::Display) -> PyErr {
    GearsweepError::new_err(e.to_string())
}
