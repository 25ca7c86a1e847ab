//! Reading a dataset: the one way any command or program reads what `gearsweep run` wrote.
//! [`Dataset::open`] checks the identity of the manifest and of every part against the study,
//! that each variant is there once and belongs to the folder's range, and who is writing;
//! it says whether the dataset is complete, incomplete (being written or stopped) or merged.

use std::path::{Path, PathBuf};

use polars::prelude::{DataFrame, SortMultipleOptions};

use super::error::Mismatch;
use super::folder::writer;
use super::manifest::Manifest;
use super::parts::{self, concat_parts, part_identity};
use super::{DatasetError, StudyFile, Writer, STUDY_COPY, VARIANTS};
use crate::util::option_style::frontend;

/// Which datasets a reader takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReadPolicy {
    /// Every variant of the folder's range, and no writer at work (an optimization, Sobol
    /// indices: a missing row would bias them).
    Complete,
    /// Whatever is there, said so (a report of a run in progress).
    AllowIncomplete,
}

/// Whether a dataset holds all of its variants.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Completeness {
    Complete,
    Incomplete {
        done: u64,
        expected: u64,
        writer: Writer,
    },
}

/// A dataset read and checked.
#[derive(Debug)]
pub struct Dataset {
    dir: PathBuf,
    manifest: Manifest,
    completeness: Completeness,
    variants: DataFrame,
}

/// Rows that count as results, and the counts of those that do not.
#[derive(Debug, Clone)]
pub struct Usable {
    /// Per row: status ok and not unstable by its Floquet verdict.
    pub rows: Vec<bool>,
    /// Rows that failed (any status but ok and unstable).
    pub failed: usize,
    /// Rows unstable by status or verdict.
    pub unstable: usize,
}

impl Dataset {
    /// Opens the dataset in `dir` made by `study`, or says why it cannot be read. A study
    /// made it when its identity is the study's (or the one an earlier gearsweep gave the
    /// same text); otherwise the error names the first setting that differs from the
    /// dataset's study copy.
    pub fn open(
        dir: &Path,
        study: &StudyFile,
        policy: ReadPolicy,
    ) -> Result<Dataset, DatasetError> {
        Dataset::open_made_by(dir, &|id| study.made(id), &study.identity, policy)
            .map_err(|e| with_difference(e, study))
    }

    /// Opens the dataset in `dir` made by the study of identity `identity`.
    pub(crate) fn open_identity(
        dir: &Path,
        identity: &str,
        policy: ReadPolicy,
    ) -> Result<Dataset, DatasetError> {
        Dataset::open_made_by(dir, &|id| id == identity, identity, policy)
    }

    /// Opens the dataset in `dir` whose manifest and every part carry an identity `made`
    /// accepts (`expected` is the one named in the error).
    fn open_made_by(
        dir: &Path,
        made: &dyn Fn(&str) -> bool,
        expected: &str,
        policy: ReadPolicy,
    ) -> Result<Dataset, DatasetError> {
        let manifest = manifest_of(dir)?;
        let different = |at: &Path, found: &str| DatasetError::DifferentStudy {
            dir: at.to_path_buf(),
            mismatch: Mismatch::new(expected, found),
        };
        if !made(&manifest.study_hash) {
            return Err(different(dir, &manifest.study_hash));
        }
        let vdir = dir.join(VARIANTS);
        let paths = parts::parts(&vdir)?;
        for p in &paths {
            match part_identity(p)? {
                // Every part carries the manifest's identity: one study's rows, never two.
                Some(id) if id == manifest.study_hash => {}
                Some(found) => return Err(different(p, &found)),
                None => {
                    return Err(DatasetError::NotADataset {
                        dir: dir.to_path_buf(),
                        why: format!(
                            "{} carries no study identity (an earlier gearsweep's part, or not gearsweep's); run the study into a new folder",
                            p.display()
                        ),
                    })
                }
            }
        }
        let writer = writer(dir);
        let Some(variants) = concat_parts(&paths)? else {
            return Err(DatasetError::Incomplete {
                dir: dir.to_path_buf(),
                done: 0,
                expected: manifest.expected(),
                writer,
            });
        };
        let indices = check_indices(dir, &manifest, &variants)?;
        let done = indices.count;
        // A resumed run's parts interleave: the table is handed out in index order.
        let variants = match indices.in_order {
            true => variants,
            false => variants
                .sort(["variant_index"], SortMultipleOptions::default())
                .map_err(parts::polars_err("sorting by variant_index"))?,
        };
        let completeness = match (done == manifest.expected(), &writer) {
            (true, Writer::Stopped) => Completeness::Complete,
            _ => Completeness::Incomplete {
                done,
                expected: manifest.expected(),
                writer,
            },
        };
        if let (
            ReadPolicy::Complete,
            Completeness::Incomplete {
                done,
                expected,
                writer,
            },
        ) = (policy, &completeness)
        {
            return Err(DatasetError::Incomplete {
                dir: dir.to_path_buf(),
                done: *done,
                expected: *expected,
                writer: writer.clone(),
            });
        }
        Ok(Dataset {
            dir: dir.to_path_buf(),
            manifest,
            completeness,
            variants,
        })
    }

    /// Opens the dataset in `dir` with the study copy it keeps (`dir/study.toml`), whose
    /// input files are looked for beside the copy.
    pub fn open_own(dir: &Path, policy: ReadPolicy) -> Result<(Dataset, StudyFile), DatasetError> {
        manifest_of(dir)?;
        let copy = dir.join(STUDY_COPY);
        if !copy.exists() {
            return Err(DatasetError::NotADataset {
                dir: dir.to_path_buf(),
                why: format!("it has no {STUDY_COPY}, the copy of the study it was run from"),
            });
        }
        let study = StudyFile::load(&copy).map_err(|e| match e {
            DatasetError::StudyFile { path, message } => DatasetError::StudyFile {
                path,
                message: format!("{message}; a copy's input files are looked for beside it: give the study file the dataset was run from"),
            },
            e => e,
        })?;
        Ok((Dataset::open(dir, &study, policy)?, study))
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    pub fn manifest(&self) -> &Manifest {
        &self.manifest
    }

    pub fn completeness(&self) -> &Completeness {
        &self.completeness
    }

    /// Shards the dataset was merged from, if it was.
    pub fn merged_from(&self) -> Option<u64> {
        self.manifest.merged_from_shards
    }

    /// The variants table, one row per variant, in variant-index order.
    pub(crate) fn variants(&self) -> &DataFrame {
        &self.variants
    }

    pub fn rows(&self) -> usize {
        self.variants.height()
    }

    /// One line on what the folder holds, for logs and pages.
    pub fn describe(&self) -> String {
        let merged = self
            .merged_from()
            .map_or(String::new(), |n| format!(", merged from {n} shards"));
        match &self.completeness {
            Completeness::Complete => format!("complete: {} variants{merged}", self.rows()),
            Completeness::Incomplete {
                done,
                expected,
                writer,
            } => format!("INCOMPLETE: {done} of {expected} variants ({writer}){merged}"),
        }
    }

    /// Which rows count as results.
    pub fn usable(&self) -> Result<Usable, DatasetError> {
        let (rows, failed, unstable) =
            parts::usable_rows(&self.variants).map_err(|e| DatasetError::Column {
                dir: self.dir.clone(),
                why: e.to_string(),
            })?;
        Ok(Usable {
            rows,
            failed,
            unstable,
        })
    }

    /// A numeric column (integers and booleans cast) as f64 values.
    pub fn numeric(&self, name: &str) -> Result<Vec<Option<f64>>, DatasetError> {
        parts::f64_column(&self.variants, name).map_err(|why| DatasetError::Column {
            dir: self.dir.clone(),
            why: why.to_string(),
        })
    }
}

/// The manifest of a dataset folder, or why there is none.
fn manifest_of(dir: &Path) -> Result<Manifest, DatasetError> {
    if !dir.is_dir() {
        return Err(DatasetError::NotADataset {
            dir: dir.to_path_buf(),
            why: format!(
                "no such folder; run the study first with `{}` (it writes [output] dir, or {})",
                frontend().run_study(false, None),
                frontend().name("out")
            ),
        });
    }
    if let Some(m) = Manifest::read(dir)? {
        return Ok(m);
    }
    let shards = std::fs::read_dir(dir)
        .map_err(DatasetError::io(format!("cannot list {}", dir.display())))?
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with("shard="))
        .count();
    if shards > 0 {
        return Err(DatasetError::Unmerged {
            dir: dir.to_path_buf(),
            shards,
        });
    }
    Err(DatasetError::NotADataset {
        dir: dir.to_path_buf(),
        why: format!(
            "it has no manifest.json or study.toml of a run; run the study first with `{}` (a sharded run's shards are joined with `gearsweep merge DIR`)",
            frontend().run_study(false, Some("DIR"))
        ),
    })
}

/// Every row's variant index once and inside the folder's range; the count of variants.
fn check_indices(
    dir: &Path,
    manifest: &Manifest,
    variants: &DataFrame,
) -> Result<Indices, DatasetError> {
    let column = variants
        .column("variant_index")
        .and_then(|c| c.u64().cloned())
        .map_err(|e| DatasetError::Column {
            dir: dir.to_path_buf(),
            why: format!("no variant_index column of whole numbers ({e})"),
        })?;
    let mixed = |why: String| DatasetError::Mixed {
        dir: dir.to_path_buf(),
        why,
    };
    let [lo, hi] = manifest.variant_range;
    let mut indices = Vec::with_capacity(column.len());
    for i in column.iter() {
        let i = i.ok_or_else(|| mixed("a row has no variant_index".into()))?;
        if !(lo..hi).contains(&i) {
            return Err(mixed(format!(
                "variant {i} is outside the folder's range {lo}..{hi}"
            )));
        }
        indices.push(i);
    }
    // A run that was never resumed wrote its parts in index order: strictly ascending, so
    // without duplicates, and the table needs no sort (a copy of every column).
    let in_order = indices.windows(2).all(|w| w[0] < w[1]);
    if !in_order {
        indices.sort_unstable();
        if let Some(w) = indices.windows(2).find(|w| w[0] == w[1]) {
            return Err(mixed(format!("variant {} is there twice", w[0])));
        }
    }
    Ok(Indices {
        count: indices.len() as u64,
        in_order,
    })
}

/// What [`check_indices`] found: how many variants, and whether the rows are in index order.
struct Indices {
    count: u64,
    in_order: bool,
}

/// Adds to a `DifferentStudy` error the first row setting in which `study` differs from the
/// study copy the dataset keeps, where there is one to read.
pub(crate) fn with_difference(e: DatasetError, study: &StudyFile) -> DatasetError {
    match e {
        DatasetError::DifferentStudy { dir, mut mismatch } => {
            let root = if dir.is_file() {
                dir.parent().and_then(Path::parent).unwrap_or(&dir)
            } else {
                &dir
            };
            let copy = std::fs::read_to_string(root.join(STUDY_COPY)).ok();
            mismatch.difference = match copy.as_deref().map(|c| study.difference_from(c, &[])) {
                Some(Some(d)) => format!(": first difference {d}"),
                Some(None) => ": a file the study reads differs".to_string(),
                None => String::new(),
            };
            DatasetError::DifferentStudy { dir, mismatch }
        }
        e => e,
    }
}
