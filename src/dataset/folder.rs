//! The output-folder policy every writing command follows. A folder is claimed for one kind
//! of output: it must be a real folder (no symbolic link, not a file), hold nothing but what
//! gearsweep writes for that kind, and one writer at a time holds its advisory lock (released
//! by the kernel when the process ends, so a killed writer never blocks the next one). A
//! killed writer's temporaries are removed on the claim; a fresh write first removes the
//! kind's earlier outputs, so a folder never holds half of one run and half of another.

use std::fs::{self, File, OpenOptions, TryLockError};
use std::io::Write as _;
use std::os::unix::fs::OpenOptionsExt as _;
use std::path::{Path, PathBuf};

use super::atomic::{remove_partials, PARTIAL_PREFIX};
pub use super::kind::{OutputKind, LOCK, STATE_FILE};
use super::replace::{recover, remove_entry, replace_whole, Staging};
use super::{DatasetError, Writer, MANIFEST, STUDY_COPY, VARIANTS};

/// `open(2)`'s O_NOFOLLOW on Linux: the lock file is never opened through a planted link.
const O_NOFOLLOW: i32 = 0o400000;

/// Refuses `dir` unless it is missing, or a real folder of `kind`'s outputs. `flag` names
/// the option the user gave it with, for the message.
pub(crate) fn check_folder(
    dir: &Path,
    kind: OutputKind,
    flag: &'static str,
) -> Result<(), DatasetError> {
    let Ok(meta) = fs::symlink_metadata(dir) else {
        return Ok(());
    };
    if meta.file_type().is_symlink() {
        return Err(DatasetError::Link {
            flag,
            path: dir.to_path_buf(),
        });
    }
    if !meta.is_dir() {
        return Err(DatasetError::NotAFolder {
            flag,
            path: dir.to_path_buf(),
        });
    }
    let entries =
        fs::read_dir(dir).map_err(DatasetError::io(format!("cannot list {}", dir.display())))?;
    let mut names = Vec::new();
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().to_string();
        if !kind.owns(&name) {
            return Err(DatasetError::Foreign {
                flag,
                kind: kind.name(),
                dir: dir.to_path_buf(),
                name,
            });
        }
        // A planted temporary is removed by the claim (the link, never its target).
        if e.file_type().is_ok_and(|t| t.is_symlink()) && !name.starts_with(PARTIAL_PREFIX) {
            return Err(DatasetError::Link {
                flag,
                path: e.path(),
            });
        }
        names.push(name);
    }
    let has = |n: &str| names.iter().any(|x| x == n);
    if kind == OutputKind::Dataset && has(STUDY_COPY) && !has(MANIFEST) && !has(VARIANTS) {
        return Err(DatasetError::NotADataset {
            dir: dir.to_path_buf(),
            why: format!(
                "a {STUDY_COPY} without a manifest or results; choose a new or empty {flag}"
            ),
        });
    }
    Ok(())
}

/// A folder claimed for one kind of output, locked until dropped. A folder the claim made
/// and nothing was written to is removed again when dropped: input refused after the claim
/// leaves nothing behind.
#[derive(Debug)]
pub struct OutputFolder {
    dir: PathBuf,
    kind: OutputKind,
    /// The claim created the folder.
    created: bool,
    _lock: File,
}

impl Drop for OutputFolder {
    fn drop(&mut self) {
        if !self.created {
            return;
        }
        let only_lock = fs::read_dir(&self.dir)
            .map(|entries| entries.flatten().all(|e| e.file_name() == LOCK))
            .unwrap_or(false);
        if only_lock {
            let _ = fs::remove_file(self.dir.join(LOCK));
            let _ = fs::remove_dir(&self.dir);
        }
    }
}

impl OutputFolder {
    /// Checks `dir` ([`check_folder`]), creates it, takes its lock and removes a killed
    /// writer's temporaries. Nothing of an earlier output is touched yet.
    pub fn claim(
        dir: &Path,
        kind: OutputKind,
        flag: &'static str,
    ) -> Result<OutputFolder, DatasetError> {
        check_folder(dir, kind, flag)?;
        let unwritable = |source| DatasetError::Unwritable {
            dir: dir.to_path_buf(),
            source,
        };
        let created = !dir.exists();
        fs::create_dir_all(dir).map_err(unwritable)?;
        let lock = take_lock(dir)?;
        remove_partials(dir)?;
        if kind != OutputKind::Dataset {
            recover(dir, kind)?;
        }
        Ok(OutputFolder {
            dir: dir.to_path_buf(),
            kind,
            created,
            _lock: lock,
        })
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The kind of output the folder was claimed for.
    pub fn kind(&self) -> OutputKind {
        self.kind
    }

    /// Replaces the folder's outputs with the set `write` puts into the staging folder, whole:
    /// a failed `write` (or a killed process) leaves the earlier set as it was
    /// ([`super::replace`]).
    pub fn replace_whole<E: From<DatasetError>>(
        &self,
        write: impl FnOnce(&Staging) -> Result<(), E>,
    ) -> Result<(), E> {
        replace_whole(&self.dir, self.kind, write)
    }

    /// `dir/name`.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Whether the folder holds `name`.
    pub fn has(&self, name: &str) -> bool {
        fs::symlink_metadata(self.path(name)).is_ok()
    }

    /// Removes every earlier output of the folder's kind (files and round folders), so the
    /// outputs about to be written are never mixed with a previous run's. Not for a dataset,
    /// whose results are resumed, never replaced.
    pub fn replace_previous(&self) -> Result<usize, DatasetError> {
        assert!(
            self.kind != OutputKind::Dataset,
            "a dataset is resumed, never replaced"
        );
        let entries = fs::read_dir(&self.dir).map_err(DatasetError::io(format!(
            "cannot list {}",
            self.dir.display()
        )))?;
        let mut removed = 0;
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().to_string();
            if !self.kind.writes(&name) {
                continue;
            }
            remove_entry(&e.path())?;
            removed += 1;
        }
        Ok(removed)
    }

    /// The bytes of `dir/name`, or `None` when the folder does not hold it.
    pub fn read(&self, name: &str) -> Result<Option<Vec<u8>>, DatasetError> {
        let path = self.path(name);
        match fs::read(&path) {
            Ok(bytes) => Ok(Some(bytes)),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(DatasetError::io(format!("cannot read {}", path.display()))(
                e,
            )),
        }
    }

    /// Creates the subfolder `dir/name` (kept if it is there), for files others write into
    /// it (a cluster's task logs).
    pub(crate) fn create_subfolder(&self, name: &str) -> Result<PathBuf, DatasetError> {
        debug_assert!(
            self.kind.owns(name),
            "{name} is no output of a {} folder",
            self.kind.name()
        );
        let path = self.path(name);
        fs::create_dir_all(&path).map_err(DatasetError::io(format!(
            "cannot create {}",
            path.display()
        )))?;
        Ok(path)
    }

    /// Writes `dir/name` atomically.
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<(), DatasetError> {
        self.kind.write_into(&self.dir, name, bytes)
    }
}

/// Takes `dir`'s exclusive lock, or refuses with the holder's description.
fn take_lock(dir: &Path) -> Result<File, DatasetError> {
    let path = dir.join(LOCK);
    let mut file = OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .custom_flags(O_NOFOLLOW)
        .open(&path)
        .map_err(|source| match source.kind() {
            std::io::ErrorKind::PermissionDenied | std::io::ErrorKind::ReadOnlyFilesystem => {
                DatasetError::Unwritable {
                    dir: dir.to_path_buf(),
                    source,
                }
            }
            _ => DatasetError::Io {
                context: format!("cannot open the lock file {}", path.display()),
                source,
            },
        })?;
    match file.try_lock() {
        Ok(()) => {}
        Err(TryLockError::WouldBlock) => {
            return Err(DatasetError::Locked {
                dir: dir.to_path_buf(),
                holder: holder(&path),
            })
        }
        Err(TryLockError::Error(source)) => {
            return Err(DatasetError::Io {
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
    Ok(file)
}

/// The lock holder's own description.
fn holder(lock: &Path) -> String {
    let text = fs::read_to_string(lock).unwrap_or_default();
    match text.trim() {
        "" => "a process that has not yet named itself".into(),
        t => t.to_string(),
    }
}

/// Whether a writer holds `dir`'s lock now (a probe: a shared lock taken and let go).
pub fn writer(dir: &Path) -> Writer {
    let path = dir.join(LOCK);
    let Ok(file) = OpenOptions::new()
        .read(true)
        .custom_flags(O_NOFOLLOW)
        .open(&path)
    else {
        return Writer::Stopped;
    };
    match file.try_lock_shared() {
        Err(TryLockError::WouldBlock) => Writer::Running {
            holder: holder(&path),
        },
        _ => Writer::Stopped,
    }
}
