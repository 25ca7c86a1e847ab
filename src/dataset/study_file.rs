//! A study file and every file it names, read and validated once, and the study's identity:
//! a hash of what determines its rows ([`super::identity`]), which a dataset's manifest and
//! every part carry.

use std::cell::RefCell;
use std::path::{Path, PathBuf};

use super::identity::{
    first_difference, first_difference_from, identity, legacy_identity, loop_identity, loop_of,
    row_content, rows_of,
};
use super::DatasetError;
use crate::study::{parse_study_with, Study};

/// A study as read: the validated study, its text and its identity.
#[derive(Debug, Clone)]
pub struct StudyFile {
    pub study: Study,
    /// The file it was read from.
    pub path: PathBuf,
    pub text: String,
    /// 16 hex digits over what determines the rows: the row sections of the study and the
    /// content of every file it read ([`super::identity`]).
    pub identity: String,
    /// The identity of an optimization loop's saved state: the rows' and `[optimize]` but for
    /// its budget, batch and stopping tolerance, so a loop goes on when those change.
    pub loop_identity: String,
    /// The identity an earlier gearsweep gave the same file (its raw text), still recognised
    /// so that datasets written then stay readable.
    pub legacy_identity: String,
    /// The row sections of the study's TOML, which the identity hashes.
    pub row_content: toml::Table,
    /// The part of `[optimize]` that steers the Kriging loop, which the loop identity hashes
    /// beside the rows'.
    pub loop_content: toml::Table,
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
        let inputs = inputs.into_inner();
        let parsed: toml::Table = toml::from_str(&text).expect("a study that parsed is TOML");
        let (content, settings) = (rows_of(&parsed), loop_of(&parsed));
        let rows = identity(&content, &inputs);
        Ok(StudyFile {
            study,
            path: path.to_path_buf(),
            loop_identity: loop_identity(&settings, &rows),
            identity: rows,
            legacy_identity: legacy_identity(&text, &inputs),
            row_content: content,
            loop_content: settings,
            text,
        })
    }

    /// Whether a dataset or state of identity `stored` was made by this study as it stands:
    /// its identity, or the one an earlier gearsweep gave the same text.
    pub fn made(&self, stored: &str) -> bool {
        stored == self.identity || stored == self.legacy_identity
    }

    /// Whether an optimization state of identity `stored` belongs to this study's loop: its
    /// loop identity, or the one an earlier gearsweep gave the same text.
    pub(crate) fn made_loop(&self, stored: &str) -> bool {
        stored == self.loop_identity || stored == self.legacy_identity
    }

    /// The first loop setting in which this study differs from `saved`, a saved loop's
    /// [`Self::loop_content`]; when they agree the loop's rows are another study's.
    pub(crate) fn loop_difference(&self, saved: &toml::Table) -> String {
        first_difference_from(&self.loop_content, saved, &[], "the saved loop's").unwrap_or_else(
            || "the rows it was run on are another study's (its dataset differs)".to_string(),
        )
    }

    /// The first row-determining setting in which this study differs from the study text
    /// `other` (a dataset's copy), as `simulation.t_end: 2.0 in this study, 3.0 in the dataset's`; `skip` leaves
    /// dotted paths out. `None` when they agree or `other` is not TOML.
    pub(crate) fn difference_from(&self, other: &str, skip: &[&str]) -> Option<String> {
        first_difference(&self.row_content, &row_content(other)?, skip)
    }
}
