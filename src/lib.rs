//! gearsweep: the torsional dynamics of two-stage spur gearboxes, after the six-DOF model of
//! "a six DOF dynamic model of a two-stage gearbox" (MATEC Web of Conferences 347, 00030,
//! 2021), called "the seed" throughout.
//!
//! The numerical core (up to [`variant_run`]) does no I/O; [`dataset`] and the layers on top
//! of it read and write studies, datasets and outputs, every file through [`dataset`]. The layers, bottom
//! to top, as `tests/suite/architecture.rs` checks them (a module uses only those below it;
//! `docs/architecture.md` draws them):
//! - [`util`]: hashing, random-access sampling, spelling suggestions, named enums;
//! - [`solver`]: RK45, DOP853 and BDF steppers with dense output, the integration loop that samples them
//!   (`solver::integration`), and
//!   switch location for piecewise fields;
//! - [`orbit`]: periodic orbits of piecewise time-periodic systems by shooting, their Floquet
//!   multipliers, pseudo-arclength continuation with bifurcations;
//! - [`model`]: parameter keys and model policies declared once, the validated six-DOF model,
//!   characteristic frequencies;
//! - [`spectrum`], [`modal`], [`transition`]: amplitude spectra, peaks and their labels; modes
//!   with their strain-energy shares and MAC tracking; the one-period transition map of the
//!   linear time-periodic model (exact propagation);
//! - [`simulation`]: one run from settings to report;
//! - [`floquet`], [`campbell`]: Floquet multipliers and the periodic steady state, Campbell
//!   diagrams and (critical) resonance margins;
//! - [`intervals`]: exact safe intervals of a stiffness or inertia over a speed range;
//! - [`nonlinear`]: the gearbox with backlash: its coexisting periodic orbits, the speed
//!   response by continuation and by run-up and run-down;
//! - [`row`]: the row of metrics a variant produces and the dataset's columns;
//! - [`optimize`], [`sensitivity`]: surrogates, Kriging and constrained optimization with
//!   Clarabel; the Saltelli and Morris designs, Sobol indices and elementary effects;
//! - [`study`]: study files validated into typed studies, variants drawn lazily by index;
//! - [`variant_run`]: one variant of a study run and reduced to its row;
//! - [`dataset`]: the one layer that touches files: study files and their identity, the
//!   output-folder policy, datasets written and read with their guarantees, shards, merge;
//! - [`runner`]: a study's variants across threads into a dataset or memory;
//! - [`design_loop`]: a study's optimization from its dataset to its answer: the true model, the
//!   saved state, ask/tell rounds checked against their own study and proposals;
//! - [`chart`]: the PNG charts every frontend draws the same way;
//! - [`command`]: each command's computation as a frontend calls it: a typed request, its
//!   answer, the answer's JSON and the files it writes (simulate, modes, intervals,
//!   response, the study-level charts, a study described, Slurm scripts);
//! - [`report`]: one self-contained HTML page of a dataset and the analyses beside it;
//! - [`error`]: [`Error`], every module's error gathered.
//!
//! The `gearsweep` binary (arguments, messages, exit codes, printing) sits on top.
//!
//! ```
//! use gearsweep::model::{ParamKey, Preset};
//! use gearsweep::simulation::{simulate, SimulationOptions};
//!
//! // The seed gearbox with a stiffer first shaft, simulated for 2 s.
//! let mut params = Preset::Seed.params();
//! params.set(ParamKey::ShaftStiffness(1), 9.0e3);
//! let gearbox = params.validate()?;
//! let settings = SimulationOptions { t_end: 2.0, ..Default::default() }.validate()?;
//! let report = simulate(&gearbox, &settings)?;
//! assert!(report.status.is_ok());
//! assert!((report.frequencies.mesh_hz[0] - 437.333).abs() < 1e-3); // 32 teeth at 820 rpm
//! assert_eq!(report.peaks[0].label.as_deref(), Some("2f_m2"));
//! # Ok::<(), gearsweep::Error>(())
//! ```

pub mod campbell;
pub mod chart;
pub mod command;
pub mod dataset;
pub mod design_loop;
pub mod error;
pub mod floquet;
pub mod intervals;
pub mod modal;
pub mod model;
pub mod nonlinear;
pub mod optimize;
pub mod orbit;
pub mod report;
pub mod row;
pub mod runner;
pub mod sensitivity;
pub mod simulation;
pub mod solver;
pub mod spectrum;
pub mod study;
pub mod transition;
pub mod util;
pub mod variant_run;

pub use error::{Error, ModalError, ParamError, SettingsError, UnknownName};

// The face docs/library.md lists, at the crate root: `gearsweep::Preset`, `gearsweep::simulate`
// and the rest need no module path.
pub use command::OptionStyle;
pub use dataset::{
    merge_shards, Dataset, DatasetError, DatasetWriter, OutputFolder, OutputKind, ReadPolicy,
    Resume, StudyFile,
};
pub use design_loop::{AskTell, DesignLoopError, Optimization};
pub use intervals::IntervalSpec;
pub use modal::{analyse, ModalAnalysis};
pub use model::{Gearbox, GearboxParams, ParamKey, Preset};
pub use nonlinear::{speed_response, ResponseOptions, SpeedResponse};
pub use report::{write_report, ReportRequest};
pub use runner::{run_study, thread_pool, MemorySink};
pub use simulation::{simulate, SimulationOptions, SimulationReport};
pub use util::error_kind::ErrorKind;
