//! Why a command failed, and its exit code.

use thiserror::Error;

use gearsweep::simulation::RunStatus;

/// Why the command failed, with its exit code.
#[derive(Debug, Error)]
pub enum CliError {
    /// Bad input: nothing was run or written.
    #[error("{0}")]
    Input(String),
    /// The run ended early; its report was still printed or written.
    #[error("the run ended with status '{}': {reason}", status.name())]
    RunFailed { status: RunStatus, reason: String },
    /// The computation ran and found no answer (no periodic orbit to continue).
    #[error("{0}")]
    NoAnswer(String),
    /// Writing output failed.
    #[error("{context}: {source}")]
    Io {
        context: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{0}")]
    Internal(String),
}

impl CliError {
    /// A library error as the command line reports it: its one classification
    /// ([`gearsweep::Error::kind`]) as the exit code, options named as flags.
    pub fn library(e: gearsweep::Error) -> CliError {
        use gearsweep::error::{ErrorKind, OptionStyle};
        let message = e.describe(OptionStyle::Flag);
        match e.kind() {
            ErrorKind::BadInput => CliError::Input(message),
            ErrorKind::NoAnswer => CliError::NoAnswer(message),
            ErrorKind::Io | ErrorKind::Internal => CliError::Internal(message),
        }
    }
}

/// Each library error converts through [`CliError::library`], so `?` keeps the one rule.
macro_rules! through_library {
    ($($error:ty),* $(,)?) => {$(
        impl From<$error> for CliError {
            fn from(e: $error) -> CliError {
                CliError::library(e.into())
            }
        }
    )*};
}

through_library!(
    gearsweep::Error,
    gearsweep::dataset::DatasetError,
    gearsweep::design_loop::DesignLoopError,
    gearsweep::command::CommandError,
    gearsweep::chart::ChartError,
    gearsweep::report::ReportError,
    gearsweep::runner::ThreadsError,
);

impl CliError {
    pub fn input(e: impl std::fmt::Display) -> CliError {
        CliError::Input(e.to_string())
    }

    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Input(_) => 2,
            CliError::RunFailed { .. } | CliError::NoAnswer(_) => 3,
            CliError::Io { .. } | CliError::Internal(_) => 1,
        }
    }
}
