//! The library's error: every module's own error gathered in one type, so a caller can use
//! `?` across modules. Each names what was wrong and says what to do.

use thiserror::Error;

pub use crate::command::OptionStyle;
pub use crate::util::error_kind::ErrorKind;

pub use crate::campbell::{OrdersError, SpeedRangeError};
pub use crate::chart::ChartError;
pub use crate::command::CommandError;
pub use crate::dataset::DatasetError;
pub use crate::design_loop::DesignLoopError;
pub use crate::floquet::FloquetError;
pub use crate::intervals::IntervalError;
pub use crate::modal::ModalError;
pub use crate::model::{BaseError, ParamError};
pub use crate::nonlinear::ResponseError;
pub use crate::optimize::kriging::KrigingError;
pub use crate::optimize::qp::QpError;
pub use crate::optimize::search::SearchError;
pub use crate::optimize::surrogate::FitError;
pub use crate::optimize::OptimizeError;
pub use crate::orbit::ShootingError;
pub use crate::report::ReportError;
pub use crate::runner::ThreadsError;
pub use crate::sensitivity::SensitivityError;
pub use crate::simulation::SettingsError;
pub use crate::study::StudyError;
pub use crate::transition::TransitionError;
pub use crate::util::named::UnknownName;

/// Any error of the library.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum Error {
    #[error(transparent)]
    Param(#[from] ParamError),
    #[error(transparent)]
    Base(#[from] BaseError),
    #[error(transparent)]
    Settings(#[from] SettingsError),
    #[error(transparent)]
    Name(#[from] UnknownName),
    #[error(transparent)]
    Modal(#[from] ModalError),
    #[error(transparent)]
    Transition(#[from] TransitionError),
    #[error(transparent)]
    Floquet(#[from] FloquetError),
    #[error(transparent)]
    Shooting(#[from] ShootingError),
    #[error(transparent)]
    SpeedRange(#[from] SpeedRangeError),
    #[error(transparent)]
    Orders(#[from] OrdersError),
    #[error(transparent)]
    Interval(#[from] IntervalError),
    #[error(transparent)]
    Response(#[from] ResponseError),
    #[error(transparent)]
    Study(#[from] StudyError),
    #[error(transparent)]
    Fit(#[from] FitError),
    #[error(transparent)]
    Qp(#[from] QpError),
    #[error(transparent)]
    Search(#[from] SearchError),
    #[error(transparent)]
    Optimize(#[from] OptimizeError),
    #[error(transparent)]
    Kriging(#[from] KrigingError),
    #[error(transparent)]
    Sensitivity(#[from] SensitivityError),
    #[error(transparent)]
    Dataset(#[from] DatasetError),
    #[error(transparent)]
    DesignLoop(#[from] DesignLoopError),
    #[error(transparent)]
    Chart(#[from] ChartError),
    #[error(transparent)]
    Command(#[from] CommandError),
    #[error(transparent)]
    Report(#[from] ReportError),
    #[error(transparent)]
    Threads(#[from] ThreadsError),
}

impl Error {
    /// Whether the error is the input's (a bad key, study, folder or request), not the
    /// machine's or the numerics'.
    pub fn is_bad_input(&self) -> bool {
        self.kind() == ErrorKind::BadInput
    }

    /// The one classification every frontend maps: the command line to exit 2/3/1, Python
    /// to `BadInput` / `GearsweepError`.
    pub fn kind(&self) -> ErrorKind {
        match self {
            Error::Dataset(e) => e.kind(),
            Error::DesignLoop(e) => e.kind(),
            Error::Command(e) => e.kind(),
            Error::Report(e) => e.kind(),
            Error::Chart(e) => e.kind(),
            Error::Threads(e) => e.kind(),
            Error::Kriging(e) => e.kind(),
            Error::Optimize(e) => e.kind(),
            Error::Response(e) => e.kind(),
            Error::Modal(_)
            | Error::Transition(_)
            | Error::Floquet(_)
            | Error::Shooting(_)
            | Error::Fit(_)
            | Error::Qp(_)
            | Error::Search(_) => ErrorKind::Internal,
            _ => ErrorKind::BadInput,
        }
    }

    /// The message, with an option named the way the frontend spells it (`--speed-range` on
    /// the command line, `speed_range=` in Python).
    pub fn describe(&self, style: OptionStyle) -> String {
        match self {
            Error::Command(e) => e.describe(style),
            Error::Threads(e @ ThreadsError::OutOfRange(_)) => {
                format!("{} {e}", style.name("threads"))
            }
            e => e.to_string(),
        }
    }
}
