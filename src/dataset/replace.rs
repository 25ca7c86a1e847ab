//! An output folder's set of outputs replaced whole. The new set is written into a staging
//! folder inside it; the swap then begins by writing a commit journal naming the new set, and
//! ends by removing the old outputs, moving the new ones in and removing the journal. A writer
//! killed before the journal leaves the old set untouched (the next claim removes the staging
//! folder); one killed after it leaves the journal, which marks the folder incomplete until
//! the next claim finishes the swap. The swap's steps can be repeated, so a claim that
//! finishes it can itself be killed and finished again.

use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};

use super::atomic::write_atomic;
use super::kind::OutputKind;
pub use super::kind::{COMMITTING, STAGING};
use super::DatasetError;

/// Where a replacement's outputs are written: the staging folder.
pub struct Staging {
    dir: PathBuf,
    kind: OutputKind,
}

impl Staging {
    /// The staging folder, for writers that take a folder (the charts).
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// `staging/name`.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Writes `staging/name` atomically.
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<(), DatasetError> {
        self.kind.write_into(&self.dir, name, bytes)
    }
}

/// Replaces the outputs of `kind` in `dir` with the set `write` puts into the staging
/// folder, whole: a failed `write` (or a killed process) leaves the earlier set as it was.
pub(super) fn replace_whole<E: From<DatasetError>>(
    dir: &Path,
    kind: OutputKind,
    write: impl FnOnce(&Staging) -> Result<(), E>,
) -> Result<(), E> {
    let staging = dir.join(STAGING);
    remove_staging(&staging)?;
    fs::create_dir(&staging).map_err(DatasetError::io(format!(
        "cannot create {}",
        staging.display()
    )))?;
    let out = Staging { dir: staging, kind };
    if let Err(e) = write(&out) {
        let _ = fs::remove_dir_all(&out.dir);
        return Err(e);
    }
    let names = listed(&out.dir)?;
    let journal: String = names.iter().map(|n| format!("{n}\n")).collect();
    write_atomic(&dir.join(COMMITTING), journal.as_bytes())?;
    Ok(finish_swap(dir, kind)?)
}

/// What a killed replacement left in `dir`, made whole: a swap begun is finished, a staging
/// folder never committed is removed. Called by every claim.
pub(super) fn recover(dir: &Path, kind: OutputKind) -> Result<(), DatasetError> {
    if dir.join(COMMITTING).exists() {
        return finish_swap(dir, kind);
    }
    remove_staging(&dir.join(STAGING))
}

/// The swap's second half, from the journal: every output of `kind` not in the new set is
/// removed, every staged file still in the staging folder is moved in, then the staging folder
/// and the journal go. Repeatable at any point.
fn finish_swap(dir: &Path, kind: OutputKind) -> Result<(), DatasetError> {
    let journal = dir.join(COMMITTING);
    let text = fs::read_to_string(&journal).map_err(DatasetError::io(format!(
        "cannot read {}",
        journal.display()
    )))?;
    let new: BTreeSet<&str> = text.lines().filter(|l| !l.is_empty()).collect();
    for name in listed(dir)? {
        if kind.writes(&name) && !new.contains(name.as_str()) {
            remove_entry(&dir.join(&name))?;
        }
    }
    let staging = dir.join(STAGING);
    for name in &new {
        let from = staging.join(name);
        if fs::symlink_metadata(&from).is_ok() {
            fs::rename(&from, dir.join(name)).map_err(DatasetError::io(format!(
                "cannot move {} into place",
                from.display()
            )))?;
        }
    }
    remove_staging(&staging)?;
    fs::remove_file(&journal).map_err(DatasetError::io(format!(
        "cannot remove {}",
        journal.display()
    )))
}

/// Removes a staging folder, if there is one.
fn remove_staging(staging: &Path) -> Result<(), DatasetError> {
    match fs::symlink_metadata(staging) {
        Ok(_) => remove_entry(staging),
        Err(_) => Ok(()),
    }
}

/// Removes a file or a folder with everything in it; a link is removed, never followed.
pub(super) fn remove_entry(path: &Path) -> Result<(), DatasetError> {
    let is_dir = fs::symlink_metadata(path).is_ok_and(|m| m.is_dir());
    let gone = if is_dir {
        fs::remove_dir_all(path)
    } else {
        fs::remove_file(path)
    };
    gone.map_err(DatasetError::io(format!(
        "cannot remove {}",
        path.display()
    )))
}

/// The names directly in `dir`, sorted.
fn listed(dir: &Path) -> Result<Vec<String>, DatasetError> {
    let entries =
        fs::read_dir(dir).map_err(DatasetError::io(format!("cannot list {}", dir.display())))?;
    let mut names: Vec<String> = entries
        .flatten()
        .map(|e| e.file_name().to_string_lossy().to_string())
        .collect();
    names.sort();
    Ok(names)
}
