//! A study file and every file it names, read and validated once, and the study's identity:
//! a hash of all of their contents, which a dataset's manifest and every part carry.

use std::cell::RefCell;
use std::path::{Path, PathBuf};

use crate::study::{parse_study_with, Study};
use crate::util::hash::hash_words;

use super::DatasetError;

/// A study as read: the validated study, its text and its identity.
#[derive(Debug, Clone)]
pub struct StudyFile {
    pub study: Study,
    /// The file it was read from.
    pub path: PathBuf,
    pub text: String,
    /// 16 hex digits over the study text and every file it read (name and content).
    pub identity: String,
}

impl StudyFile {
    /// Reads and validates a study file; errors carry the path and line. A missing,
    /// unreadable or non-UTF-8 file, or a folder, is bad input. Files the study names are
    /// read relative to its folder.
    pub fn load(path: &Path) -> Result<StudyFile, DatasetError> {
        let refuse = |message: String| DatasetError::StudyFile {
            path: path.to_path_buf(),
            message,
        };
        if path.is_dir() {
            return Err(refuse("is a folder, not a study file".into()));
        }
        let bytes =
            std::fs::read(path).map_err(|e| refuse(format!("cannot read the study file: {e}")))?;
        let text = String::from_utf8(bytes).map_err(|e| {
            refuse(format!(
                "is not UTF-8 text (byte {}); a study file is TOML",
                e.utf8_error().valid_up_to()
            ))
        })?;
        let folder = path.parent().map(Path::to_path_buf).unwrap_or_default();
        StudyFile::parse(path, text, &folder)
    }

    /// A study from its text, its input files read from `folder`.
    pub fn parse(path: &Path, text: String, folder: &Path) -> Result<StudyFile, DatasetError> {
        let inputs: RefCell<Vec<(String, String)>> = RefCell::new(Vec::new());
        let read = |name: &str| {
            let file = folder.join(name);
            let content = std::fs::read_to_string(&file)
                .map_err(|e| format!("cannot read {}: {e}", file.display()))?;
            inputs
                .borrow_mut()
                .push((name.to_string(), content.clone()));
            Ok(content)
        };
        let study = parse_study_with(&text, &read).map_err(|e| DatasetError::StudyFile {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let identity = identity(&text, &inputs.into_inner());
        Ok(StudyFile {
            study,
            path: path.to_path_buf(),
            text,
            identity,
        })
    }
}

/// The hash of the study text and its inputs. A study that reads no file hashes its text
/// alone, as before inputs were part of the identity.
fn identity(text: &str, inputs: &[(String, String)]) -> String {
    let mut bytes: Vec<u64> = text.bytes().map(u64::from).collect();
    for (name, content) in inputs {
        // A separator no text byte can be, then the input's name and content.
        bytes.push(u64::MAX);
        bytes.extend(name.bytes().map(u64::from));
        bytes.push(u64::MAX - 1);
        bytes.extend(content.bytes().map(u64::from));
    }
    format!("{:016x}", hash_words(&bytes))
}
