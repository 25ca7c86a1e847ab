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

impl From<gearsweep::dataset::DatasetError> for CliError {
    fn from(e: gearsweep::dataset::DatasetError) -> CliError {
        use gearsweep::dataset::DatasetError;
        match e {
            e if e.is_bad_input() => CliError::Input(e.to_string()),
            DatasetError::Io { context, source } => CliError::Io { context, source },
            e => CliError::Internal(e.to_string()),
        }
    }
}

impl From<gearsweep::driver::DriverError> for CliError {
    fn from(e: gearsweep::driver::DriverError) -> CliError {
        match e {
            gearsweep::driver::DriverError::Dataset(d) => d.into(),
            e => CliError::Input(e.to_string()),
        }
    }
}

impl From<gearsweep::command::CommandError> for CliError {
    fn from(e: gearsweep::command::CommandError) -> CliError {
        use gearsweep::command::{CommandError, OptionStyle};
        match e {
            CommandError::Dataset(d) => d.into(),
            e if e.is_bad_input() => CliError::Input(e.describe(OptionStyle::Flag)),
            e if e.found_nothing() => CliError::NoAnswer(e.to_string()),
            e => CliError::Internal(e.to_string()),
        }
    }
}

impl From<gearsweep::chart::ChartError> for CliError {
    fn from(e: gearsweep::chart::ChartError) -> CliError {
        match e {
            gearsweep::chart::ChartError::Write(d) => d.into(),
            e => CliError::Internal(e.to_string()),
        }
    }
}

impl From<gearsweep::report::ReportError> for CliError {
    fn from(e: gearsweep::report::ReportError) -> CliError {
        match e {
            gearsweep::report::ReportError::Dataset(d) => d.into(),
            e if e.is_bad_input() => CliError::Input(e.to_string()),
            e => CliError::Internal(e.to_string()),
        }
    }
}

impl From<gearsweep::runner::ThreadsError> for CliError {
    fn from(e: gearsweep::runner::ThreadsError) -> CliError {
        match e {
            gearsweep::runner::ThreadsError::OutOfRange(_) => {
                CliError::Input(format!("--threads {e}"))
            }
            e => CliError::Internal(e.to_string()),
        }
    }
}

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
