//! `Optimizer`: a study's Kriging loop on the library's state machine (`driver::AskTell`),
//! asked a round of designs at a time and told the values the caller computed, its state
//! saved and restored as JSON. This is how a user plugs in an evaluation of their own, or
//! drives gearsweep's loop from another framework.

use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::PyDict;

use gearsweep::dataset::StudyFile;
use gearsweep::design_loop::AskTell;
use gearsweep::model::{GearboxParams, ParamKey};

use crate::convert::to_python;
use crate::error::bad;
use crate::error::library;
use crate::gearbox::{Count, Real};
use crate::interrupt::interruptible;
use crate::study::Study;

/// A Kriging loop over a study's design variables.
#[pyclass(module = "gearsweep")]
pub struct Optimizer {
    file: StudyFile,
    inner: AskTell,
    /// The designs of the round asked and not yet told.
    pending: Option<Vec<GearboxParams>>,
}

#[pymethods]
impl Optimizer {
    /// Starts the loop of `study`'s `[optimize]` (Kriging) from its complete dataset `data`
    /// (default `[output] dir`), `batch` designs a round (default the study's). With no
    /// `data` and no dataset in `[output] dir` it starts from nothing: the first `ask()`
    /// returns the study's own variants (its sampling), all of them, and the loop goes on
    /// from their values as it would from their dataset.
    #[new]
    #[pyo3(signature = (study, data=None, batch=None))]
    fn new(
        py: Python<'_>,
        study: PyRef<'_, Study>,
        data: Option<PathBuf>,
        batch: Option<Count>,
    ) -> PyResult<Optimizer> {
        let file = study.file().clone();
        let batch = batch.map(Count::usize);
        let inner = py
            .detach(|| AskTell::start(&file, data.as_deref(), batch))
            .map_err(library)?;
        Ok(Optimizer {
            file,
            inner,
            pending: None,
        })
    }

    /// The loop saved by `state()`, for the same study (BadInput for another's).
    #[staticmethod]
    fn from_state(study: PyRef<'_, Study>, state: &str) -> PyResult<Optimizer> {
        let file = study.file().clone();
        let inner = AskTell::from_json(&file, state).map_err(library)?;
        Ok(Optimizer {
            file,
            inner,
            pending: None,
        })
    }

    /// The loop's state as a JSON string (a round asked and not told is asked again).
    fn state(&self) -> String {
        self.inner.to_json()
    }

    /// Designs a round.
    #[getter]
    fn batch(&self) -> usize {
        self.inner.batch()
    }

    /// The keys of every design, in order.
    #[getter]
    fn keys(&self) -> Vec<String> {
        self.inner.keys().iter().map(|k| k.name()).collect()
    }

    /// The next round's designs, each a dict of key to value (the same until told); an
    /// empty list once the loop has stopped (why: `outcome()["stop"]`). `n` proposals
    /// (default the loop's batch, which `n` then becomes); the study's own variants, all of
    /// them, in round 0 of a loop started from nothing.
    #[pyo3(signature = (n=None))]
    fn ask<'py>(&mut self, py: Python<'py>, n: Option<Count>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let n = n.map(Count::usize);
        let (inner, file) = (&mut self.inner, &self.file);
        let designs = py
            .detach(|| inner.ask(file, n))
            .map_err(library)?
            .unwrap_or_default();
        let keys = self.inner.keys();
        let dicts = designs
            .iter()
            .map(|d| design_dict(py, &keys, d))
            .collect::<PyResult<Vec<_>>>()?;
        self.pending = Some(designs);
        Ok(dicts)
    }

    /// Tells the values of the designs asked (in their order; None for a run that failed).
    #[pyo3(signature = (designs, values))]
    fn tell(
        &mut self,
        py: Python<'_>,
        designs: Vec<Bound<'_, PyDict>>,
        values: Vec<Option<Real>>,
    ) -> PyResult<()> {
        let values: Vec<Option<f64>> = values.into_iter().map(|v| v.map(|r| r.0)).collect();
        self.check_asked(&designs)?;
        if values.len() != designs.len() {
            return Err(bad(format!(
                "tell(): {} designs but {} values; give one value (or None) per design",
                designs.len(),
                values.len()
            )));
        }
        let (inner, file) = (&mut self.inner, &self.file);
        py.detach(|| inner.tell(file, &values)).map_err(library)?;
        self.pending = None;
        Ok(())
    }

    /// The study's own true model of the designs asked (its analysis settings and metric),
    /// what `gearsweep optimize` evaluates: for a loop that brings no evaluation of its own.
    fn evaluate(
        &self,
        py: Python<'_>,
        designs: Vec<Bound<'_, PyDict>>,
    ) -> PyResult<Vec<Option<f64>>> {
        self.check_asked(&designs)?;
        let asked = self.pending.as_deref().unwrap_or_default();
        let (inner, file) = (&self.inner, &self.file);
        interruptible(py, || inner.evaluate(file, asked))
    }

    /// The loop's result so far: its rounds, the best design (`best`), why it stopped
    /// (`stop`, None while it goes on), the evaluations made.
    fn outcome<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let outcome = self.inner.outcome(&self.file).map_err(library)?;
        let d = to_python(py, &outcome)?;
        if let Some(best) = &outcome.best {
            let design = self.inner.design_at(&self.file, &best.u);
            d.get_item("best")?
                .set_item("design", design_dict(py, &self.inner.keys(), &design)?)?;
        }
        Ok(d)
    }
}

impl Optimizer {
    /// Refuses designs that are not the round asked, in order.
    fn check_asked(&self, designs: &[Bound<'_, PyDict>]) -> PyResult<()> {
        let asked = self
            .pending
            .as_ref()
            .ok_or_else(|| bad("nothing was asked: call ask() first"))?;
        if designs.len() != asked.len() {
            return Err(bad(format!(
                "{} designs were asked, got {}; give the designs ask() returned, in order",
                asked.len(),
                designs.len()
            )));
        }
        let keys = self.inner.keys();
        let shown = |v: Option<f64>| v.map_or("nothing".to_string(), |x| x.to_string());
        for (i, (d, a)) in designs.iter().zip(asked).enumerate() {
            if d.len() != keys.len() {
                let names: Vec<String> = keys.iter().map(|k| k.name()).collect();
                return Err(bad(format!(
                    "design {i} has {} keys, but a design of this loop has exactly {}: {}; give the designs ask() returned, in order",
                    d.len(),
                    keys.len(),
                    names.join(", ")
                )));
            }
            for k in &keys {
                let given: Option<f64> = d.get_item(k.name())?.and_then(|v| v.extract().ok());
                if given != k.value_in(a) {
                    return Err(bad(format!(
                        "design {i} is not the one asked ({} = {}, asked {}); give the designs ask() returned, in order",
                        k.name(),
                        shown(given),
                        shown(k.value_in(a))
                    )));
                }
            }
        }
        Ok(())
    }
}

/// A design as a dict of `keys` to their values.
fn design_dict<'py>(
    py: Python<'py>,
    keys: &[ParamKey],
    design: &GearboxParams,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for k in keys {
        d.set_item(k.name(), k.value_in(design))?;
    }
    Ok(d)
}
