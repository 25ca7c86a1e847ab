//! Surrogate-based design optimization: quadratic response surfaces fitted to sweep results,
//! minimised with Clarabel subject to bounds, linear budgets and resonance avoidance, and
//! refined against the true model until prediction and truth agree. No I/O: the caller
//! supplies the data and evaluates the true model.
//!
//! - [`qp`]: convex QPs through Clarabel;
//! - [`surrogate`]: quadratic fits (optionally convex), R^2 and k-fold cross-validation;
//! - [`search`]: the non-convex resonance-free set split into bands, one convex problem each;
//! - [`refine`]: the closed loop of fit, search, true evaluation and resampling;
//! - [`kriging`] and [`ego`]: the global alternative, Kriging with constrained expected
//!   improvement;
//! - [`outcome`]: what both loops report; [`feasible`]: the constraints test.

pub mod discrete;
pub mod ego;
pub mod feasible;
pub mod kriging;
pub mod outcome;
pub mod pareto;
pub mod qp;
pub mod refine;
pub mod robust;
pub mod search;
pub mod surrogate;

use serde::Serialize;

use crate::campbell::{
    excitations, margin_of, Excitation, ExcitationOrders, ResonanceMargin, SpeedRange,
};
use crate::model::{GearboxParams, ParamKey};
use crate::row::VariantRow;

pub use discrete::{DiscreteKind, DiscreteVariable, Level};
pub use outcome::{
    CandidateReport, KrigingRound, Outcome, RoundReport, Sample, StopReason, TrueModel,
};
pub use pareto::{LinearCost, ParetoPoint};
pub use refine::OptimizeError;
pub use robust::{Estimate, Spread, Tolerance, Tolerances};
pub use surrogate::{Convexity, FitQuality, Quadratic};

/// A continuous design variable and its range (physical units of its key).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DesignVariable {
    pub key: ParamKey,
    pub min: f64,
    pub max: f64,
}

impl DesignVariable {
    /// The scaled coordinate in [-1, 1] of a physical value.
    pub(crate) fn scaled(&self, value: f64) -> f64 {
        2.0 * (value - self.min) / (self.max - self.min) - 1.0
    }

    /// The physical value at the scaled coordinate `u` in [-1, 1].
    pub(crate) fn physical(&self, u: f64) -> f64 {
        self.min + 0.5 * (u + 1.0) * (self.max - self.min)
    }
}

/// `lower <= sum coef * value <= upper` over design variables, physical units.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinearConstraint {
    pub name: String,
    pub terms: Vec<(ParamKey, f64)>,
    pub lower: Option<f64>,
    pub upper: Option<f64>,
}

/// The metric a study minimises: a column of its variants table.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Metric {
    /// max(dynamic_factor_1, dynamic_factor_2).
    DynamicFactorMax,
    /// dynamic_factor_1 or dynamic_factor_2.
    DynamicFactor(usize),
    /// The largest dynamic factor of a stable orbit over the speed range (from the speed
    /// response's continuation; needs `analysis.response_points`).
    DynamicFactorPeak,
    /// The largest dynamic factor over every stable steady state the attractor search finds
    /// at the operating point (needs `analysis.steady_state = "periodic"`).
    DynamicFactorWorst,
    /// RMS of the analysed signal's fluctuation.
    SignalRms,
    /// Amplitude at a characteristic frequency: index into the amplitude columns, and name.
    Amplitude(usize, String),
}

impl Metric {
    /// Its column in the variants table.
    pub fn column(&self) -> String {
        match self {
            Metric::DynamicFactorMax => "dynamic_factor_max".into(),
            Metric::DynamicFactor(i) => format!("dynamic_factor_{i}"),
            Metric::DynamicFactorPeak => "dynamic_factor_peak".into(),
            Metric::DynamicFactorWorst => "dynamic_factor_worst".into(),
            Metric::SignalRms => "signal_rms".into(),
            Metric::Amplitude(_, name) => format!("amp_{name}"),
        }
    }

    /// What it measures, for every report: at the operating point `speed_rpm`, or the worst
    /// over the speed range of the speed response.
    pub fn meaning(&self, speed_rpm: f64, range: Option<SpeedRange>) -> String {
        match self {
            Metric::DynamicFactorPeak => match range {
                Some(r) => format!(
                    "the largest dynamic factor of a stable orbit over {:.0}-{:.0} rpm, from the speed response's continuation",
                    r.min_rpm, r.max_rpm
                ),
                None => "the largest dynamic factor over the speed range".into(),
            },
            Metric::DynamicFactorWorst => format!(
                "the largest dynamic factor over every stable steady state found at {speed_rpm:.0} rpm (periodic orbits of 1-4 mesh periods and motions that are not periodic)"
            ),
            m => format!("{} at the operating point, {speed_rpm:.0} rpm", m.column()),
        }
    }

    /// Its value in a row (NaN when the variant did not complete).
    pub fn of_row(&self, row: &VariantRow) -> f64 {
        match self {
            Metric::DynamicFactorMax => row.dynamic_factor[0].max(row.dynamic_factor[1]),
            Metric::DynamicFactor(i) => row.dynamic_factor[i - 1],
            Metric::DynamicFactorPeak => row.dynamic_factor_peak,
            Metric::DynamicFactorWorst => row.dynamic_factor_worst,
            Metric::SignalRms => row.signal_rms,
            Metric::Amplitude(i, _) => row.amplitudes[*i],
        }
    }
}

/// Every critical natural frequency at least `margin` (relative) from every excitation over
/// the speed range.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResonanceAvoidance {
    /// The rule the margin and orders come from.
    pub criterion: ResonanceCriterion,
    pub range: SpeedRange,
    /// The orders avoided (mesh harmonics from `optimize.harmonics`, else
    /// `simulation.harmonics`; the other orders from `[analysis]`).
    pub orders: ExcitationOrders,
    /// Their rays for the base gearbox (design variables never change tooth counts).
    pub excitations: Vec<Excitation>,
    pub margin: f64,
    /// `analysis.critical_energy`: the mesh strain-energy share from which a mode counts.
    pub critical_energy: f64,
    /// Whether each mode (ascending) is constrained: critical at the centre or a corner of
    /// the design box ([`critical_modes`]).
    pub critical_modes: Vec<bool>,
}

impl ResonanceAvoidance {
    /// The margin of the constrained modes among `natural_hz`.
    pub fn margin_of(&self, natural_hz: &[f64]) -> ResonanceMargin {
        self.margin_with(natural_hz, &self.excitations)
    }

    /// The margin of the constrained modes among `natural_hz` from `excitations` (a design's
    /// own when it changes tooth counts).
    pub(crate) fn margin_with(
        &self,
        natural_hz: &[f64],
        excitations: &[Excitation],
    ) -> ResonanceMargin {
        let counted = natural_hz
            .iter()
            .copied()
            .enumerate()
            .filter(|(j, _)| self.critical_modes.get(*j).copied().unwrap_or(true));
        margin_of(counted, excitations, self.range)
    }
}

/// Why the modes of a design box's centre or corner could not be found (`point` in the
/// scaled coordinates, -1 to 1 across each variable's range).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CornerError {
    #[error("the design at scaled point {point:?}: {source}")]
    Invalid {
        point: Vec<f64>,
        source: crate::model::ParamError,
    },
    #[error("the design at scaled point {point:?}: {source}")]
    Modal {
        point: Vec<f64>,
        source: crate::modal::ModalError,
    },
}

/// Which modes the resonance constraint holds: a mode counts when its mesh strain-energy
/// share reaches `critical_energy` at the centre of the design box or at any corner (all
/// corners up to [`search::MAX_CORNER_DIM`] variables, else the two ends of each axis). The
/// share is not monotone, so a mode critical only inside the box would be missed; every
/// mode counts when `critical_energy` is 0.
pub fn critical_modes(
    d: usize,
    design: &dyn Fn(&[f64]) -> GearboxParams,
    critical_energy: f64,
) -> Result<Vec<bool>, CornerError> {
    let mut points: Vec<Vec<f64>> = vec![vec![0.0; d]];
    if d <= search::MAX_CORNER_DIM {
        points.extend((0..1usize << d).map(|mask| {
            (0..d)
                .map(|j| if mask >> j & 1 == 1 { 1.0 } else { -1.0 })
                .collect()
        }));
    } else {
        for j in 0..d {
            for end in [-1.0, 1.0] {
                let mut u = vec![0.0; d];
                u[j] = end;
                points.push(u);
            }
        }
    }
    let mut critical = vec![false; crate::modal::MODE_COUNT];
    for u in &points {
        let p = design(u);
        let gearbox = p.validate().map_err(|source| CornerError::Invalid {
            point: u.clone(),
            source,
        })?;
        let modal = crate::modal::analyse(&gearbox).map_err(|source| CornerError::Modal {
            point: u.clone(),
            source,
        })?;
        for (c, m) in critical.iter_mut().zip(&modal.modes) {
            *c |= m.strain_energy.mesh_total() >= critical_energy;
        }
    }
    Ok(critical)
}

crate::named_enum! {
/// The rule that keeps the natural frequencies away from the excitations (`[optimize]
/// criterion`).
pub enum ResonanceCriterion ("resonance criterion") {
    /// `resonance_margin` (default 5 %) from the mesh harmonics and `[analysis]`'s other
    /// orders.
    ResonanceMargin = "resonance_margin",
    /// API 684's torsional rule: 10 % from the mesh harmonics and the shafts' 1x and 2x
    /// ([`crate::campbell::api684`]).
    Api684 = "api684",
}
}

crate::named_enum! {
/// The surrogate and the search on it.
pub enum SurrogateKind ("surrogate") {
    /// A convex quadratic minimised with Clarabel over the resonance-free pieces, refined in
    /// a shrinking box: fast, local (a smooth refinement near a known good design).
    Quadratic = "quadratic",
    /// Kriging with constrained expected improvement, batches of `batch` proposals per
    /// round: global over the box (the default).
    Kriging = "kriging",
}
}

/// The Kriging loop's budget and stopping rule.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct KrigingSettings {
    /// Proposals evaluated per round, in parallel (default 4).
    pub batch: usize,
    /// True evaluations in all, beyond the study's own runs (default 200).
    pub max_evaluations: usize,
    /// The loop stops when the best expected improvement of a feasible design is below this
    /// fraction of the spread of the fitted values (default 1e-4).
    pub ei_tolerance: f64,
}

impl Default for KrigingSettings {
    fn default() -> Self {
        KrigingSettings {
            batch: 4,
            max_evaluations: 200,
            ei_tolerance: 1e-4,
        }
    }
}

/// Runs the study's optimization: the quadratic loop or the Kriging one, by
/// `spec.surrogate`. `samples` are the study's usable results, `freq` the modal model at a
/// scaled point, `evaluate` the true model, `seed` fixes every random draw.
pub fn optimize(
    spec: &OptimizeSpec,
    samples: Vec<Sample>,
    freq: &search::FrequencyModel,
    evaluate: &mut TrueModel,
    seed: u64,
) -> Result<Outcome, OptimizeError> {
    match spec.surrogate {
        SurrogateKind::Quadratic => {
            if let Some(what) = spec.needs_kriging() {
                return Err(OptimizeError::NeedsKriging(what));
            }
            refine::optimize_quadratic(spec, samples, freq, evaluate, seed)
        }
        SurrogateKind::Kriging => ego::optimize_kriging(spec, samples, freq, evaluate, seed)
            .map_err(OptimizeError::Kriging),
    }
}

crate::named_enum! {
/// The scale the surrogate is fitted on.
pub enum Transform ("transform") {
    /// ln(metric) (default): dynamic factors and amplitudes span decades near resonance, and
    /// a quadratic in their logarithm is not dragged by the peaks. Needs positive values.
    Log = "log",
    /// The metric itself.
    None = "none",
}
}

impl Transform {
    pub(crate) fn forward(self, y: f64) -> f64 {
        match self {
            Transform::None => y,
            Transform::Log => y.ln(),
        }
    }

    pub fn inverse(self, z: f64) -> f64 {
        match self {
            Transform::None => z,
            Transform::Log => z.exp(),
        }
    }
}

/// A validated `[optimize]` section.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OptimizeSpec {
    pub metric: Metric,
    /// The continuous design variables: the first coordinates of a scaled design point.
    pub variables: Vec<DesignVariable>,
    /// The discrete ones (listed values, model choices): the coordinates after them
    /// (Kriging only).
    pub discrete: Vec<DiscreteVariable>,
    /// The study's base gearbox, which every design sets its values on.
    #[serde(skip)]
    pub base: GearboxParams,
    /// Linear costs minimised beside the metric (`objectives`): with any, the answer is a
    /// Pareto front (Kriging only).
    pub costs: Vec<LinearCost>,
    /// `[optimize.tolerances]`: the metric becomes a quantile and the resonance constraint
    /// a probability over the scattered designs (Kriging only).
    pub tolerances: Option<Tolerances>,
    /// `kriging` (default, global) or `quadratic` (local).
    pub surrogate: SurrogateKind,
    /// The Kriging loop's settings (used with `surrogate = "kriging"`).
    pub kriging: KrigingSettings,
    pub convexity: Convexity,
    pub transform: Transform,
    /// Cross-validation folds (default 5).
    pub folds: usize,
    pub resonance: ResonanceAvoidance,
    pub constraints: Vec<LinearConstraint>,
    /// Best candidates simulated per round (default 3).
    pub candidates: usize,
    /// Relative agreement of prediction and truth that ends the loop (default 0.05).
    pub tolerance: f64,
    /// Rounds of fit, search and refinement (default 4).
    pub max_rounds: usize,
    /// New variants sampled around the best candidate per round (default 40).
    pub refine_samples: usize,
    /// Each round's box is this fraction of the last one's width (default 0.5).
    pub shrink: f64,
}

impl OptimizeSpec {
    /// Scaled point to parameters, on top of `base`; discrete coordinates take their nearest
    /// level.
    pub fn params_at(&self, base: &GearboxParams, u: &[f64]) -> GearboxParams {
        let mut p = base.clone();
        for (v, x) in self.variables.iter().zip(u) {
            p.set(v.key, v.physical(*x));
        }
        let rest = u.get(self.variables.len()..).unwrap_or(&[]);
        for (v, x) in self.discrete.iter().zip(rest) {
            v.apply(v.level_of(*x), &mut p);
        }
        p
    }

    /// The design at scaled point `u`, on the study's base gearbox.
    pub fn design(&self, u: &[f64]) -> GearboxParams {
        self.params_at(&self.base, u)
    }

    /// The scaled point of design `params`: its variables inside their ranges, its discrete
    /// variables at one of their levels (`None` otherwise). The inverse of [`Self::design`]
    /// on the design keys.
    pub(crate) fn scaled_of(&self, params: &GearboxParams) -> Option<Vec<f64>> {
        let mut u = Vec::with_capacity(self.dimension());
        for v in &self.variables {
            let x = v.key.value_key().get(params)?;
            let s = v.scaled(x);
            (s.abs() <= 1.0 + 1e-12).then_some(())?;
            u.push(s.clamp(-1.0, 1.0));
        }
        for d in &self.discrete {
            let level = (0..d.levels.len()).find(|&i| {
                let mut q = params.clone();
                d.apply(i, &mut q);
                q == *params
            })?;
            u.push(d.coordinate(level));
        }
        Some(u)
    }

    /// What of the section only the Kriging loop does (discrete variables, objectives,
    /// tolerances), if any.
    pub(crate) fn needs_kriging(&self) -> Option<&'static str> {
        if !self.discrete.is_empty() {
            Some("discrete design variables (listed values or model choices)")
        } else if !self.costs.is_empty() {
            Some("several objectives")
        } else if self.tolerances.is_some() {
            Some("[optimize.tolerances]")
        } else {
            None
        }
    }

    /// Coordinates of a design point: continuous, then discrete.
    pub fn dimension(&self) -> usize {
        self.variables.len() + self.discrete.len()
    }

    /// `u` with every discrete coordinate on its nearest level.
    pub fn snap(&self, u: &mut [f64]) {
        let nc = self.variables.len();
        for (v, x) in self.discrete.iter().zip(&mut u[nc..]) {
            *x = v.snap(*x);
        }
    }

    /// The surrogate's inputs at `u`: the continuous coordinates, then each discrete
    /// variable's ([`DiscreteVariable::features`]).
    pub(crate) fn features(&self, u: &[f64]) -> Vec<f64> {
        let nc = self.variables.len();
        let mut out = u[..nc].to_vec();
        for (v, x) in self.discrete.iter().zip(&u[nc..]) {
            v.features(*x, &mut out);
        }
        out
    }

    /// The level labels of `u`'s discrete coordinates (`28/70`, `contact_length`).
    pub(crate) fn level_labels(&self, u: &[f64]) -> Vec<String> {
        let nc = self.variables.len();
        self.discrete
            .iter()
            .zip(u.get(nc..).unwrap_or(&[]))
            .map(|(v, x)| v.label(v.level_of(*x)))
            .collect()
    }

    /// The critical resonance margin of the design at `u` with natural frequencies
    /// `natural_hz`: from the base's excitations, or from the design's own when a discrete
    /// variable changes tooth counts (a design that fails validation has margin 0).
    pub fn margin_at(&self, u: &[f64], natural_hz: &[f64]) -> ResonanceMargin {
        if !self.discrete.iter().any(DiscreteVariable::moves_teeth) {
            return self.resonance.margin_of(natural_hz);
        }
        match self.design(u).validate() {
            Ok(g) => {
                let own = excitations(&g, &self.resonance.orders);
                self.resonance.margin_with(natural_hz, &own)
            }
            Err(_) => ResonanceMargin {
                margin: 0.0,
                ..ResonanceMargin::none()
            },
        }
    }

    /// The scaled point of `params`' design values.
    pub fn scaled(&self, params: &GearboxParams) -> Vec<f64> {
        self.variables
            .iter()
            .map(|v| {
                let value = v
                    .key
                    .value_key()
                    .get(params)
                    .expect("value keys have values");
                v.scaled(value)
            })
            .collect()
    }

    /// The linear constraints as rows a . u <= b in scaled coordinates.
    pub(crate) fn scaled_constraints(&self) -> Vec<(Vec<f64>, f64)> {
        let mut rows = Vec::new();
        for c in &self.constraints {
            // sum a_k (mid_k + half_k u_k) = sum a_k mid_k + sum a_k half_k u_k.
            let mut row = vec![0.0; self.variables.len()];
            let mut offset = 0.0;
            for (key, a) in &c.terms {
                let j = self
                    .variables
                    .iter()
                    .position(|v| v.key == *key)
                    .expect("validated: constraint keys are design variables");
                let v = &self.variables[j];
                row[j] += a * 0.5 * (v.max - v.min);
                offset += a * 0.5 * (v.max + v.min);
            }
            if let Some(hi) = c.upper {
                rows.push((row.clone(), hi - offset));
            }
            if let Some(lo) = c.lower {
                rows.push((row.iter().map(|x| -x).collect(), offset - lo));
            }
        }
        rows
    }
}
