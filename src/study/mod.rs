//! Studies: a base gearbox, the axes to vary, how to sample them, and the settings of every
//! run. A study file is parsed into [`raw`] structures, validated once into a [`Study`], and
//! its variants are then drawn lazily by index ([`Study::variant`]). No I/O: the caller reads
//! the file.

mod axes;
mod error;
mod intervals_section;
mod optimize_design;
mod parse;
mod raw;
mod sections;
mod source;
mod variant;

use serde::Serialize;

use crate::campbell::SpeedRange;
use crate::model::{GearboxParams, ModelChoice, ParamKey, Preset, TorqueProfile};
use crate::optimize::OptimizeSpec;
use crate::simulation::SimulationSettings;

pub use crate::row::{SteadyState, VariantId};
pub use error::StudyError;
pub use parse::{parse_study, parse_study_with, FileReader};
pub use variant::Variant;

crate::named_enum! {
/// How a continuous range is spaced.
pub enum Spacing ("spacing") {
    /// Equal differences between neighbours (default).
    Linear = "linear",
    /// Geometric: equal ratios between neighbours (both ends positive).
    Log = "log",
}
}

/// The values an axis takes.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum AxisDomain {
    /// Explicit points; each point holds one value per key of the axis.
    Points(Vec<Vec<f64>>),
    /// A continuous range: sampled anywhere in [from, to] by lhs/sobol/random, or at `count`
    /// evenly spaced points on a grid.
    Range {
        from: f64,
        to: f64,
        spacing: Spacing,
        count: Option<u64>,
    },
    /// Torque histories of the driver or the load (the axis has no keys).
    Profiles {
        side: TorqueSide,
        profiles: Vec<TorqueProfile>,
    },
    /// Values of one model policy (the axis has no keys).
    Models(Vec<ModelChoice>),
}

crate::named_enum! {
/// Which torque a profile axis varies.
pub enum TorqueSide ("torque") {
    /// The driver's torque history.
    Driver = "driver",
    /// The load's torque history.
    Load = "load",
}
}

/// One axis of a study: keys varied together and their domain.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Axis {
    pub keys: Vec<ParamKey>,
    pub domain: AxisDomain,
}

impl Axis {
    /// Axis name: its keys joined with `+`, or `torque.driver` / `torque.load`.
    pub fn name(&self) -> String {
        match &self.domain {
            AxisDomain::Profiles { side, .. } => format!("torque.{}", side.name()),
            AxisDomain::Models(choices) => choices[0].policy().name().to_string(),
            _ => self
                .keys
                .iter()
                .map(|k| k.name())
                .collect::<Vec<_>>()
                .join("+"),
        }
    }

    /// Number of grid points (the range's count for a range).
    pub(crate) fn grid_len(&self) -> Option<u64> {
        match &self.domain {
            AxisDomain::Points(p) => Some(p.len() as u64),
            AxisDomain::Range { count, .. } => *count,
            AxisDomain::Profiles { profiles, .. } => Some(profiles.len() as u64),
            AxisDomain::Models(choices) => Some(choices.len() as u64),
        }
    }

    /// Sets grid point `i` of the axis in `params`.
    pub(crate) fn apply_grid_point(&self, i: u64, params: &mut GearboxParams) {
        match &self.domain {
            AxisDomain::Points(p) => self.set(params, &p[i as usize]),
            AxisDomain::Range { count, .. } => {
                let n = count.expect("grid axes have a count");
                let u = if n <= 1 {
                    0.0
                } else {
                    i as f64 / (n - 1) as f64
                };
                self.set(params, &vec![self.at_fraction(u); self.keys.len()]);
            }
            AxisDomain::Profiles { side, profiles } => {
                side.set(params, profiles[i as usize].clone())
            }
            AxisDomain::Models(choices) => params.models.set(choices[i as usize]),
        }
    }

    /// Sets the point at fraction u in [0, 1) of the axis (a sampled coordinate).
    pub(crate) fn apply_sampled_point(&self, u: f64, params: &mut GearboxParams) {
        let pick = |n: usize| ((u * n as f64) as usize).min(n - 1);
        match &self.domain {
            AxisDomain::Points(p) => self.set(params, &p[pick(p.len())]),
            AxisDomain::Range { .. } => {
                self.set(params, &vec![self.at_fraction(u); self.keys.len()])
            }
            AxisDomain::Profiles { side, profiles } => {
                side.set(params, profiles[pick(profiles.len())].clone())
            }
            AxisDomain::Models(choices) => params.models.set(choices[pick(choices.len())]),
        }
    }

    fn set(&self, params: &mut GearboxParams, values: &[f64]) {
        for (k, v) in self.keys.iter().zip(values) {
            params.set(*k, *v);
        }
    }

    fn at_fraction(&self, u: f64) -> f64 {
        match &self.domain {
            AxisDomain::Range {
                from, to, spacing, ..
            } => match spacing {
                // The ends exactly as given (exp(ln x) is not always x).
                _ if u == 0.0 => *from,
                _ if u == 1.0 => *to,
                Spacing::Linear => from + u * (to - from),
                Spacing::Log => (from.ln() + u * (to.ln() - from.ln())).exp(),
            },
            _ => unreachable!("only ranges have fractions"),
        }
    }
}

impl TorqueSide {
    pub fn profile(self, params: &GearboxParams) -> &TorqueProfile {
        match self {
            TorqueSide::Driver => &params.loading.driver,
            TorqueSide::Load => &params.loading.load,
        }
    }

    fn set(self, params: &mut GearboxParams, profile: TorqueProfile) {
        match self {
            TorqueSide::Driver => params.loading.driver = profile,
            TorqueSide::Load => params.loading.load = profile,
        }
    }
}

/// How variants are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(tag = "method", rename_all = "snake_case")]
pub enum Sampling {
    /// Every combination of every axis's grid points.
    Grid,
    /// Latin hypercube: `samples` points, one per stratum of every axis.
    LatinHypercube { samples: u64, seed: u64 },
    /// Digitally shifted Sobol sequence (at most 16 axes).
    Sobol { samples: u64, seed: u64 },
    /// Independent uniform points.
    Random { samples: u64, seed: u64 },
    /// Saltelli's design for Sobol indices (`crate::sensitivity`): `base_samples` (N) rows of
    /// a 2d-dimensional Sobol sequence, each giving d + 2 variants (A, B and A with one axis
    /// from B), N (d + 2) in all; at most 8 axes.
    Saltelli { base_samples: u64, seed: u64 },
    /// Morris's elementary-effects design (`crate::sensitivity`): `trajectories` (r) paths of
    /// d + 1 points on a `levels`-level grid, one axis moved per step; r (d + 1) variants.
    Morris {
        trajectories: u64,
        levels: u32,
        seed: u64,
    },
}

crate::named_enum! {
/// Which per-variant spectra are written, besides the one-row-per-variant table.
pub enum SpectraPolicy ("spectra policy") {
    /// None (default).
    None = "none",
    /// The detected peaks of each variant.
    Peaks = "peaks",
    /// Every bin of each variant's spectrum (nfft/2 + 1 rows per variant).
    Full = "full",
}
}

/// Where results go.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OutputSettings {
    /// Output directory, as written (relative paths are relative to the working directory).
    pub dir: String,
    pub spectra: SpectraPolicy,
    /// Variants per Parquet part file.
    pub chunk_size: u64,
}

crate::named_enum! {
/// Whether parametric stability is assessed.
pub enum Stability ("stability policy") {
    /// Floquet multipliers over the shared mesh period, for periodic variants (default).
    Floquet = "floquet",
    /// Not assessed: the Floquet columns are NaN / null.
    None = "none",
}
}

/// `[analysis]`: what besides the run each variant gets.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AnalysisSettings {
    pub steady_state: SteadyState,
    pub stability: Stability,
    /// Driver speed range of the resonance margin, rpm (default: each variant's own speed).
    pub speed_range: Option<SpeedRange>,
    /// Samples of one period of the periodic orbit (default 512; a power of two is fastest).
    pub samples_per_period: usize,
    /// Points of each variant's speed response over `speed_range` by continuation (default 0:
    /// none); gives `dynamic_factor_peak`, `speed_at_peak_rpm` and `hysteresis_rpm`.
    pub response_points: usize,
    /// Speeds, evenly spaced in `speed_range`, where each variant's speed response runs the
    /// attractor search for isolated branches (default 0: none; about a second each).
    /// Period-doubled branches are always followed.
    pub response_search_points: usize,
    /// Share of a mode's strain energy in the meshes, 0-1, from which the mode counts for the
    /// critical resonance margin (default [`DEFAULT_CRITICAL_ENERGY`]; 0 counts every mode).
    pub critical_energy: f64,
    /// The excitations of the resonance margins: mesh harmonics 1..=`simulation.harmonics`,
    /// plus `shaft_orders`, `sidebands` and `tooth_repeat` (default none of these).
    pub orders: crate::campbell::ExcitationOrders,
}

/// Default `analysis.critical_energy`.
pub const DEFAULT_CRITICAL_ENERGY: f64 = 0.1;

impl AnalysisSettings {
    /// The speed range of a design's resonance margins and API 684 check: `speed_range`,
    /// else the design's own speed `speed_rpm` alone (the one rule of the dataset's columns
    /// and the report's tables).
    pub(crate) fn margin_range(&self, speed_rpm: f64) -> Option<SpeedRange> {
        self.speed_range.or_else(|| SpeedRange::at(speed_rpm).ok())
    }
}

impl Default for AnalysisSettings {
    fn default() -> Self {
        AnalysisSettings {
            steady_state: SteadyState::Integrate,
            stability: Stability::Floquet,
            speed_range: None,
            samples_per_period: 512,
            response_points: 0,
            response_search_points: 0,
            critical_energy: DEFAULT_CRITICAL_ENERGY,
            orders: crate::campbell::ExcitationOrders::default(),
        }
    }
}

/// A validated study. Only [`parse_study`] makes one.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Study {
    pub name: String,
    pub description: String,
    /// Master seed.
    pub seed: u64,
    pub preset: Preset,
    /// Base parameters (preset plus `[base.set]`), already validated.
    pub base: GearboxParams,
    /// The base gearbox's modes, which every variant's are tracked against (`None` when its
    /// eigen-analysis fails); computed once here rather than per variant.
    #[serde(skip)]
    pub base_modes: Option<crate::modal::ModalAnalysis>,
    pub axes: Vec<Axis>,
    pub sampling: Sampling,
    pub simulation: SimulationSettings,
    pub analysis: AnalysisSettings,
    /// The `[optimize]` section, if any.
    pub optimize: Option<OptimizeSpec>,
    /// The `[intervals]` section, if any: answered at the base design by `gearsweep run`.
    pub intervals: Option<crate::intervals::IntervalSpec>,
    pub output: OutputSettings,
}

impl Study {
    /// The alias keys (`mesh.kv_ratio`) the axes vary, in axis order: the dataset gives each
    /// a column under that name.
    pub(crate) fn alias_axes(&self) -> Vec<ParamKey> {
        self.axes
            .iter()
            .flat_map(|a| a.keys.iter().copied())
            .filter(|k| k.is_alias())
            .collect()
    }

    /// Names of the characteristic-frequency amplitude columns (without prefix), fixed by
    /// the study's harmonics setting: the `amp_`, `windowed_amp_` and `present_` columns.
    pub fn characteristic_names(&self) -> Vec<String> {
        crate::row::amplitude_names(self.simulation.options().harmonics)
    }

    /// Number of variants.
    pub fn variant_count(&self) -> u64 {
        match self.sampling {
            Sampling::Grid => self
                .axes
                .iter()
                .map(|a| a.grid_len().expect("validated"))
                .product(),
            Sampling::LatinHypercube { samples, .. }
            | Sampling::Sobol { samples, .. }
            | Sampling::Random { samples, .. } => samples,
            Sampling::Saltelli { base_samples, .. } => base_samples * (self.axes.len() as u64 + 2),
            Sampling::Morris { trajectories, .. } => trajectories * (self.axes.len() as u64 + 1),
        }
    }
}
