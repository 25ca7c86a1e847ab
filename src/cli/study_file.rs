//! Reading a study file and every file it names, and the study's identity: a hash of all of
//! their contents, which a dataset's manifest and every part it writes carry.

use std::cell::RefCell;
use std::path::Path;

use gearsweep::study::{parse_study_with, Study};
use gearsweep::util::hash::hash_words;

use super::CliError;

/// A study as read: its text and the identity of it and its inputs.
pub struct StudyFile {
    pub text: String,
    /// 16 hex digits over the study text and every file it read (name and content).
    pub identity: String,
}

/// Reads and validates a study file; errors carry the path and line. A missing, unreadable
/// or non-UTF-8 file, or a folder, is bad input (exit 2).
pub fn load(path: &Path) -> Result<(Study, StudyFile), CliError> {
    if path.is_dir() {
        return Err(CliError::Input(format!(
            "{} is a folder, not a study file",
            path.display()
        )));
    }
    let bytes = std::fs::read(path)
        .map_err(|e| CliError::Input(format!("cannot read study file {}: {e}", path.display())))?;
    let text = String::from_utf8(bytes).map_err(|e| {
        CliError::Input(format!(
            "{} is not UTF-8 text (byte {}); a study file is TOML",
            path.display(),
            e.utf8_error().valid_up_to()
        ))
    })?;
    let folder = path.parent().map(Path::to_path_buf).unwrap_or_default();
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
    let study = parse_study_with(&text, &read)
        .map_err(|e| CliError::Input(format!("{}: {e}", path.display())))?;
    let identity = identity(&text, &inputs.into_inner());
    Ok((study, StudyFile { text, identity }))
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
