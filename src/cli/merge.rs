//! `gearsweep merge DIR`: the shard=I folders of a sharded run joined into one dataset.

use std::path::{Path, PathBuf};

use polars::prelude::*;
use serde_json::json;

use super::atomic::write_atomic;
use super::dataset::{self, SPECTRA, VARIANTS};
use super::dataset_dir::{lock, MANIFEST};
use super::{CliError, MergeArgs};

/// Shard folders `shard=I` of a dataset, by I.
fn shard_dirs(root: &Path) -> Result<Vec<(u64, PathBuf)>, CliError> {
    let mut out = Vec::new();
    let entries = std::fs::read_dir(root).map_err(|source| CliError::Io {
        context: format!("cannot list {}", root.display()),
        source,
    })?;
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

pub fn merge(args: &MergeArgs) -> Result<(), CliError> {
    let root = &args.dir;
    if !root.is_dir() {
        return Err(CliError::Input(format!(
            "{} is not a folder; give the --out folder of the sharded run",
            root.display()
        )));
    }
    let shards = shard_dirs(root)?;
    if shards.is_empty() {
        return Err(CliError::Input(format!(
            "{} holds no shard=I folders to merge",
            root.display()
        )));
    }
    let _lock = lock(root)?;
    let replaced = clear_previous_merge(root)?;
    let mut expected: Option<(String, u64, u64)> = None;
    let mut study = serde_json::Value::Null;
    for (i, dir) in &shards {
        let m: serde_json::Value = std::fs::read_to_string(dir.join(MANIFEST))
            .ok()
            .and_then(|s| serde_json::from_str(&s).ok())
            .ok_or_else(|| CliError::Input(format!("shard {i} has no readable {MANIFEST}")))?;
        let key = (
            m["study_hash"].as_str().unwrap_or_default().to_string(),
            m["variant_count"].as_u64().unwrap_or(0),
            m["shard"]["count"].as_u64().unwrap_or(0),
        );
        match &expected {
            None => {
                expected = Some(key);
                study = m["study"].clone();
            }
            Some(k) if *k != key => {
                return Err(CliError::Input(format!(
                    "shard {i} comes from a different study or shard count than shard {}",
                    shards[0].0
                )))
            }
            _ => {}
        }
    }
    let (hash, total, count) = expected.expect("at least one shard");
    if shards.len() as u64 != count {
        let have: Vec<u64> = shards.iter().map(|(i, _)| *i).collect();
        return Err(CliError::Input(format!(
            "expected {count} shards, found {have:?}; run the missing ones first"
        )));
    }
    let mut variant_parts = Vec::new();
    let mut spectra_parts = Vec::new();
    for (_, dir) in &shards {
        variant_parts.extend(dataset::parts(&dir.join(VARIANTS))?);
        spectra_parts.extend(dataset::parts(&dir.join(SPECTRA))?);
    }
    let mut variants = dataset::concat_parts(&variant_parts)?
        .ok_or_else(|| CliError::Input("the shards hold no variants yet".into()))?;
    variants = variants
        .sort(["variant_index"], SortMultipleOptions::default())
        .map_err(|e| CliError::Internal(format!("sorting: {e}")))?;
    let indices: Vec<u64> = variants
        .column("variant_index")
        .and_then(|c| c.u64().cloned())
        .map_err(|e| CliError::Internal(e.to_string()))?
        .into_no_null_iter()
        .collect();
    let duplicates = indices.windows(2).filter(|w| w[0] == w[1]).count();
    if duplicates > 0 || indices.len() as u64 != total {
        return Err(CliError::Input(format!(
            "the shards hold {} rows ({duplicates} duplicated) of {total} variants; complete them with `gearsweep run --resume --shard I/{count}`",
            indices.len()
        )));
    }
    let name = dataset::part_name(0);
    dataset::write_part(&root.join(VARIANTS), &name, &mut variants, &hash)?;
    if let Some(mut spectra) = dataset::concat_parts(&spectra_parts)? {
        dataset::write_part(&root.join(SPECTRA), &name, &mut spectra, &hash)?;
    }
    let m = json!({
        "study": study,
        "study_hash": hash,
        "variant_count": total,
        "shard": null,
        "variant_range": [0, total],
        "merged_from_shards": count,
        "gearsweep_version": env!("CARGO_PKG_VERSION"),
    });
    write_atomic(
        &root.join(MANIFEST),
        serde_json::to_string_pretty(&m).expect("json").as_bytes(),
    )?;
    println!(
        "merged {count} shards: {total} variants into {}{}",
        root.join(VARIANTS).display(),
        if replaced {
            " (replaced the previous merge)"
        } else {
            ""
        }
    );
    Ok(())
}

/// Removes the tables of a previous merge (its manifest says `merged_from_shards`), so a merge
/// yields exactly the union of the shards; refuses a root that holds an unsharded run's
/// results. Returns whether a previous merge was replaced.
fn clear_previous_merge(root: &Path) -> Result<bool, CliError> {
    let tables = [root.join(VARIANTS), root.join(SPECTRA)];
    let mut parts = Vec::new();
    for t in &tables {
        parts.extend(dataset::parts(t)?);
    }
    if parts.is_empty() {
        return Ok(false);
    }
    let manifest: Option<serde_json::Value> = std::fs::read_to_string(root.join(MANIFEST))
        .ok()
        .and_then(|s| serde_json::from_str(&s).ok());
    if manifest.is_none_or(|m| m["merged_from_shards"].is_null()) {
        return Err(CliError::Input(format!(
            "{} already holds results of a run that is not a merge ({} part files in {VARIANTS}/ and {SPECTRA}/); merge into a folder that holds only the shard=I folders, or remove those results first",
            root.display(),
            parts.len()
        )));
    }
    for p in parts {
        std::fs::remove_file(&p).map_err(|source| CliError::Io {
            context: format!("cannot remove {}", p.display()),
            source,
        })?;
    }
    Ok(true)
}
