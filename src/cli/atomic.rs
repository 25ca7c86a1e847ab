//! Atomic writes. Every file is written beside its final path under a unique hidden name
//! that is created exclusively (`tempfile`: `O_EXCL`, so no symlink or stale file is ever
//! followed or reused), flushed, and renamed into place; an interrupted write leaves at most
//! a `.partial-*` file, which the next run of the same dataset removes.

use std::fs;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use tempfile::{Builder, NamedTempFile};

use super::CliError;

/// Prefix of every temporary file.
pub const PARTIAL_PREFIX: &str = ".partial-";

/// A file being written, moved into place by [`Staged::commit`].
pub struct Staged {
    file: NamedTempFile,
    target: PathBuf,
}

impl Staged {
    /// A new, exclusively created temporary beside `target`, with `target`'s extension (an
    /// encoder may go by it).
    pub fn new(target: &Path) -> Result<Staged, CliError> {
        let dir = target.parent().filter(|d| !d.as_os_str().is_empty());
        let dir = dir.unwrap_or(Path::new("."));
        let name = target.file_name().unwrap_or_default().to_string_lossy();
        let suffix = target
            .extension()
            .map_or(String::new(), |e| format!(".{}", e.to_string_lossy()));
        let file = Builder::new()
            .prefix(&format!("{PARTIAL_PREFIX}{name}-"))
            .suffix(&suffix)
            .tempfile_in(dir)
            .map_err(|source| CliError::Io {
                context: format!("cannot create a temporary file in {}", dir.display()),
                source,
            })?;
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
    pub fn commit(self) -> Result<(), CliError> {
        self.file
            .as_file()
            .sync_all()
            .map_err(|source| CliError::Io {
                context: format!("cannot flush {}", self.file.path().display()),
                source,
            })?;
        let target = self.target;
        self.file.persist(&target).map_err(|e| CliError::Io {
            context: format!("cannot move {} into place", target.display()),
            source: e.error,
        })?;
        Ok(())
    }
}

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CliError> {
    let mut staged = Staged::new(path)?;
    staged
        .file()
        .write_all(bytes)
        .map_err(|source| CliError::Io {
            context: format!("cannot write {}", staged.path().display()),
            source,
        })?;
    staged.commit()
}

/// Writes `path` atomically with `write`, which is given the temporary's path.
pub fn write_with(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), CliError>,
) -> Result<(), CliError> {
    let staged = Staged::new(path)?;
    write(staged.path())?;
    staged.commit()
}
