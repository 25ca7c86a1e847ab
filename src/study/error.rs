//! A study file's errors: each names its key and line, and says what to do.

use thiserror::Error;

/// A study file that cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{}{key}: {message}", line.map_or(String::new(), |l| format!("line {l}: ")))]
pub struct StudyError {
    /// 1-based line of the offending entry, when known.
    pub line: Option<usize>,
    /// The key or table concerned, e.g. `axis[2].key` or `simulation.nfft`.
    pub key: String,
    pub message: String,
}

impl StudyError {
    /// The same error with `; hint` appended to its message.
    pub(crate) fn with_hint(mut self, hint: &str) -> StudyError {
        self.message = format!("{}; {hint}", self.message);
        self
    }
}
