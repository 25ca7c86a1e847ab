//! The library's error: every module's own error gathered in one type, so a caller can use
//! `?` across modules. Each names what was wrong and says what to do.

use thiserror::Error;

pub use crate::campbell::SpeedRangeError;
pub use crate::floquet::FloquetError;
pub use crate::modal::ModalError;
pub use crate::model::{BaseError, ParamError};
pub use crate::optimize::qp::QpError;
pub use crate::optimize::search::SearchError;
pub use crate::optimize::surrogate::FitError;
pub use crate::optimize::OptimiseError;
pub use crate::simulation::SettingsError;
pub use crate::study::StudyError;
pub use crate::util::named::UnknownName;

/// Any error of the library.
#[derive(Debug, Clone, PartialEq, Error)]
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
    Floquet(#[from] FloquetError),
    #[error(transparent)]
    SpeedRange(#[from] SpeedRangeError),
    #[error(transparent)]
    Study(#[from] StudyError),
    #[error(transparent)]
    Fit(#[from] FitError),
    #[error(transparent)]
    Qp(#[from] QpError),
    #[error(transparent)]
    Search(#[from] SearchError),
    #[error(transparent)]
    Optimise(#[from] OptimiseError),
}
