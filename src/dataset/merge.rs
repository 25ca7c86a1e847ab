//! `gearsweep merge DIR`: the shard=I folders of a sharded run joined into one dataset in
//! DIR, with the manifest, the study copy and parts of an unsharded run, so every reader
//! opens it as it opens any other.

use std::path::{Path, PathBuf};

use polars::prelude::*;

use super::folder::{check_folder, OutputFolder, OutputKind};
use super::manifest::Manifest;
use super::open::{Dataset, ReadPolicy};
use super::parts::{self, concat_parts, part_name, write_part};
use super::{DatasetError, SPECTRA, STUDY_COPY, VARIANTS};

/// What a merge joined.
#[derive(Debug, Clone)]
pub struct MergeSummary {
    pub shards: u64,
    pub variants: u64,
    /// Whether an earlier merge in the folder was replaced.
    pub replaced: bool,
}

/// Shard folders `shard=I` of a dataset, by I.
fn shard_dirs(root: &Path) -> Result<Vec<(u64, PathBuf)>, DatasetError> {
    let mut out = Vec::new();
    let entries = std::fs::read_dir(root)
        .map_err(DatasetError::io(format!("cannot list {}", root.display())))?;
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().to_string();
        if let Some(i) = name
            .strip_prefix("shard=")
            .and_then(|i| i.parse::<u64>().ok())
        {
            out.push((i, e.path()));
        }
    }
    out.sort();
    Ok(out)
}

/// Joins every shard of `root` into `root`. Each shard must be complete and of one study and
/// shard count; a previous merge is replaced, an unsharded run's results are refused.
pub fn merge_shards(root: &Path) -> Result<MergeSummary, DatasetError> {
    if !root.is_dir() {
        return Err(DatasetError::NotADataset {
            dir: root.to_path_buf(),
            why: "no such folder; give the --out folder of the sharded run".into(),
        });
    }
    let shards = shard_dirs(root)?;
    if shards.is_empty() {
        return Err(DatasetError::NotADataset {
            dir: root.to_path_buf(),
            why: "it holds no shard=I folders to merge".into(),
        });
    }
    let folder = OutputFolder::claim(root, OutputKind::Dataset, "DIR")?;
    let first = Manifest::read(&shards[0].1)?.ok_or_else(|| DatasetError::NotADataset {
        dir: shards[0].1.clone(),
        why: "shard has no manifest.json".into(),
    })?;
    let count = first.shard.map_or(0, |s| s.count);
    let mut opened = Vec::new();
    for (i, dir) in &shards {
        check_folder(dir, OutputKind::Dataset, "DIR")?;
        let m = Manifest::read(dir)?.ok_or_else(|| DatasetError::NotADataset {
            dir: dir.clone(),
            why: "shard has no manifest.json".into(),
        })?;
        if m.study_hash != first.study_hash
            || m.variant_count != first.variant_count
            || m.shard.map(|s| s.count) != Some(count)
        {
            return Err(DatasetError::Mixed {
                dir: dir.clone(),
                why: format!(
                    "shard {i} comes from a different study or shard count than shard {}",
                    shards[0].0
                ),
            });
        }
        opened.push(Dataset::open_identity(
            dir,
            &first.study_hash,
            ReadPolicy::Complete,
        )?);
    }
    if shards.len() as u64 != count {
        let have: Vec<u64> = shards.iter().map(|(i, _)| *i).collect();
        return Err(DatasetError::Shard(format!(
            "expected {count} shards in {}, found {have:?}; run the missing ones first",
            root.display()
        )));
    }
    let replaced = clear_previous_merge(root)?;
    let shard_tables = opened
        .iter()
        .map(|d| Ok((d.dir().join(VARIANTS), d.variants().clone())));
    let mut variants = parts::stack(shard_tables)?
        .ok_or_else(|| DatasetError::Internal("no shard to merge".into()))?
        .sort(["variant_index"], SortMultipleOptions::default())
        .map_err(parts::polars_err("sorting the merged variants"))?;
    let name = part_name(0);
    write_part(
        &root.join(VARIANTS),
        &name,
        &mut variants,
        &first.study_hash,
    )?;
    let mut spectra_parts = Vec::new();
    for (_, dir) in &shards {
        spectra_parts.extend(parts::parts(&dir.join(SPECTRA))?);
    }
    if let Some(mut spectra) = concat_parts(&spectra_parts)? {
        write_part(&root.join(SPECTRA), &name, &mut spectra, &first.study_hash)?;
    }
    let copy = std::fs::read(shards[0].1.join(STUDY_COPY)).map_err(DatasetError::io(format!(
        "cannot read {}",
        shards[0].1.join(STUDY_COPY).display()
    )))?;
    folder.write(STUDY_COPY, &copy)?;
    Manifest {
        shard: None,
        variant_range: [0, first.variant_count],
        merged_from_shards: Some(count),
        gearsweep_version: env!("CARGO_PKG_VERSION").to_string(),
        ..first.clone()
    }
    .write(root)?;
    Ok(MergeSummary {
        shards: count,
        variants: first.variant_count,
        replaced,
    })
}

/// Removes the tables of a previous merge (its manifest says `merged_from_shards`), so a merge
/// yields exactly the union of the shards; refuses a root that holds an unsharded run's
/// results. Returns whether a previous merge was replaced.
fn clear_previous_merge(root: &Path) -> Result<bool, DatasetError> {
    let mut old = Vec::new();
    for t in [root.join(VARIANTS), root.join(SPECTRA)] {
        old.extend(parts::parts(&t)?);
    }
    if old.is_empty() {
        return Ok(false);
    }
    let merged = Manifest::read(root)
        .ok()
        .flatten()
        .and_then(|m| m.merged_from_shards);
    if merged.is_none() {
        return Err(DatasetError::Shard(format!(
            "{} already holds results of a run that is not a merge ({} part files in {VARIANTS}/ and {SPECTRA}/); merge into a folder that holds only the shard=I folders, or remove those results first",
            root.display(),
            old.len()
        )));
    }
    for p in old {
        std::fs::remove_file(&p)
            .map_err(DatasetError::io(format!("cannot remove {}", p.display())))?;
    }
    Ok(true)
}
