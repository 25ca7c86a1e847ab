//! Writing a dataset: the one writer of a study's folder. [`DatasetWriter::open`] checks the
//! folder (ours, not another study's, results only with [`Resume::Continue`]), takes its lock,
//! writes the manifest and study copy, settles what a killed run left, and knows which
//! variants are done; each chunk of results is then committed as a pair of parts.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use crate::model::ParamKey;
use crate::row::VariantResult;

use super::atomic::remove_partials;
use super::folder::{check_folder, OutputFolder, OutputKind};
use super::manifest::{Manifest, ShardRecord};
use super::parts::{self, done_indices, part_identity, settle_spectra, write_chunk};
use super::shard::{slice, Shard};
use super::{DatasetError, StudyFile, SPECTRA, STUDY_COPY, VARIANTS};

/// What `run` does with results already in its folder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Resume {
    /// Refuse a folder that holds results.
    Refuse,
    /// Keep them and run only the variants missing.
    Continue,
}

/// The open writer of one dataset folder (a whole study, or one shard of it).
pub struct DatasetWriter {
    dir: PathBuf,
    identity: String,
    amplitude_names: Vec<String>,
    aliases: Vec<ParamKey>,
    range: (u64, u64),
    done: BTreeSet<u64>,
    _folder: OutputFolder,
}

impl DatasetWriter {
    /// Opens `root` (its `shard=I` folder for a shard) for `study`'s results.
    pub fn open(
        file: &StudyFile,
        root: &Path,
        shard: Option<Shard>,
        resume: Resume,
    ) -> Result<DatasetWriter, DatasetError> {
        let dir = match shard {
            Some(s) => root.join(format!("shard={}", s.index)),
            None => root.to_path_buf(),
        };
        check_folder(root, OutputKind::Dataset, "--out")?;
        check_folder(&dir, OutputKind::Dataset, "--out")?;
        let (vdir, sdir) = (dir.join(VARIANTS), dir.join(SPECTRA));
        let existing = parts::parts(&vdir)?;
        if !existing.is_empty() && resume == Resume::Refuse {
            return Err(DatasetError::HasResults { dir: vdir });
        }
        if shard.is_some() {
            check_sibling_shards(root, &dir, file)?;
        }
        let folder = OutputFolder::claim(&dir, OutputKind::Dataset, "--out")?;
        let manifest = Manifest::read(&dir)?;
        // The identity the folder carries: the manifest's, if this study made it (it may be
        // the one an earlier gearsweep gave the same text), so that every part shares it.
        let identity = match &manifest {
            Some(m) if file.made(&m.study_hash) => m.study_hash.clone(),
            Some(m) => return Err(different(&dir, file, m.study_hash.clone())),
            None => file.identity.clone(),
        };
        // Every part carries the study's identity, so a resume is checked even without the
        // manifest.
        for part in &existing {
            match part_identity(part)? {
                Some(id) if id == identity => {}
                Some(found) => return Err(different(&dir, file, found)),
                None => {
                    return Err(DatasetError::NotADataset {
                        dir: dir.clone(),
                        why: format!("it was written by an earlier gearsweep whose parts carry no study identity and whose columns differ (whole-number keys are integer columns now); run the study into a new {}", crate::util::option_style::frontend().name("out")),
                    })
                }
            }
        }
        let study = &file.study;
        let range = slice(study.variant_count(), shard);
        if manifest.is_none() {
            Manifest {
                study: study.name.clone(),
                study_hash: identity.clone(),
                variant_count: study.variant_count(),
                shard: shard.map(|s| ShardRecord {
                    index: s.index,
                    count: s.count,
                }),
                variant_range: [range.0, range.1],
                merged_from_shards: None,
                gearsweep_version: env!("CARGO_PKG_VERSION").to_string(),
            }
            .write(&dir)?;
            folder.write(STUDY_COPY, file.text.as_bytes())?;
        }
        remove_partials(&vdir)?;
        remove_partials(&sdir)?;
        settle_spectra(&vdir, &sdir)?;
        // The indices already written, as a set: nothing is allocated per variant of the slice.
        let done = done_indices(&vdir)?
            .into_iter()
            .filter(|i| (range.0..range.1).contains(i))
            .collect();
        Ok(DatasetWriter {
            dir,
            identity,
            amplitude_names: study.characteristic_names(),
            aliases: study.alias_axes(),
            range,
            done,
            _folder: folder,
        })
    }

    /// The folder written: the root, or its `shard=I`.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Variant indices [lo, hi) of the folder.
    pub fn range(&self) -> (u64, u64) {
        self.range
    }

    /// How many variants of the range are already written.
    pub(crate) fn done_count(&self) -> u64 {
        self.done.len() as u64
    }

    /// Whether variant `index` is written.
    pub(crate) fn is_done(&self, index: u64) -> bool {
        self.done.contains(&index)
    }

    /// Commits one chunk of results (in index order).
    pub fn write(&mut self, results: &[VariantResult]) -> Result<(), DatasetError> {
        let Some(first) = results.first() else {
            return Ok(());
        };
        write_chunk(
            &self.dir.join(VARIANTS),
            &self.dir.join(SPECTRA),
            first.row.index,
            results,
            &self.amplitude_names,
            &self.aliases,
            &self.identity,
        )?;
        self.done.extend(results.iter().map(|r| r.row.index));
        Ok(())
    }
}

/// Refuses a shard of `file`'s study beside shards another study wrote in `root`: one
/// sharded dataset holds one study's rows, caught when the shard starts, not at the merge.
fn check_sibling_shards(root: &Path, own: &Path, file: &StudyFile) -> Result<(), DatasetError> {
    let Ok(entries) = std::fs::read_dir(root) else {
        return Ok(());
    };
    for entry in entries.flatten() {
        let path = entry.path();
        let is_shard = entry.file_name().to_string_lossy().starts_with("shard=");
        if !is_shard || path == own || !path.is_dir() {
            continue;
        }
        if let Some(m) = Manifest::read(&path)? {
            if !file.made(&m.study_hash) {
                return Err(different(&path, file, m.study_hash));
            }
        }
    }
    Ok(())
}

fn different(dir: &Path, file: &StudyFile, found: String) -> DatasetError {
    let e = DatasetError::DifferentStudy {
        dir: dir.to_path_buf(),
        mismatch: super::error::Mismatch::new(&file.identity, &found),
    };
    super::open::with_difference(e, file)
}
