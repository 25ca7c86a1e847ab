//! Atomic writes. Every file is written beside its final path under a unique hidden name
//! that is created exclusively (`tempfile`: `O_EXCL`, so no symlink or stale file is ever
//! followed or reused), flushed, and renamed into place; an interrupted write leaves at most
//! a `.partial-*` file, which the next writer of the folder removes.
//!
//! Files are created with mode 0666 less the process's umask (0644 under the usual 022), as
//! any other program's output would be: tempfile's own 0600 would survive the rename and hide
//! a dataset from the rest of a project group.

use std::fs;
use std::io::Write as _;
use std::os::unix::fs::PermissionsExt as _;
use std::path::{Path, PathBuf};

use tempfile::{Builder, NamedTempFile};

use super::DatasetError;

/// Prefix of every temporary file.
pub const PARTIAL_PREFIX: &str = ".partial-";
/// The mode a new file asks for; the umask takes its share.
const FILE_MODE: u32 = 0o666;

/// A file being written, moved into place by [`Staged::commit`].
pub struct Staged {
    file: NamedTempFile,
    target: PathBuf,
}

impl Staged {
    /// A new, exclusively created temporary beside `target`, with `target`'s extension (an
    /// encoder may go by it).
    pub fn new(target: &Path) -> Result<Staged, DatasetError> {
        let dir = target.parent().filter(|d| !d.as_os_str().is_empty());
        let dir = dir.unwrap_or(Path::new("."));
        let name = target.file_name().unwrap_or_default().to_string_lossy();
        let suffix = target
            .extension()
            .map_or(String::new(), |e| format!(".{}", e.to_string_lossy()));
        let file = Builder::new()
            .prefix(&format!("{PARTIAL_PREFIX}{name}-"))
            .suffix(&suffix)
            .permissions(fs::Permissions::from_mode(FILE_MODE))
            .tempfile_in(dir)
            .map_err(DatasetError::io(format!(
                "cannot create a temporary file in {}",
                dir.display()
            )))?;
        Ok(Staged {
            file,
            target: target.to_path_buf(),
        })
    }

    /// The temporary's path, for writers that open a path themselves.
    pub fn path(&self) -> &Path {
        self.file.path()
    }

    pub fn file(&mut self) -> &mut fs::File {
        self.file.as_file_mut()
    }

    /// Flushes the temporary to disk and renames it over the target.
    pub(crate) fn commit(self) -> Result<(), DatasetError> {
        let path = self.file.path().display().to_string();
        self.file
            .as_file()
            .sync_all()
            .map_err(DatasetError::io(format!("cannot flush {path}")))?;
        let target = self.target;
        self.file.persist(&target).map_err(|e| DatasetError::Io {
            context: format!("cannot move {} into place", target.display()),
            source: e.error,
        })?;
        Ok(())
    }
}

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), DatasetError> {
    let mut staged = Staged::new(path)?;
    let tmp = staged.path().display().to_string();
    staged
        .file()
        .write_all(bytes)
        .map_err(DatasetError::io(format!("cannot write {tmp}")))?;
    staged.commit()
}

/// Writes `path` atomically with `write`, which is given the temporary's path. A failed
/// `write` leaves nothing behind (the temporary is removed).
pub(crate) fn write_with<E: From<DatasetError>>(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), E> {
    let staged = Staged::new(path)?;
    write(staged.path())?;
    Ok(staged.commit()?)
}

/// Removes the temporaries a killed writer left in `dir`; how many.
pub(crate) fn remove_partials(dir: &Path) -> Result<usize, DatasetError> {
    if !dir.is_dir() {
        return Ok(0);
    }
    let mut n = 0;
    let entries =
        fs::read_dir(dir).map_err(DatasetError::io(format!("cannot list {}", dir.display())))?;
    for e in entries.flatten() {
        if e.file_name().to_string_lossy().starts_with(PARTIAL_PREFIX) {
            fs::remove_file(e.path()).map_err(DatasetError::io(format!(
                "cannot remove {}",
                e.path().display()
            )))?;
            n += 1;
        }
    }
    Ok(n)
}

/// The bytes `write` puts into a scratch file with `suffix` (an encoder may go by it), read
/// back; the file is removed. For encoders that write only to a path.
pub(crate) fn through_scratch_file<E: From<DatasetError>>(
    suffix: &str,
    write: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<Vec<u8>, E> {
    let file = Builder::new()
        .prefix(PARTIAL_PREFIX)
        .suffix(suffix)
        .tempfile()
        .map_err(DatasetError::io("cannot create a scratch file"))?;
    write(file.path())?;
    let bytes = fs::read(file.path()).map_err(DatasetError::io(format!(
        "cannot read back {}",
        file.path().display()
    )))?;
    Ok(bytes)
}

/// The files `*.<ext>` directly in `dir`, by name, each read whole; none when `dir` is not a
/// folder. How a page embeds an output folder's charts.
pub(crate) fn read_files(dir: &Path, ext: &str) -> Result<Vec<(String, Vec<u8>)>, DatasetError> {
    if !dir.is_dir() {
        return Ok(Vec::new());
    }
    let entries =
        fs::read_dir(dir).map_err(DatasetError::io(format!("cannot list {}", dir.display())))?;
    let mut paths: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == ext))
        .collect();
    paths.sort();
    paths
        .into_iter()
        .map(|p| {
            let bytes =
                fs::read(&p).map_err(DatasetError::io(format!("cannot read {}", p.display())))?;
            let name = p.file_name().unwrap_or_default().to_string_lossy().into();
            Ok((name, bytes))
        })
        .collect()
}
