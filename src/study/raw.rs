//! The study file as written: serde structures mirroring the TOML, every field optional where
//! the format allows, nothing checked beyond types. [`super::validate`] turns them into a
//! [`super::Study`].

use std::collections::BTreeMap;

use serde::Deserialize;
use toml::Spanned;

/// A whole study file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawStudy {
    pub study: Spanned<RawHeader>,
    pub base: Option<RawBase>,
    #[serde(default)]
    pub axis: Vec<Spanned<RawAxis>>,
    pub sampling: Option<Spanned<RawSampling>>,
    pub simulation: Option<RawSimulation>,
    pub analysis: Option<Spanned<RawAnalysis>>,
    pub optimize: Option<Spanned<RawOptimize>>,
    pub intervals: Option<Spanned<RawIntervals>>,
    pub output: Option<RawOutput>,
}

/// `[intervals]`: safe intervals of stiffnesses and inertias at the base design (a margin
/// map for two keys), written next to the dataset.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawIntervals {
    /// Keys whose intervals are found, each with the others held.
    #[serde(default)]
    pub vary: Vec<Spanned<String>>,
    /// Searched range [min, max] per key (default base / 4 to base x 4).
    #[serde(default)]
    pub range: BTreeMap<String, [f64; 2]>,
    /// Required relative margin, 0-1 (default 0.05).
    pub margin: Option<f64>,
    /// Relative tolerance of every interval end and map boundary point (default 1e-6).
    pub tolerance: Option<f64>,
    /// Grid points per axis of the two-key map (default 41).
    pub map_points: Option<u64>,
}

/// `[study]`: name, description and the master seed.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawHeader {
    pub name: Spanned<String>,
    pub description: Option<String>,
    /// Master seed of every random choice in the study (default 0).
    pub seed: Option<u64>,
}

/// `[base]`: the gearbox every variant starts from.
#[derive(Debug, Deserialize)]
pub struct RawBase {
    /// Preset name (default `seed`).
    pub preset: Option<Spanned<String>>,
    /// Overrides by canonical key, e.g. `"mesh.kv_ratio" = 0.1`.
    #[serde(default)]
    pub set: BTreeMap<Spanned<String>, Spanned<f64>>,
    /// Everything else: the model policies by name (`mesh_shape = "contact_length"`), checked
    /// against [`crate::model::Policy`] in validation (serde cannot keep spans here).
    #[serde(flatten)]
    pub models: BTreeMap<String, toml::Value>,
}

/// One `[[axis]]`: a key (or several keys varied together) and its values.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawAxis {
    /// One canonical key.
    pub key: Option<Spanned<String>>,
    /// Several canonical keys varied together (a coupled axis); `values` then holds lists.
    pub keys: Option<Vec<Spanned<String>>>,
    /// Explicit values: numbers, or lists of numbers for a coupled axis.
    pub values: Option<Spanned<Vec<toml::Value>>>,
    /// Continuous range start (with `to`).
    pub from: Option<f64>,
    /// Continuous range end.
    pub to: Option<f64>,
    /// Grid points over [from, to].
    pub count: Option<u64>,
    /// `linear` (default) or `log` spacing of [from, to].
    pub spacing: Option<Spanned<String>>,
    /// Whole-number range [first, last], inclusive (tooth counts).
    pub range: Option<Spanned<[i64; 2]>>,
    /// Step of `range` (default 1).
    pub step: Option<i64>,
    /// `driver` or `load`: this axis varies that torque's history over `profiles`.
    pub torque: Option<Spanned<String>>,
    /// Torque histories of a torque axis.
    pub profiles: Option<Vec<Spanned<RawProfile>>>,
    /// A model policy ([`crate::model::Policy`]): this axis varies it over `values` (names,
    /// e.g. `["sinusoid", "contact_length"]`).
    pub model: Option<Spanned<String>>,
}

/// A torque history, as a multiple of the operating torque.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawProfile {
    /// `constant`, `step`, `ramp`, `sinusoid`, `gusts` or `csv`.
    pub kind: Spanned<String>,
    /// step: time of the step, s.
    pub at_s: Option<f64>,
    /// step and ramp: torque factor after the change.
    pub factor: Option<f64>,
    /// ramp: start and end times, s.
    pub start_s: Option<f64>,
    pub end_s: Option<f64>,
    /// sinusoid: relative amplitude, frequency (Hz) and phase (rad, default 0).
    pub amplitude: Option<f64>,
    pub frequency_hz: Option<f64>,
    pub phase_rad: Option<f64>,
    /// gusts: RMS of the relative fluctuation, and its cut-off frequency, Hz.
    pub intensity: Option<f64>,
    pub cutoff_hz: Option<f64>,
    /// gusts: base seed (default 0); each variant's realisation also depends on the study
    /// seed and the variant index.
    pub seed: Option<u64>,
    /// csv: file of `time_s,factor` rows, relative to the study file.
    pub path: Option<String>,
}

/// `[sampling]`: how variants are drawn from the axes.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSampling {
    /// `grid` (default), `lhs`, `sobol`, `random`, `saltelli` or `morris`.
    pub method: Option<Spanned<String>>,
    /// Number of variants for lhs, sobol and random; base rows N for saltelli; trajectories r
    /// for morris.
    pub samples: Option<u64>,
    /// Grid levels p of a Morris design (even, default 4).
    pub levels: Option<u64>,
    /// Seed of this sampling (default: the study seed).
    pub seed: Option<u64>,
}

/// `[simulation]`: the settings of every run (defaults as `gearsweep simulate`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSimulation {
    pub t_end: Option<f64>,
    pub t_settle: Option<f64>,
    pub method: Option<Spanned<String>>,
    pub rtol: Option<f64>,
    pub atol: Option<f64>,
    pub sample_rate_hz: Option<f64>,
    pub nfft: Option<u64>,
    pub signal: Option<Spanned<String>>,
    pub harmonics: Option<u32>,
    pub peak_threshold: Option<f64>,
    pub max_peaks: Option<u64>,
    pub presence_factor: Option<f64>,
    pub divergence_factor: Option<f64>,
}

/// `[output]`: where results go and what is kept.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawOutput {
    /// Output directory (default `results/<study name>`).
    pub dir: Option<String>,
    /// Per-variant spectra kept: `none` (default), `peaks` or `full`.
    pub spectra: Option<Spanned<String>>,
    /// Variants per Parquet part file (default 1000).
    pub chunk_size: Option<u64>,
}

/// `[analysis]`: steady-state method, stability and the operating speed range.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawAnalysis {
    /// `integrate` (default) or `periodic`.
    pub steady_state: Option<Spanned<String>>,
    /// `floquet` (default) or `none`.
    pub stability: Option<Spanned<String>>,
    /// Driver speed range [min, max] of the resonance margin, rpm.
    pub speed_range_rpm: Option<Spanned<[f64; 2]>>,
    /// Samples per period of the periodic orbit (default 512).
    pub samples_per_period: Option<u64>,
    /// Points of each variant's speed response over `speed_range_rpm` (default 0: none).
    pub response_points: Option<Spanned<u64>>,
    /// Speeds where each response's attractor search looks for isolated branches (default 0).
    pub response_search_points: Option<Spanned<u64>>,
    /// Mesh strain-energy share from which a mode is critical, 0-1 (default 0.1).
    pub critical_energy: Option<Spanned<f64>>,
    /// Shaft orders 1..=N of every shaft among the margin's excitations (default 0: none).
    pub shaft_orders: Option<Spanned<u32>>,
    /// Sidebands h f_m +- k f_r, k = 1..=N, among the excitations (default 0: none).
    pub sidebands: Option<Spanned<u32>>,
    /// The tooth-repeat frequencies among the excitations (default false).
    pub tooth_repeat: Option<bool>,
}

/// `[optimize]`: the surrogate, the constraints and the closed loop.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawOptimize {
    /// Column minimised: `dynamic_factor_max` (default), `dynamic_factor_1`,
    /// `dynamic_factor_2`, `signal_rms` or `amp_<frequency>` (e.g. `amp_2f_m2`).
    pub metric: Option<Spanned<String>>,
    /// Design variables: keys of continuous range axes (default: every range axis).
    pub variables: Option<Vec<Spanned<String>>>,
    /// `diagonal_dominance` (default) or `free`.
    pub convexity: Option<Spanned<String>>,
    /// `log` (default: fit ln(metric)) or `none`.
    pub transform: Option<Spanned<String>>,
    /// Cross-validation folds (default 5).
    pub folds: Option<u64>,
    /// Relative distance every natural frequency keeps from every mesh harmonic (default 0.05).
    pub resonance_margin: Option<f64>,
    /// `resonance_margin` (default) or `api684`.
    pub criterion: Option<Spanned<String>>,
    /// Mesh harmonics avoided (default: `simulation.harmonics`).
    pub harmonics: Option<u32>,
    /// Driver speed range [min, max], rpm (default: `analysis.speed_range_rpm`, else the base
    /// speed).
    pub speed_range_rpm: Option<Spanned<[f64; 2]>>,
    /// Candidates simulated per round (default 3).
    pub candidates: Option<u64>,
    /// Relative agreement of prediction and truth that ends the loop (default 0.05).
    pub tolerance: Option<f64>,
    /// Most rounds (default 4).
    pub max_rounds: Option<u64>,
    /// Variants sampled around the best candidate per round (default 40).
    pub refine_samples: Option<u64>,
    /// `kriging` (default, global) or `quadratic` (local).
    pub surrogate: Option<Spanned<String>>,
    /// Kriging: proposals evaluated per round (default 4).
    pub batch: Option<u64>,
    /// Kriging: true evaluations in all (default 200).
    pub max_evaluations: Option<u64>,
    /// Kriging: stop when the best expected improvement is below this fraction of the
    /// metric's spread (default 1e-4).
    pub ei_tolerance: Option<f64>,
    /// Box width kept per round (default 0.5).
    pub shrink: Option<f64>,
    #[serde(default)]
    pub constraint: Vec<Spanned<RawConstraint>>,
    /// Several objectives: the metric, then the name of an `[[optimize.cost]]` (Kriging).
    pub objectives: Option<Spanned<Vec<String>>>,
    /// Linear costs of design values an objective can name.
    #[serde(default)]
    pub cost: Vec<Spanned<RawCost>>,
    /// Tolerances: the metric as a quantile, the margin as a probability (Kriging).
    pub tolerances: Option<Spanned<RawTolerances>>,
}

/// A linear cost `sum terms[key] * key`, minimised as an objective.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCost {
    pub name: String,
    pub terms: BTreeMap<String, f64>,
}

/// `[optimize.tolerances]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawTolerances {
    /// Scenarios per design (default 32).
    pub samples: Option<u64>,
    /// Quantile of the metric minimised (default 0.95).
    pub quantile: Option<f64>,
    /// Largest P[margin < resonance_margin] allowed (default: the nominal margin only).
    pub max_probability: Option<f64>,
    /// Confidence of the reported intervals (default 0.95).
    pub confidence: Option<f64>,
    /// Per key: `{ normal = sigma }` or `{ uniform = half_width }`, relative.
    #[serde(default)]
    pub spread: BTreeMap<String, RawSpread>,
}

/// One key's distribution, relative to its nominal value.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSpread {
    pub normal: Option<f64>,
    pub uniform: Option<f64>,
}

/// A linear budget: `min <= sum terms[key] * key <= max`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawConstraint {
    pub name: Option<String>,
    pub terms: BTreeMap<String, f64>,
    pub min: Option<f64>,
    pub max: Option<f64>,
}
