//! Datasets and output folders on disk: the guarantees of docs/studies.md ("What the dataset
//! guarantees") kept in one place, for every command and every program that uses the
//! library. This layer does I/O; the numerical layers below it do none.
//!
//! - [`study_file`]: a study file and its inputs read, validated, and their identity;
//! - [`atomic`]: every file written under a temporary name and renamed, honouring the umask;
//! - [`folder`]: the output-folder policy (ours only, no links, one writer, earlier outputs
//!   replaced whole) for every kind of output;
//! - [`replace`]: an output folder's set of outputs replaced whole (staged, then swapped in
//!   by a journalled commit that a later claim finishes);
//! - [`manifest`], [`parts`]: a dataset's manifest and Parquet parts;
//! - [`open`]: [`Dataset::open`], the one way a dataset is read, identity and completeness
//!   checked;
//! - [`writer`]: the one writer of a dataset folder, resumable;
//! - [`shard`], [`merge`]: slices of a study for clusters, and their join.

pub mod arrow;
pub mod atomic;
mod error;
pub mod folder;
pub mod identity;
mod kind;
pub mod manifest;
pub mod merge;
pub mod open;
pub mod parts;
pub mod replace;
pub mod shard;
pub mod study_file;
pub mod writer;

pub use arrow::ArrowStream;
pub use atomic::write_atomic;
pub(crate) use atomic::{read_files, through_scratch_file, write_with};
pub use error::{DatasetError, Mismatch, Writer};
pub use folder::{OutputFolder, OutputKind};
pub use manifest::Manifest;
pub use merge::{merge_shards, MergeSummary};
pub use open::{Completeness, Dataset, ReadPolicy, Usable};
pub use replace::Staging;
pub use shard::{Shard, ShardSource};
pub use study_file::StudyFile;
pub use writer::{DatasetWriter, Resume};

/// Folder of the one-row-per-variant table inside a dataset.
pub const VARIANTS: &str = "variants";
/// Folder of the spectra table.
pub const SPECTRA: &str = "spectra";
/// The manifest a run writes.
pub const MANIFEST: &str = "manifest.json";
/// The copy of the study file a run keeps beside its results.
pub const STUDY_COPY: &str = "study.toml";
