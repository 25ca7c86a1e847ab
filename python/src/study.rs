//! `Study`: a study file loaded and checked by the library, run into its dataset folder by
//! the library's runner (the GIL released, Ctrl-C stopping it with every finished variant
//! kept), and its
//! dataset read back through the library's verified `Dataset::open`.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use pyo3::prelude::*;
use pyo3::types::PyBool;

use gearsweep::command::describe::describe;
use gearsweep::command::optimize::run_and_write;
use gearsweep::command::run::StudyRun;
use gearsweep::dataset::{Dataset, ReadPolicy, Resume, StudyFile};
use gearsweep::design_loop::{Drive, Finished, Optimization, Request};
use gearsweep::optimize::SurrogateKind;
use gearsweep::runner::progress::Progress;
use gearsweep::runner::{thread_pool, Observer, Silent};
use gearsweep::util::named::Named;

use crate::arrow::Variants;
use crate::error::{bad, library, other};
use crate::gearbox::Count;
use crate::interrupt::interruptible;

/// A study file, loaded and validated.
#[pyclass(module = "gearsweep")]
pub struct Study {
    file: StudyFile,
}

/// Progress told to a Python callable as `callback(done, total)`; an exception it raises
/// stops the run and is raised by `Study.run`.
struct Callback {
    callback: Py<PyAny>,
    done: u64,
    total: u64,
    stop: Arc<AtomicBool>,
    raised: Option<PyErr>,
}

impl Observer for Callback {
    fn advanced(&mut self, n: u64) {
        self.done += n;
        let (done, total) = (self.done, self.total);
        if let Err(e) = Python::attach(|py| self.callback.call1(py, (done, total))) {
            self.stop.store(true, Ordering::Relaxed);
            self.raised.get_or_insert(e);
        }
    }
}

impl Study {
    /// The study file.
    pub fn file(&self) -> &StudyFile {
        &self.file
    }
}

#[pymethods]
impl Study {
    /// Loads and validates the study file at `path` (BadInput naming the line when it is
    /// wrong).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Study> {
        StudyFile::load(&path)
            .map(|file| Study { file })
            .map_err(library)
    }

    /// The number of variants the study describes.
    #[getter]
    fn variants(&self) -> u64 {
        self.file.study.variant_count()
    }

    /// The study's name.
    #[getter]
    fn name(&self) -> String {
        self.file.study.name.clone()
    }

    /// The dataset folder a run writes by default (`[output] dir`).
    #[getter]
    fn default_out(&self) -> PathBuf {
        PathBuf::from(&self.file.study.output.dir)
    }

    /// The study described in words, a line each, as `gearsweep check` prints it.
    fn check(&self) -> Vec<String> {
        describe(&self.file.study)
    }

    /// Runs the study into `out` (default `[output] dir`) on `threads` workers (default every
    /// logical CPU); `resume=True` keeps the variants already there and runs the rest.
    /// `progress`: True shows it on stderr, False shows nothing, a callable is called as
    /// `progress(done, total)`. Ctrl-C stops it within a step of each running variant
    /// (KeyboardInterrupt): every finished variant is kept, the ones cut short are not
    /// written, and `resume=True` does the rest. Returns the dataset folder.
    #[pyo3(signature = (out=None, threads=None, resume=false, progress=None))]
    fn run(
        &self,
        py: Python<'_>,
        out: Option<PathBuf>,
        threads: Option<Count>,
        resume: bool,
        progress: Option<Bound<'_, PyAny>>,
    ) -> PyResult<PathBuf> {
        let study = &self.file.study;
        let root = out.unwrap_or_else(|| PathBuf::from(&study.output.dir));
        let pool = pool(threads)?;
        let resume = if resume {
            Resume::Continue
        } else {
            Resume::Refuse
        };
        let mut run = StudyRun::open(&self.file, &root, None, resume).map_err(library)?;
        let total = run.remaining();
        let stop = Arc::new(AtomicBool::new(false));
        let mut shown: Option<Progress> = None;
        let mut callback: Option<Callback> = None;
        match progress {
            Some(p) if p.is_callable() => {
                callback = Some(Callback {
                    callback: p.unbind(),
                    done: 0,
                    total,
                    stop: stop.clone(),
                    raised: None,
                })
            }
            Some(p) if p.is_instance_of::<PyBool>() && !p.is_truthy()? => {}
            Some(p) if !p.is_instance_of::<PyBool>() => {
                return Err(bad(format!(
                    "progress=: {} is neither True, False nor a callable progress(done, total)",
                    p.repr().map(|s| s.to_string()).unwrap_or_default()
                )))
            }
            None | Some(_) => shown = Some(Progress::new(total, false)),
        }
        let mut silent = Silent;
        let observer: &mut (dyn Observer + Send) = match (&mut shown, &mut callback) {
            (Some(p), _) => p,
            (_, Some(c)) => c,
            _ => &mut silent,
        };
        let outcome = interruptible(py, || pool.install(|| run.run(observer, &stop)));
        if let Some(p) = &shown {
            p.finish();
        }
        outcome?.map_err(library)?;
        if let Some(e) = callback.and_then(|c| c.raised) {
            return Err(e);
        }
        Ok(run.dir().to_path_buf())
    }

    /// The dataset's variants as a `pyarrow.Table`, read through the library's verified
    /// `Dataset::open` (the folder must hold this study's results): `dir` defaults to
    /// `[output] dir`; `complete=False` reads a run in progress or interrupted. The table
    /// is handed over through the Arrow C stream, without a copy, with the files' schema.
    #[pyo3(signature = (dir=None, complete=true))]
    fn dataset<'py>(
        &self,
        py: Python<'py>,
        dir: Option<PathBuf>,
        complete: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let pa = py
            .import("pyarrow")
            .map_err(|_| bad("Study.dataset() returns a pyarrow.Table: pip install pyarrow (or take Study.arrow(), which any Arrow library reads)"))?;
        let variants = self.arrow(py, dir, complete)?;
        pa.call_method1("table", (variants,))
    }

    /// The dataset's variants as an Arrow table of any library's (`polars.DataFrame(v)`,
    /// `pyarrow.table(v)`, `duckdb.arrow(v)`: the Arrow PyCapsule protocol), read and checked
    /// as `dataset()` is, its buffers shared, not copied.
    #[pyo3(signature = (dir=None, complete=true))]
    fn arrow(&self, py: Python<'_>, dir: Option<PathBuf>, complete: bool) -> PyResult<Variants> {
        let dir = dir.unwrap_or_else(|| PathBuf::from(&self.file.study.output.dir));
        let policy = if complete {
            ReadPolicy::Complete
        } else {
            ReadPolicy::AllowIncomplete
        };
        let found = py
            .detach(|| Dataset::open(&dir, &self.file, policy))
            .map_err(library)?;
        Ok(Variants::new(found))
    }

    /// The study's `[optimize]` run to its answer, as `gearsweep optimize STUDY`: from its
    /// dataset `data` (default `[output] dir`, complete), with `surrogate` ("kriging" or
    /// "quadratic") in place of the study's, into `out` (default `DATA/optimize`: optimum.json,
    /// candidates.parquet and the charts). `resume=True` goes on from the state a Kriging loop
    /// saved after its last full round (after a Ctrl-C, or a killed run), as `--resume`.
    /// Returns optimum.json's content.
    #[pyo3(signature = (data=None, surrogate=None, out=None, threads=None, resume=false))]
    fn optimize<'py>(
        &self,
        py: Python<'py>,
        data: Option<PathBuf>,
        surrogate: Option<&str>,
        out: Option<PathBuf>,
        threads: Option<Count>,
        resume: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let surrogate = surrogate
            .map(SurrogateKind::parse_name)
            .transpose()
            .map_err(|e| bad(format!("surrogate=: {e}")))?;
        let request = Request {
            surrogate,
            drive: Drive::Local { resume },
            data,
            out,
            compare: None,
        };
        let pool = pool(threads)?;
        let opt = Optimization::prepare(&self.file, &request).map_err(library)?;
        let finished = interruptible(py, || pool.install(|| run_and_write(&opt, &mut |_| {})))?
            .map_err(library)?;
        let Finished::Answered(answer) = finished else {
            return Err(other("the loop asked for proposals without being asked to"));
        };
        // Written either way; no feasible design is the same GearsweepError as the command
        // line's exit 3.
        opt.verdict(&answer).map_err(library)?;
        crate::convert::to_python(py, &answer.optimum)
    }

    fn __repr__(&self) -> String {
        format!(
            "<Study '{}': {} variants, {}>",
            self.file.study.name,
            self.file.study.variant_count(),
            self.file.path.display()
        )
    }
}

/// A pool of `threads` workers (default every logical CPU).
fn pool(threads: Option<Count>) -> PyResult<rayon::ThreadPool> {
    thread_pool(threads.map(Count::usize)).map_err(library)
}
