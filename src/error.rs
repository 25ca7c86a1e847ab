//! Typed errors of the library. Each names what was wrong and says what to do.

use thiserror::Error;

use crate::model::Requirement;

/// A gearbox parameter that cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ParamError {
    #[error(
        "unknown parameter key '{key}'{}; valid keys: {valid}",
        suggest(suggestion)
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
    #[error("{key} = {value} is not physical: it {requirement}")]
    NonPhysical {
        key: String,
        value: f64,
        requirement: Requirement,
    },
    #[error("unknown preset '{name}'; valid presets: {valid}")]
    UnknownPreset { name: String, valid: String },
    #[error("{message}")]
    Geometry { message: String },
}

/// A simulation or spectrum setting that cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SettingsError {
    #[error("{name} = {value} is not allowed: it {requirement}")]
    OutOfRange {
        name: &'static str,
        value: f64,
        requirement: &'static str,
    },
    #[error(
        "nfft = {nfft} samples at {sample_rate_hz} Hz needs {needed_s:.4} s of steady signal, \
         but the steady window [t_settle, t_end] is only {window_s:.4} s long; \
         lengthen t_end, shorten t_settle or lower nfft"
    )]
    WindowTooShort {
        nfft: usize,
        sample_rate_hz: f64,
        needed_s: f64,
        window_s: f64,
    },
    #[error(
        "unknown signal '{name}'{}; valid signals: {valid}",
        suggest(suggestion)
    )]
    UnknownSignal {
        name: String,
        suggestion: Option<String>,
        valid: String,
    },
    #[error("unknown solver method '{name}'; valid methods: rk45, bdf")]
    UnknownMethod { name: String },
}

/// An eigen-analysis that did not converge within its iteration cap.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModalError {
    #[error("{what} did not converge in {max_iterations} iterations; the matrices are likely ill-conditioned (check for extreme parameter ratios)")]
    NoConvergence {
        what: &'static str,
        max_iterations: usize,
    },
    #[error("expected exactly one rigid-body mode, found {found} near-zero eigenvalues; a shaft or mesh stiffness is probably too small relative to the others")]
    RigidBodyModes { found: usize },
}

/// Any error of the library.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Error {
    #[error(transparent)]
    Param(#[from] ParamError),
    #[error(transparent)]
    Settings(#[from] SettingsError),
    #[error(transparent)]
    Modal(#[from] ModalError),
}

fn suggest(s: &Option<String>) -> String {
    match s {
        Some(s) => format!(" (did you mean '{s}'?)"),
        None => String::new(),
    }
}
