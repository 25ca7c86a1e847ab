//! Why a study's optimization could not be driven, or found no design: [`DesignLoopError::kind`]
//! says which.

use std::path::PathBuf;

use thiserror::Error;

use crate::dataset::DatasetError;
use crate::optimize::kriging::KrigingError;
use crate::optimize::OptimizeError;
use crate::util::error_kind::ErrorKind;

/// An optimization refused or failed.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum DesignLoopError {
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
    #[error("{what}: its study '{other}' differs from '{study}' in {differs}; a brute force is compared only over the same gearbox and settings, varying nothing but the design variables")]
    OtherGearbox {
        what: String,
        other: String,
        study: String,
        differs: String,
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
    /// A value told for design `index` that the metric cannot take.
    #[error("the value told for design {index} is {value}, which the metric cannot take (finite, and positive under transform = \"log\"); tell None for a run that failed")]
    ToldValue { index: usize, value: f64 },
    /// A dataset with no row an optimization can use, and why.
    #[error("{what} has no row to optimize over among its {rows}: {why}")]
    NoUsableRow {
        what: String,
        rows: usize,
        why: NoRowCause,
    },
    /// The loop ran, its answer was written to `out`, and no design is feasible.
    #[error("no feasible design completed a true run ({stop}); {advice}. The answer was still written to {out}")]
    NoFeasibleDesign {
        out: PathBuf,
        stop: String,
        advice: String,
    },
    #[error("optimization failed: {0}")]
    Kriging(#[from] KrigingError),
    #[error("optimization failed: {0}")]
    Optimize(#[from] OptimizeError),
}

impl DesignLoopError {
    /// Whether the error is the input's (exit 2), not the machine's.
    pub fn is_bad_input(&self) -> bool {
        self.kind() == ErrorKind::BadInput
    }

    /// The kind of failure: a loop that ran and found nothing feasible, or whose surrogate
    /// could not be fitted, found no answer; a dataset's failure is its own kind; every
    /// refusal of a setting, state or round is the request's.
    pub fn kind(&self) -> ErrorKind {
        match self {
            DesignLoopError::Dataset(e) | DesignLoopError::Compare { source: e, .. } => e.kind(),
            DesignLoopError::Kriging(e) => e.kind(),
            DesignLoopError::Optimize(e) => e.kind(),
            DesignLoopError::NoFeasibleDesign { .. } => ErrorKind::NoAnswer,
            // The design space's own answer: nothing there runs.
            DesignLoopError::NoUsableRow {
                why: NoRowCause::NoneCompleted { .. },
                ..
            } => ErrorKind::NoAnswer,
            _ => ErrorKind::BadInput,
        }
    }
}

/// Why a dataset has no row an optimization can use.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum NoRowCause {
    /// Every run failed or was unstable.
    NoneCompleted { failed: usize, unstable: usize },
    /// The metric is NaN wherever a run completed (an unresolved spectrum line).
    MetricNaN { metric: String },
    /// Completed rows miss a design value or a finite metric.
    MissingValues,
}

impl std::fmt::Display for NoRowCause {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            NoRowCause::NoneCompleted { failed, unstable } => write!(
                f,
                "{failed} failed and {unstable} are unstable; their status_reason column says why. Move the variable ranges away from the designs that fail"
            ),
            NoRowCause::MetricNaN { metric } => write!(
                f,
                "the metric {metric} is NaN in every completed row: the spectrum window cannot resolve that line (it lies within a bin of a stronger line, 0 Hz or Nyquist). Raise [simulation] nfft until it is resolved, or choose another metric"
            ),
            NoRowCause::MissingValues => write!(
                f,
                "every completed row lacks a design value or a finite metric; run the study again with this gearsweep"
            ),
        }
    }
}
