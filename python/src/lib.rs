//! The compiled half of gearsweep's Python package (`gearsweep._gearsweep`; python/pysrc/
//! gearsweep re-exports it). Each function builds the library's own request from keyword
//! arguments, runs it with the GIL released (Ctrl-C stopping the long ones), and returns its answer: the same JSON the
//! command line prints, as Python values, or arrays where the data are arrays. No
//! computation lives here.

mod arrow;
mod commands;
mod convert;
mod error;
mod gearbox;
mod interrupt;
mod optimizer;
mod simulation;
mod study;

use pyo3::prelude::*;

#[pymodule]
fn _gearsweep(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // Every library message that names an option or a step now spells Python's.
    gearsweep::util::option_style::set_frontend(
        gearsweep::util::option_style::OptionStyle::Keyword,
    );
    error::register(m)?;
    // GEARSWEEP_CPU as the command line takes it: a value that is no path fails the import.
    gearsweep::command::choose_cpu_path().map_err(error::library)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(commands::keys, m)?)?;
    m.add_function(wrap_pyfunction!(commands::modes, m)?)?;
    m.add_function(wrap_pyfunction!(commands::intervals, m)?)?;
    m.add_function(wrap_pyfunction!(commands::response, m)?)?;
    m.add_function(wrap_pyfunction!(simulation::simulate, m)?)?;
    m.add_class::<simulation::Simulation>()?;
    m.add_class::<study::Study>()?;
    m.add_class::<optimizer::Optimizer>()?;
    m.add_class::<arrow::Variants>()?;
    Ok(())
}
