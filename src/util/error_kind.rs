//! The one classification of every error of the library, which each frontend maps once: the
//! command line to its exit code, Python to its exception type.

/// What kind of failure an error is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// The request was at fault (a key, a study, a folder, an option): nothing was computed
    /// or written. Exit 2; Python's `BadInput`.
    BadInput,
    /// The computation ran and found no answer (an unstable run, no orbit to continue, no
    /// feasible design); what it had was still reported or written. Exit 3; `GearsweepError`.
    NoAnswer,
    /// Reading or writing a file failed (the machine's, not the request's). Exit 1.
    Io,
    /// A failure of gearsweep itself or of the numerics that no input explains. Exit 1.
    Internal,
}

impl ErrorKind {
    /// The command line's exit code of this kind.
    pub fn exit_code(self) -> i32 {
        match self {
            ErrorKind::BadInput => 2,
            ErrorKind::NoAnswer => 3,
            ErrorKind::Io | ErrorKind::Internal => 1,
        }
    }
}
