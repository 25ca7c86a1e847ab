//! `simulate`: one run of one gearbox, as the command line's `simulate`, and its answer as a
//! `Simulation` whose arrays are numpy arrays.

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use gearsweep::chart::spectrum::AmplitudeScale;
use gearsweep::command::simulate::{SimulateAnswer, SimulateJob};
use gearsweep::simulation::{Signal, SimulationOptions};
use gearsweep::solver::Method;
use gearsweep::util::named::Named;

use crate::convert::{array, to_python};
use crate::error::{bad, library};
use crate::gearbox::{params, Real};
use crate::interrupt::interruptible;

/// Runs one simulation: `simulate --json` with these arguments.
#[pyfunction]
#[pyo3(signature = (preset="seed", set=None, t_end=None, method="auto", signal=None, orbits=false, **models))]
#[allow(clippy::too_many_arguments)]
pub fn simulate<'py>(
    py: Python<'py>,
    preset: &str,
    set: Option<&Bound<'py, PyDict>>,
    t_end: Option<Real>,
    method: &str,
    signal: Option<&str>,
    orbits: bool,
    models: Option<&Bound<'py, PyDict>>,
) -> PyResult<Simulation> {
    let (preset, p) = params(preset, set, models, "simulate")?;
    let mut o = SimulationOptions::default();
    o.t_end = t_end.map_or(o.t_end, |r| r.0);
    o.method = Method::parse_name(method).map_err(|e| bad(format!("method=: {e}")))?;
    if let Some(s) = signal {
        o.signal = s
            .parse::<Signal>()
            .map_err(|e| bad(format!("signal=: {e}")))?;
    }
    let job = SimulateJob::new(preset, p, o, AmplitudeScale::Log, orbits).map_err(library)?;
    let answer = interruptible(py, || job.run())?.map_err(library)?;
    Ok(Simulation { answer })
}

/// A time series: times (s) and values.
type Series<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

/// One simulation's answer.
#[pyclass(module = "gearsweep")]
pub struct Simulation {
    answer: SimulateAnswer,
}

#[pymethods]
impl Simulation {
    /// The steady window's metrics (dynamic factors, RMS, extreme forces), as in
    /// `simulate --json`; None when the run ended early.
    #[getter]
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.answer.json["metrics"])
    }

    /// Natural frequencies of the engaged gearbox, Hz, lowest first.
    #[getter]
    fn natural_hz<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, self.answer.report.modal.natural_frequencies_hz())
    }

    /// The steady window's amplitude spectrum: `freq_hz` (Hz) and `amplitude` (the signal's
    /// unit), numpy arrays; None when the run ended before the window.
    #[getter]
    fn spectrum<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(s) = &self.answer.report.spectrum else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        let freq = (0..s.amplitude.len()).map(|k| s.freq(k)).collect();
        d.set_item("freq_hz", array(py, freq))?;
        d.set_item("amplitude", array(py, s.amplitude.clone()))?;
        Ok(Some(d))
    }

    /// The spectrum's peaks, largest first: dicts of freq_hz, amplitude, rel_amplitude, label.
    #[getter]
    fn peaks<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.answer.json["peaks"])
    }

    /// The run's status: "ok", or why it ended early ("unstable", ...).
    #[getter]
    fn status(&self) -> &'static str {
        self.answer.report.status.name()
    }

    /// True when the run completed without diverging (status "ok").
    #[getter]
    fn stable(&self) -> bool {
        self.answer.report.status.is_ok()
    }

    /// The kept time series of `signal` (default the run's): times t (s) and values x (the
    /// signal's unit), numpy arrays. A run keeps one signal: pass `signal=` to simulate() for
    /// another.
    #[pyo3(signature = (signal=None))]
    fn time_series<'py>(&self, py: Python<'py>, signal: Option<&str>) -> PyResult<Series<'py>> {
        let series = &self.answer.report.series;
        if let Some(s) = signal {
            let wanted = s
                .parse::<Signal>()
                .map_err(|e| bad(format!("signal=: {e}")))?;
            if wanted != series.signal {
                return Err(bad(format!(
                    "signal=: this run kept {}; pass signal=\"{}\" to simulate() to keep that one",
                    series.signal.name(),
                    wanted.name()
                )));
            }
        }
        let t = (0..series.values.len()).map(|k| series.time(k)).collect();
        Ok((array(py, t), array(py, series.values.clone())))
    }

    /// The whole answer as `simulate --json` prints it.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.answer.json)
    }

    fn __repr__(&self) -> String {
        let r = &self.answer.report;
        format!(
            "<Simulation status={} natural_hz={:?} peaks={}>",
            r.status.name(),
            r.modal
                .natural_frequencies_hz()
                .iter()
                .map(|f| (f * 100.0).round() / 100.0)
                .collect::<Vec<_>>(),
            r.peaks.len()
        )
    }
}
