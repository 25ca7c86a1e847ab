//! A dataset folder's guard: what may be written into it and who may write. A folder that
//! holds anything gearsweep did not make is refused, and one writer at a time holds the
//! folder's advisory lock for the whole run (released by the kernel when the process ends,
//! so a killed run never leaves a lock that blocks its resume).

use std::fs::{self, File, OpenOptions, TryLockError};
use std::io::Write as _;
use std::os::unix::fs::OpenOptionsExt as _;
use std::path::Path;

use super::atomic::PARTIAL_PREFIX;
use super::dataset::{SPECTRA, VARIANTS};
use super::CliError;

/// The lock file inside a dataset folder.
pub const LOCK: &str = ".gearsweep.lock";
/// The manifest and the study copy a run writes.
pub const MANIFEST: &str = "manifest.json";
pub const STUDY_COPY: &str = "study.toml";

/// `open(2)`'s O_NOFOLLOW on Linux: the lock file is never opened through a planted link.
const O_NOFOLLOW: i32 = 0o400000;

/// Names a gearsweep dataset folder may hold.
fn is_ours(name: &str) -> bool {
    [
        MANIFEST,
        STUDY_COPY,
        VARIANTS,
        SPECTRA,
        LOCK,
        "slurm",
        "optimize",
        "sensitivity",
        "intervals",
        "report",
    ]
    .contains(&name)
        || name.starts_with("shard=")
        || name.starts_with(PARTIAL_PREFIX)
}

/// Refuses an output folder that exists as a file, or that holds anything gearsweep did not
/// make (or only a study copy with nothing of a dataset beside it). A missing or empty folder
/// is fine.
pub fn check_output_folder(dir: &Path) -> Result<(), CliError> {
    if !dir.exists() {
        return Ok(());
    }
    if !dir.is_dir() {
        return Err(CliError::Input(format!(
            "--out {} is a file, not a folder; choose a new or empty folder",
            dir.display()
        )));
    }
    let names: Vec<String> = fs::read_dir(dir)
        .map_err(|source| CliError::Io {
            context: format!("cannot list {}", dir.display()),
            source,
        })?
        .flatten()
        .map(|e| e.file_name().to_string_lossy().to_string())
        .collect();
    if let Some(foreign) = names.iter().find(|n| !is_ours(n)) {
        return Err(CliError::Input(format!(
            "{} is not a gearsweep dataset (it holds '{foreign}', which gearsweep did not write); choose a new or empty --out",
            dir.display()
        )));
    }
    let has = |n: &str| names.iter().any(|x| x == n);
    if has(STUDY_COPY) && !has(MANIFEST) && !has(VARIANTS) {
        return Err(CliError::Input(format!(
            "{} is not a gearsweep dataset (a {STUDY_COPY} without a manifest or results); choose a new or empty --out",
            dir.display()
        )));
    }
    Ok(())
}

/// Refuses an `--out` that names an existing file (exit 2), before anything runs.
pub fn out_folder(out: Option<&Path>) -> Result<(), CliError> {
    match out {
        Some(dir) if dir.exists() && !dir.is_dir() => Err(CliError::Input(format!(
            "--out {} is a file, not a folder; choose a folder",
            dir.display()
        ))),
        _ => Ok(()),
    }
}

/// The folder's lock, held until dropped.
#[derive(Debug)]
pub struct DatasetLock {
    _file: File,
}

/// Takes the folder's exclusive lock, or refuses with the holder's name (exit 2).
pub fn lock(dir: &Path) -> Result<DatasetLock, CliError> {
    fs::create_dir_all(dir).map_err(|source| CliError::Io {
        context: format!("cannot create {}", dir.display()),
        source,
    })?;
    let path = dir.join(LOCK);
    let mut file = OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .custom_flags(O_NOFOLLOW)
        .open(&path)
        .map_err(|source| CliError::Io {
            context: format!("cannot open the lock file {}", path.display()),
            source,
        })?;
    match file.try_lock() {
        Ok(()) => {}
        Err(TryLockError::WouldBlock) => {
            let holder = fs::read_to_string(&path).unwrap_or_default();
            return Err(CliError::Input(format!(
                "{} is being written by another gearsweep ({}); wait for it to finish, or choose another --out",
                dir.display(),
                holder.trim()
            )));
        }
        Err(TryLockError::Error(source)) => {
            return Err(CliError::Io {
                context: format!("cannot lock {}", path.display()),
                source,
            })
        }
    }
    let host = fs::read_to_string("/proc/sys/kernel/hostname").unwrap_or_default();
    let since = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let holder = format!(
        "pid {} on {} since unix time {since}",
        std::process::id(),
        host.trim()
    );
    // The holder's name is information only; the lock is the flock on this open file.
    let _ = file.set_len(0).and_then(|()| writeln!(file, "{holder}"));
    Ok(DatasetLock { _file: file })
}
