//! A dataset's manifest, `manifest.json`: which study made it (name and identity), how many
//! variants the study has and which of them this folder holds.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::atomic::write_atomic;
use super::{DatasetError, MANIFEST};

/// The I-th of N shards, as the manifest records it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShardRecord {
    pub index: u64,
    pub count: u64,
}

/// `manifest.json`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Manifest {
    /// The study's name.
    pub study: String,
    /// The study's identity ([`super::StudyFile::identity`]).
    pub study_hash: String,
    /// Variants of the whole study.
    pub variant_count: u64,
    /// The shard this folder holds, if the run was sharded.
    pub shard: Option<ShardRecord>,
    /// Variant indices [lo, hi) this folder holds when complete.
    pub variant_range: [u64; 2],
    /// Shards joined into this folder by `gearsweep merge`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub merged_from_shards: Option<u64>,
    pub gearsweep_version: String,
}

impl Manifest {
    /// The manifest of `dir`: `None` when there is none, an error when it is unreadable.
    pub fn read(dir: &Path) -> Result<Option<Manifest>, DatasetError> {
        let path = dir.join(MANIFEST);
        if !path.exists() {
            return Ok(None);
        }
        let text = std::fs::read_to_string(&path).map_err(|e| DatasetError::NotADataset {
            dir: dir.to_path_buf(),
            why: format!("{MANIFEST} is unreadable ({e}); remove it or choose another folder"),
        })?;
        serde_json::from_str(&text)
            .map(Some)
            .map_err(|e| DatasetError::NotADataset {
                dir: dir.to_path_buf(),
                why: format!("{MANIFEST} is not a gearsweep manifest ({e}); remove it or choose another folder"),
            })
    }

    /// Writes `dir/manifest.json` atomically.
    pub fn write(&self, dir: &Path) -> Result<(), DatasetError> {
        let text = serde_json::to_string_pretty(self).expect("a manifest serialises");
        write_atomic(&dir.join(MANIFEST), text.as_bytes())
    }

    /// How many variants the folder holds when complete.
    pub fn expected(&self) -> u64 {
        self.variant_range[1].saturating_sub(self.variant_range[0])
    }
}
