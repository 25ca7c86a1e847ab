//! What a run returns.

use serde::Serialize;

use super::signal::Signal;
use crate::modal::ModalAnalysis;
use crate::model::{CharacteristicFrequencies, ContactShare, FrequencyKind, StaticLoads};
use crate::solver::cpu::CpuPath;
use crate::solver::{Method, SolverStats, Termination};
use crate::spectrum::{AmplitudeSpectrum, Peak};
use crate::transition::PeriodMap;

crate::named_enum! {
/// How a run ended, as one word (its reason travels beside it).
pub enum RunStatus ("run status") {
    /// Reached t_end; the spectrum is valid.
    Ok = "ok",
    /// The response grew without bound (parametric instability or resonance).
    Unstable = "unstable",
    /// The response or the solver produced NaN or infinity.
    NonFinite = "non_finite",
    /// The step size underflowed.
    StepSizeUnderflow = "step_size_underflow",
    /// The step limit was reached before t_end.
    MaxSteps = "max_steps",
    /// BDF's iteration matrix was singular.
    SingularMatrix = "singular_matrix",
    /// Stopped on the user's request (`util::interrupt`); never written to a dataset.
    Interrupted = "interrupted",
}
}

impl RunStatus {
    pub fn is_ok(&self) -> bool {
        matches!(self, RunStatus::Ok)
    }
}

/// The amplitude found at one characteristic frequency.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CharacteristicAmplitude {
    pub name: String,
    pub kind: FrequencyKind,
    pub freq_hz: f64,
    /// The line's own amplitude, signal units: fitted by least squares over the window
    /// jointly with every other characteristic line, so the leakage of its neighbours (a
    /// sideband's of the mesh tone beside it) is not counted in it. NaN where the window
    /// cannot resolve the line: within its main lobe's half-width (2 bins Hann, 1 rectangle)
    /// of another line at a different frequency, of 0 Hz or of Nyquist, or beyond Nyquist.
    /// One frequency named twice (3f_m1 = 5f_m2) carries the one line's amplitude.
    pub amplitude: f64,
    /// The windowed transform's amplitude at exactly this frequency, signal units: the line
    /// plus what the other tones leak into it through the window (what `presence` weighs
    /// against the floor and `leakage`).
    pub windowed_amplitude: f64,
    /// `amplitude` relative to the largest spectral bin.
    pub rel_amplitude: f64,
    /// Median amplitude of the spectrum around it (its own main lobe left out).
    pub floor: f64,
    /// amplitude / floor.
    pub floor_ratio: f64,
    /// What the detected tones leak into this frequency through the window.
    pub leakage: f64,
    /// Stands at least `presence_factor` above the floor and twice above the leakage: really
    /// in the response, not a neighbour seen through the window.
    pub present: bool,
}

/// Samples of the analysed signal.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimeSeries {
    pub signal: Signal,
    /// Time of the first sample, s.
    pub t0: f64,
    pub sample_rate_hz: f64,
    pub values: Vec<f64>,
}

impl TimeSeries {
    pub fn time(&self, k: usize) -> f64 {
        self.t0 + k as f64 / self.sample_rate_hz
    }
}

/// Scalar results over the steady window.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SteadyMetrics {
    /// Window start and end, s.
    pub window_start_s: f64,
    pub window_end_s: f64,
    /// Mean of the analysed signal, signal units.
    pub signal_mean: f64,
    /// RMS of the signal's fluctuation about its mean, signal units.
    pub signal_rms: f64,
    /// Largest dynamic mesh force [mesh 1, 2], N.
    pub mesh_force_max: [f64; 2],
    /// Smallest dynamic mesh force [mesh 1, 2], N (negative only without backlash: the teeth
    /// would separate, which the linear mesh does not represent).
    pub mesh_force_min: [f64; 2],
    /// Time shares of the window each mesh spends apart and on its back flank (all 0 without
    /// backlash), sampled on the output grid.
    pub contact: ContactShare,
    /// Dynamic factor [mesh 1, 2]: peak mesh force / static mesh force (what AGMA's K_v
    /// estimates).
    pub dynamic_factor: [f64; 2],
    /// Residual of the start-up transient at the window start, exp(-sigma_min t): the slowest
    /// mode's decay. Above ~1e-3 the spectrum still holds transient content.
    pub transient_residual: f64,
}

/// Solver configuration and work.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SolverReport {
    pub method: Method,
    pub rtol: f64,
    pub atol: f64,
    #[serde(flatten)]
    pub stats: SolverStats,
    pub termination: Termination,
    /// Wall time of the integration, s.
    pub wall_s: f64,
    /// The instructions the explicit loops ran on (results do not depend on it).
    pub cpu: CpuPath,
}

/// Everything a run produced. When `status` is not ok, `spectrum`, `peaks`,
/// `characteristic` and `metrics` are empty: nothing is computed from a diverged response.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimulationReport {
    pub status: RunStatus,
    /// Why the run ended early (empty when ok).
    pub status_reason: String,
    pub modal: ModalAnalysis,
    pub frequencies: CharacteristicFrequencies,
    pub static_loads: StaticLoads,
    pub characteristic: Vec<CharacteristicAmplitude>,
    pub peaks: Vec<Peak>,
    pub spectrum: Option<AmplitudeSpectrum>,
    pub metrics: Option<SteadyMetrics>,
    pub series: TimeSeries,
    pub solver: SolverReport,
    /// Assumptions and caveats a reader of the results should know.
    pub notes: Vec<String>,
    /// The one-period map a run by exact propagation used (its Floquet multipliers need no
    /// second integration); `None` for the other methods.
    #[serde(skip)]
    pub period_map: Option<PeriodMap>,
}
