//! A single gearbox run: settings, the signals it records, the run itself and its report.
//! No I/O.

mod error;
mod exact;
mod forces;
mod guard;
mod lanes;
mod report;
mod run;
mod settings;
mod signal;

pub use error::SettingsError;
pub use forces::ForceExtremes;
pub use lanes::simulate_lanes;
pub use report::{
    CharacteristicAmplitude, RunStatus, SimulationReport, SolverReport, SteadyMetrics, TimeSeries,
};
pub use run::{simulate, KV_ASSUMPTION};
pub use settings::{SeriesPolicy, SimulationOptions, SimulationSettings, MIN_NFFT, MIN_RTOL};
pub use signal::{Signal, SignalProbe};
