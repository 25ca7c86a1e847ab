//! gearsweep: the torsional dynamics of two-stage spur gearboxes, after the six-DOF model of
//! "a six DOF dynamic model of a two-stage gearbox" (MATEC Web of Conferences 347, 00030,
//! 2021), called "the seed" throughout.
//!
//! The library is the numerical core and does no I/O:
//! - [`model`]: parameters, presets, the validated six-DOF model, characteristic frequencies;
//! - [`solver`]: RK45 and BDF steppers with dense output and a sampling driver;
//! - [`spectrum`]: amplitude spectra, peaks and their labels;
//! - [`modal`]: natural frequencies, mode shapes and damping ratios;
//! - [`simulation`]: one run from settings to report.
//!
//! The `gearsweep` binary (files, plots, the command line) sits on top.

pub mod error;
pub mod modal;
pub mod model;
pub mod simulation;
pub mod solver;
pub mod spectrum;

pub use error::{Error, ModalError, ParamError, SettingsError};
