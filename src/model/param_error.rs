//! Why a gearbox's parameters cannot be used.

use thiserror::Error;

use crate::util::shown::Shown;

use super::requirement::Requirement;
use crate::util::spelling::did_you_mean;

/// A gearbox parameter that cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ParamError {
    #[error(
        "unknown parameter key '{key}'{}; valid keys: {valid}",
        did_you_mean(suggestion.as_deref())
    )]
    UnknownKey {
        key: String,
        suggestion: Option<String>,
        valid: String,
    },
    #[error("'{text}' is not KEY=VALUE (for example shaft1.stiffness=9000)")]
    BadAssignment { text: String },
    #[error("{key}: '{text}' is not a finite number")]
    NotANumber { key: String, text: String },
    #[error("{key} = {} is not physical: it {requirement}", Shown(*value))]
    NonPhysical {
        key: String,
        value: f64,
        requirement: Requirement,
    },
    #[error("{key} = {} is outside its physical range [{min:e}, {max:e}] {unit}; check the value and its unit", Shown(*value))]
    OutOfRange {
        key: String,
        value: f64,
        min: f64,
        max: f64,
        unit: &'static str,
    },
    #[error("{message}")]
    Geometry { message: String },
}
