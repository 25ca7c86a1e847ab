//! Running a study: its variants fanned across the current rayon pool a chunk at a time, each
//! chunk handed in index order to a [`Sink`] (a dataset folder, memory), progress told to an
//! [`Observer`]. The command line installs its thread pool and supplies a progress bar.

use crate::util::error_kind::ErrorKind;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use rayon::prelude::*;

use crate::dataset::{DatasetError, DatasetWriter};
use crate::row::VariantResult;
use crate::solver::lanes::LANES;
use crate::study::Study;
use crate::util::interrupt;
use crate::variant_run::run_variants;

pub mod progress;

/// Where the results of a run go.
pub trait Sink {
    /// Whether variant `index` is already there (a resumed run skips it).
    fn is_done(&self, index: u64) -> bool;
    /// Takes one chunk of results, in index order.
    fn accept(&mut self, results: Vec<VariantResult>) -> Result<(), DatasetError>;
}

impl Sink for DatasetWriter {
    fn is_done(&self, index: u64) -> bool {
        DatasetWriter::is_done(self, index)
    }

    fn accept(&mut self, results: Vec<VariantResult>) -> Result<(), DatasetError> {
        self.write(&results)
    }
}

/// Results kept in memory, in index order.
#[derive(Debug, Default)]
pub struct MemorySink {
    pub results: Vec<VariantResult>,
}

impl Sink for MemorySink {
    fn is_done(&self, _index: u64) -> bool {
        false
    }

    fn accept(&mut self, results: Vec<VariantResult>) -> Result<(), DatasetError> {
        self.results.extend(results);
        Ok(())
    }
}

/// Told of a run's progress.
pub trait Observer {
    /// `n` more variants are done and written.
    fn advanced(&mut self, n: u64);
}

/// An observer that ignores everything.
pub struct Silent;

impl Observer for Silent {
    fn advanced(&mut self, _n: u64) {}
}

/// What a run did.
#[derive(Debug, Clone, Default)]
pub struct RunSummary {
    /// Variants run (not those already done).
    pub ran: u64,
    /// Variants per row status name.
    pub statuses: BTreeMap<&'static str, u64>,
    /// Wall time, s.
    pub seconds: f64,
    /// Whether the run was stopped before its last variant (by [`run_study_until`]'s flag);
    /// every variant that ran is in the sink, and a resumed run does the rest.
    pub stopped: bool,
}

/// Runs the variants of `range` that `sink` does not have yet, `study.output.chunk_size` at a
/// time, on the current rayon pool.
pub fn run_study(
    study: &Study,
    range: (u64, u64),
    sink: &mut dyn Sink,
    observer: &mut dyn Observer,
) -> Result<RunSummary, DatasetError> {
    run_study_until(study, range, sink, observer, &AtomicBool::new(false))
}

/// [`run_study`], stopping soon after `stop` is set (by another thread): variants not yet
/// started are skipped, those running finish, and every finished one goes to the sink before
/// the run returns, so that nothing computed is lost. The user's request to stop
/// (`util::interrupt`) stops it as `stop` does, and also cuts the running variants short:
/// those are dropped, not written.
pub fn run_study_until(
    study: &Study,
    range: (u64, u64),
    sink: &mut dyn Sink,
    observer: &mut dyn Observer,
    stop: &AtomicBool,
) -> Result<RunSummary, DatasetError> {
    let started = Instant::now();
    let mut summary = RunSummary::default();
    let chunk_size = study.output.chunk_size as usize;
    let mut next = range.0;
    while !summary.stopped {
        let mut chunk = Vec::with_capacity(chunk_size);
        while next < range.1 && chunk.len() < chunk_size {
            if !sink.is_done(next) {
                chunk.push(next);
            }
            next += 1;
        }
        if chunk.is_empty() {
            break;
        }
        // Variants a lane group at a time (four integrated together where they can be);
        // results come back in index order whatever the threads did.
        let results: Vec<VariantResult> = chunk
            .par_chunks(LANES)
            .flat_map_iter(|group| {
                let stopping = || stop.load(Ordering::Relaxed) || interrupt::requested();
                if stopping() {
                    return Vec::new();
                }
                let results = run_variants(study, group);
                // Runs that overlapped the user's request may have been cut short by it:
                // never kept, so that a resumed run computes them afresh.
                match interrupt::requested() {
                    true => Vec::new(),
                    false => results,
                }
            })
            .collect();
        summary.stopped = results.len() < chunk.len();
        for r in &results {
            *summary.statuses.entry(r.row.status.name()).or_default() += 1;
        }
        let ran = results.len() as u64;
        sink.accept(results)?;
        summary.ran += ran;
        if ran > 0 {
            observer.advanced(ran);
        }
    }
    summary.seconds = started.elapsed().as_secs_f64();
    Ok(summary)
}

/// Most worker threads: more than any machine has cores is a typo.
pub const MAX_THREADS: usize = 1024;

/// A worker pool that cannot be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ThreadsError {
    #[error("{0} must be between 1 and {MAX_THREADS}")]
    OutOfRange(usize),
    #[error("cannot start the worker threads: {0}")]
    Pool(#[from] rayon::ThreadPoolBuildError),
}

impl ThreadsError {
    /// A thread count out of range is the request's; a pool that cannot start, the machine's.
    pub fn kind(&self) -> ErrorKind {
        match self {
            ThreadsError::OutOfRange(_) => ErrorKind::BadInput,
            ThreadsError::Pool(_) => ErrorKind::Internal,
        }
    }
}

/// A pool of `threads` workers (default: all logical CPUs), for [`run_study`] to run in.
pub fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool, ThreadsError> {
    let threads =
        threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if threads == 0 || threads > MAX_THREADS {
        return Err(ThreadsError::OutOfRange(threads));
    }
    Ok(rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?)
}
