//! Why a study's optimization could not be driven. Every variant but a dataset's I/O failure
//! is bad input: nothing was written.

use std::path::PathBuf;

use thiserror::Error;

use crate::dataset::DatasetError;
use crate::optimize::kriging::KrigingError;
use crate::optimize::OptimizeError;

/// An optimization refused or failed.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum DriverError {
    #[error(transparent)]
    Dataset(#[from] DatasetError),
    /// A brute-force dataset that cannot be read.
    #[error("{what}: {source}")]
    Compare {
        what: String,
        #[source]
        source: DatasetError,
    },
    /// The study has no `[optimize]` section.
    #[error(
        "{path} has no [optimize] section; add one with at least `metric` (see docs/analysis.md)"
    )]
    NoSection { path: PathBuf },
    /// A setting the drive or the surrogate cannot take.
    #[error("{0}")]
    Setting(String),
    /// A dataset without a column the optimization reads.
    #[error("{what}: {why}; was it written by this version of gearsweep run, over the same design variables and metric?")]
    Column { what: String, why: String },
    /// A brute force with no feasible row.
    #[error("{what}: no feasible row (in the box, within the budgets, clear of resonance); is it a study over the same variables?")]
    NoFeasibleRow { what: String },
    /// A brute force over another gearbox or other settings.
    #[error("{what}: its study '{other}' has another {differs} than '{study}'; a brute force is compared only over the same gearbox and settings")]
    OtherGearbox {
        what: String,
        other: String,
        study: String,
        differs: &'static str,
    },
    /// A saved state that cannot be used.
    #[error("{path}: {why}")]
    State { path: PathBuf, why: String },
    /// A round's results that are not the round's.
    #[error("{dir}: {why}; these results are not the round's")]
    NotTheRound { dir: PathBuf, why: String },
    /// The round's study edited after `--ask` wrote it.
    #[error("{path} is not the study --ask wrote for round {round} (it was edited since); its results cannot be told. Restore it, or start the loop afresh in another --out")]
    RoundEdited { path: PathBuf, round: usize },
    /// A round not yet run.
    #[error("{why}; run round {round} with `gearsweep run {study}` (or `gearsweep slurm` and `merge`) before --tell")]
    RoundNotRun {
        why: String,
        round: usize,
        study: PathBuf,
    },
    #[error("optimization failed: {0}")]
    Kriging(#[from] KrigingError),
    #[error("optimization failed: {0}")]
    Optimize(#[from] OptimizeError),
}

impl DriverError {
    /// Whether the error is the input's (exit 2), not the machine's.
    pub fn is_bad_input(&self) -> bool {
        match self {
            DriverError::Dataset(e) | DriverError::Compare { source: e, .. } => e.is_bad_input(),
            _ => true,
        }
    }
}
