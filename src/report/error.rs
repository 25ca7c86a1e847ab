//! Why a report could not be made.

use crate::util::error_kind::ErrorKind;
use std::path::PathBuf;

use thiserror::Error;

use crate::chart::ChartError;
use crate::dataset::DatasetError;

/// Why a report could not be made.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ReportError {
    #[error(transparent)]
    Dataset(#[from] DatasetError),
    /// The dataset's own study copy is missing or unreadable.
    #[error("{0} with --study FILE")]
    NeedsStudy(Box<DatasetError>),
    /// The study given is not the one the dataset was run from.
    #[error("{study} is not the study {dir} was run from: {source}")]
    WrongStudy {
        study: PathBuf,
        dir: PathBuf,
        #[source]
        source: Box<DatasetError>,
    },
    /// A metric asked for that is no numeric column.
    #[error("--metric {metric}: {why}; give a numeric column of {dir}/variants, e.g. dynamic_factor_max, critical_margin, signal_rms, amp_f_m1")]
    Metric {
        metric: String,
        why: String,
        dir: PathBuf,
    },
    /// A column the page needs is missing (a dataset of another kind).
    #[error("{dir}: {why}")]
    Column { dir: PathBuf, why: String },
    #[error("drawing a report chart: {0}")]
    Chart(#[from] ChartError),
}

impl ReportError {
    /// Whether the request was at fault (nothing was written).
    pub fn is_bad_input(&self) -> bool {
        self.kind() == ErrorKind::BadInput
    }

    /// The kind of failure: a dataset's or chart's their own, every other the request's.
    pub fn kind(&self) -> ErrorKind {
        match self {
            ReportError::Dataset(e) => e.kind(),
            ReportError::Chart(e) => e.kind(),
            _ => ErrorKind::BadInput,
        }
    }
}
