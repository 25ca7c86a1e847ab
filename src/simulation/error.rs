//! Why a simulation or spectrum setting cannot be used.

use thiserror::Error;

use crate::util::shown::Shown;

use crate::util::spelling::did_you_mean;

/// A simulation or spectrum setting that cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SettingsError {
    #[error("{name} = {} is not allowed: it {requirement}", Shown(*value))]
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
        did_you_mean(suggestion.as_deref())
    )]
    UnknownSignal {
        name: String,
        suggestion: Option<String>,
        valid: String,
    },
}
