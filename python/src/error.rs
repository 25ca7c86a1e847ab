//! gearsweep's errors as Python exceptions: `GearsweepError`, and its subclass `BadInput` for
//! a request at fault (nothing was computed or written). The message is the command line's,
//! with an option named as its keyword argument (`speed_range=`, `set["KEY"]`).

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

use gearsweep::command::{CommandError, OptionStyle};
use gearsweep::dataset::DatasetError;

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

/// A command's error: `BadInput` when the request was at fault.
pub fn command(e: CommandError) -> PyErr {
    match e {
        CommandError::Dataset(d) => dataset(d),
        e if e.is_bad_input() => BadInput::new_err(e.describe(OptionStyle::Keyword)),
        e => GearsweepError::new_err(e.to_string()),
    }
}

/// A dataset's or study file's error: `BadInput` when the input was at fault.
pub fn dataset(e: DatasetError) -> PyErr {
    if e.is_bad_input() {
        BadInput::new_err(e.to_string())
    } else {
        GearsweepError::new_err(e.to_string())
    }
}

/// Any other error of the library, as a `GearsweepError`.
pub fn other(e: impl std::fmt::Display) -> PyErr {
    GearsweepError::new_err(e.to_string())
}
