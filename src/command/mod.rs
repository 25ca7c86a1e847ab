//! Each one-gearbox command's computation, as any frontend calls it: a typed request,
//! validated once, its answer, the answer's JSON (the one `--json` prints) and the files it
//! writes into an output folder. The CLI parses flags into these requests and prints; the
//! Python package builds the same requests from keyword arguments.
//!
//! - [`simulate`]: one run, its report JSON, series, spectrum and plots;
//! - [`modes`]: modes, the Campbell diagram, the critical margin and a Floquet scan;
//! - [`intervals`]: the safe intervals of stiffnesses and inertias;
//! - [`response`]: the speed response with backlash;
//! - [`figures`]: the charts of the study-level answers (sensitivity, optimization);
//! - [`describe`]: a study described in words, as `check` prints it;
//! - [`slurm`]: the job scripts of a study on a Slurm cluster;
//! - [`bench`]: the machine and the medians a benchmark reports.

pub mod bench;
pub mod describe;
pub mod figures;
pub mod intervals;
pub mod keys;
pub mod modes;
pub mod optimize;
pub mod response;
pub mod run;
pub mod sensitivity;
pub mod simulate;
pub mod slurm;

use crate::util::error_kind::ErrorKind;
use thiserror::Error;

use crate::campbell::{SpeedRange, SpeedRangeError};
use crate::chart::ChartError;
use crate::dataset::DatasetError;
use crate::floquet::FloquetError;
use crate::intervals::IntervalError;
use crate::modal::ModalError;
use crate::model::{BaseError, BaseSpec, GearboxParams, ModelChoice, ParamError, ParamKey, Preset};
use crate::nonlinear::ResponseError;
use crate::simulation::SettingsError;

pub use crate::util::option_style::OptionStyle;

/// The environment variable that forces the integrators' CPU path (`baseline`, `avx2`).
pub const CPU_VARIABLE: &str = "GEARSWEEP_CPU";

/// Takes the integrators' CPU path from [`CPU_VARIABLE`] when it is set, as every frontend
/// does when it starts (the command line, the Python package): a value that is no path is
/// refused, naming the variable.
pub fn choose_cpu_path() -> Result<(), CommandError> {
    use crate::solver::cpu::{choose, CpuPath};
    use crate::util::named::Named;
    let Some(value) = std::env::var_os(CPU_VARIABLE) else {
        return Ok(());
    };
    let value = value.to_string_lossy();
    let path = CpuPath::parse_name(&value).map_err(|e| CommandError::Environment {
        variable: CPU_VARIABLE,
        value: value.to_string(),
        why: e.to_string(),
    })?;
    choose(path);
    Ok(())
}

/// Why a command's request was refused or its computation failed.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum CommandError {
    /// An option outside its range; `option` is its snake_case name.
    #[error("{option} {message}")]
    Option {
        option: &'static str,
        message: String,
    },
    #[error(transparent)]
    Param(#[from] ParamError),
    /// A key override or model choice the gearbox cannot be built with.
    #[error(transparent)]
    Base(#[from] BaseError),
    #[error(transparent)]
    Settings(#[from] SettingsError),
    #[error(transparent)]
    SpeedRange(#[from] SpeedRangeError),
    #[error(transparent)]
    Interval(#[from] IntervalError),
    /// A range given for a key that is not varied, or a second range for one key.
    #[error("the range of {key}: {why}")]
    Range { key: ParamKey, why: RangeFault },
    /// A study's `[intervals]` section that cannot be answered.
    #[error("[intervals]: {0}")]
    StudyIntervals(IntervalError),
    #[error(transparent)]
    Response(#[from] ResponseError),
    #[error("modal analysis failed: {0}")]
    Modal(#[from] ModalError),
    #[error("Floquet analysis at {rpm:.1} rpm: {source}")]
    Floquet {
        rpm: f64,
        #[source]
        source: FloquetError,
    },
    #[error("shooting failed: {0}")]
    Shooting(#[source] FloquetError),
    #[error(transparent)]
    Chart(#[from] ChartError),
    #[error(transparent)]
    Sbatch(#[from] slurm::SbatchError),
    #[error(transparent)]
    Dataset(#[from] DatasetError),
    #[error(transparent)]
    DesignLoop(#[from] crate::design_loop::DesignLoopError),
    /// A benchmark run that failed (the seed's own runs: a defect, not the request's).
    #[error("the benchmark's {what} failed: {why}")]
    Bench { what: &'static str, why: String },
    /// An environment variable gearsweep reads, set to a value it cannot take.
    #[error("{variable}={value}: {why}; unset it or give one of those")]
    Environment {
        variable: &'static str,
        value: String,
        why: String,
    },
}

impl CommandError {
    fn option(option: &'static str, message: impl Into<String>) -> CommandError {
        CommandError::Option {
            option,
            message: message.into(),
        }
    }

    /// Whether the request was at fault (nothing was computed or written).
    pub fn is_bad_input(&self) -> bool {
        match self {
            CommandError::Option { .. }
            | CommandError::Param(_)
            | CommandError::Base(_)
            | CommandError::Settings(_)
            | CommandError::SpeedRange(_)
            | CommandError::Interval(_)
            | CommandError::Range { .. }
            | CommandError::StudyIntervals(_)
            | CommandError::Environment { .. } => true,
            CommandError::Response(e) => e.kind() == ErrorKind::BadInput,
            CommandError::Dataset(e) => e.is_bad_input(),
            CommandError::DesignLoop(e) => e.is_bad_input(),
            CommandError::Chart(e) => e.kind() == ErrorKind::BadInput,
            _ => false,
        }
    }

    /// The kind of failure ([`ErrorKind`]).
    pub fn kind(&self) -> ErrorKind {
        match self {
            CommandError::Dataset(e) => e.kind(),
            CommandError::DesignLoop(e) => e.kind(),
            CommandError::Chart(e) => e.kind(),
            CommandError::Response(e) => e.kind(),
            e if e.is_bad_input() => ErrorKind::BadInput,
            _ => ErrorKind::Internal,
        }
    }

    /// The message, with an option named in `style`.
    pub fn describe(&self, style: OptionStyle) -> String {
        match self {
            CommandError::Option { option, message } => {
                format!("{} {message}", style.name(option))
            }
            CommandError::Base(BaseError::Unused { key, why, .. }) => format!(
                "{}: it has no effect here: {why}; remove it or choose the model that uses it",
                style.assignment(&key.name())
            ),
            CommandError::Base(BaseError::Conflict { first, second, .. }) => format!(
                "{} and {} both set the same value; give it once",
                style.assignment(&first.name()),
                style.assignment(&second.name())
            ),
            CommandError::Range { key, why } => {
                format!("{}: {why}", style.range_for(&key.name()))
            }
            other => other.to_string(),
        }
    }
}

/// What is wrong with a range given for a varied key.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum RangeFault {
    #[error("the key is not among the varied keys; give ranges for the keys varied")]
    NotVaried,
    #[error("given twice; give each key one range")]
    Twice,
}

/// The gearbox a one-gearbox command is asked about: `preset` with `sets` (key overrides, in
/// the order given) and `models` applied, built and validated by the same [`BaseSpec`] as a
/// study's `[base]`. A key that the chosen models do not use is refused, since it would
/// change nothing.
pub fn gearbox_params(
    preset: Preset,
    sets: Vec<(ParamKey, f64)>,
    models: Vec<ModelChoice>,
) -> Result<GearboxParams, CommandError> {
    Ok(BaseSpec {
        preset,
        sets,
        models,
    }
    .build(&[])?)
}

/// `default` (multiples of the nominal speed) as a speed range.
pub fn default_speed_range(
    nominal_rpm: f64,
    default: [f64; 2],
) -> Result<SpeedRange, CommandError> {
    Ok(SpeedRange::new(
        default[0] * nominal_rpm,
        default[1] * nominal_rpm,
    )?)
}

/// Checks a mesh strain-energy share (0-1) named `option`.
fn check_share(option: &'static str, share: f64) -> Result<(), CommandError> {
    crate::campbell::check_critical_energy(share)
        .map(|_| ())
        .map_err(|why| CommandError::option(option, why.to_string()))
}
