//! Why a dataset or an output folder could not be read or written, with the path and what
//! to do. Every variant but [`DatasetError::Io`] and [`DatasetError::Internal`] is bad input:
//! nothing was written.

use std::path::PathBuf;

use thiserror::Error;

use crate::util::error_kind::ErrorKind;
use crate::util::option_style::{frontend, spelled};

/// Who is writing a dataset, or that nobody is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Writer {
    /// A live process holds the folder's lock; its own description (pid, host, start).
    Running { holder: String },
    /// Nobody: the run that wrote it ended (or was killed) before finishing.
    Stopped,
}

impl std::fmt::Display for Writer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Writer::Running { holder } => write!(f, "being written now by {holder}"),
            Writer::Stopped => write!(f, "its run was stopped before it finished"),
        }
    }
}

/// The identities of a study and of a dataset that are not its, and the first setting in
/// which they differ (boxed: an error stays small to pass around).
#[derive(Debug)]
pub struct Mismatch {
    /// The study's identity.
    pub expected: String,
    /// The dataset's (or a part's).
    pub found: String,
    /// ": first difference ..." where the dataset's study copy tells it, else "".
    pub difference: String,
}

impl Mismatch {
    pub fn new(expected: &str, found: &str) -> Box<Mismatch> {
        Box::new(Mismatch {
            expected: expected.to_string(),
            found: found.to_string(),
            difference: String::new(),
        })
    }
}

/// A dataset or output folder refused, or an I/O failure.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum DatasetError {
    /// Reading or writing a file failed (not the user's input).
    #[error("{context}: {source}")]
    Io {
        context: String,
        #[source]
        source: std::io::Error,
    },
    /// A study file that cannot be read or does not validate.
    #[error("{path}: {message}")]
    StudyFile { path: PathBuf, message: String },
    /// A path that must be a folder is a file.
    #[error(
        "{} {path} is a file, not a folder; choose a new or empty folder",
        spelled(flag)
    )]
    NotAFolder { flag: &'static str, path: PathBuf },
    /// A folder, or an entry of one, is a symbolic link.
    #[error("{path} is a symbolic link; gearsweep writes only into folders it made itself. Remove the link or choose another {}", spelled(flag))]
    Link { flag: &'static str, path: PathBuf },
    /// A folder holding a file gearsweep did not write there.
    #[error("{dir} is not a gearsweep {kind} folder (it holds '{name}', which gearsweep did not write); choose a new or empty {}", spelled(flag))]
    Foreign {
        flag: &'static str,
        kind: &'static str,
        dir: PathBuf,
        name: String,
    },
    /// A folder that cannot be created or written (read-only, no permission).
    #[error("cannot write into {dir}: {source}; choose a folder you can write")]
    Unwritable {
        dir: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Another gearsweep holds the folder's lock.
    #[error("{dir} is being written by another gearsweep ({holder}); wait for it to finish, or choose another folder")]
    Locked { dir: PathBuf, holder: String },
    /// Not a dataset (no manifest, unreadable manifest, no results).
    #[error("{dir} is not a gearsweep dataset: {why}")]
    NotADataset { dir: PathBuf, why: String },
    /// A dataset made by another study, or by this one before an edit that changes rows (of
    /// it or of a file it reads). `difference` names the first such setting where the
    /// dataset's study copy tells it ("" where it cannot).
    #[error("{dir} was made by another study, or by this one before an edit that changes its rows{} (dataset {}, study {}); its rows are not this study's. Comments, the name, the description, [optimize] and the output folder do not count. Run the study into another folder, or give the study it was run from", .mismatch.difference, .mismatch.found, .mismatch.expected)]
    DifferentStudy {
        dir: PathBuf,
        mismatch: Box<Mismatch>,
    },
    /// Shard folders that were never merged.
    #[error("{dir} holds {shards} shard=I folders but no merged dataset; join them first with `gearsweep merge {dir}`")]
    Unmerged { dir: PathBuf, shards: usize },
    /// Fewer rows than the dataset's variant range.
    #[error("{dir} holds {done} of its {expected} variants ({writer}); finish it with `{}`", frontend().run_study(true, Some(&dir.display().to_string())))]
    Incomplete {
        dir: PathBuf,
        done: u64,
        expected: u64,
        writer: Writer,
    },
    /// `run` into a folder with results, without `--resume`.
    #[error("{dir} already holds results; pass {} to complete it, or choose another {}", frontend().switch("resume"), frontend().name("out"))]
    HasResults { dir: PathBuf },
    /// A part file that is not a whole Parquet table of this dataset.
    #[error("{path} is not a readable part of this dataset ({why}); it may be truncated or copied from elsewhere: remove it and complete the dataset with `{}`", frontend().run_study(true, None))]
    BadPart { path: PathBuf, why: String },
    /// A variant index present twice, or outside the dataset's range.
    #[error("{dir}: {why}; the dataset is mixed. Run the study into a new folder")]
    Mixed { dir: PathBuf, why: String },
    /// A column missing or of the wrong type.
    #[error("{dir}: {why}")]
    Column { dir: PathBuf, why: String },
    /// An earlier run's state that this run would silently discard.
    #[error("{dir} holds the state of an optimization that did not finish; pass {} to continue it, or choose another {} (or remove {dir})", frontend().switch("resume"), frontend().name("out"))]
    Unfinished { dir: PathBuf },
    /// A shard that is not I/N, shard variables that disagree, shards that cannot be merged.
    #[error("{0}")]
    Shard(String),
    /// A failure that is gearsweep's, not the input's.
    #[error("{0}")]
    Internal(String),
}

impl DatasetError {
    /// Whether the error is the input's (exit 2), not the machine's.
    pub fn is_bad_input(&self) -> bool {
        self.kind() == ErrorKind::BadInput
    }

    /// The kind of failure: a file that cannot be read or written is the machine's, a
    /// broken invariant gearsweep's own, everything else the request's.
    pub fn kind(&self) -> ErrorKind {
        match self {
            DatasetError::Io { .. } => ErrorKind::Io,
            DatasetError::Internal(_) => ErrorKind::Internal,
            _ => ErrorKind::BadInput,
        }
    }

    /// An I/O error with the operation and path it concerned.
    pub fn io(context: impl Into<String>) -> impl FnOnce(std::io::Error) -> DatasetError {
        let context = context.into();
        move |source| DatasetError::Io { context, source }
    }
}
