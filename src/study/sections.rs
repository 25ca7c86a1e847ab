//! Validation of the `[analysis]` and `[optimize]` sections.

use crate::util::shown::Shown;
use toml::Spanned;

use super::error::StudyError;
use super::optimize_design::{costs, discrete_variables, tolerances};
use super::raw::{RawAnalysis, RawConstraint, RawOptimize};
use super::source::Source;
use super::{AnalysisSettings, Axis, AxisDomain, Stability, SteadyState};
use crate::campbell::{excitations, SpeedRange, MAX_ORDERS};
use crate::model::{GearboxParams, ParamKey, Requirement};
use crate::optimize::{
    critical_modes, Convexity, DesignVariable, KrigingSettings, LinearConstraint, Metric,
    OptimizeSpec, ResonanceAvoidance, ResonanceCriterion, SurrogateKind, Transform,
};
use crate::row::amplitude_names;
use crate::util::named::{Named, UnknownName};

/// Fewest and most samples per period of the periodic orbit.
const SAMPLES_PER_PERIOD: [u64; 2] = [16, 1 << 16];

/// Defaults of the closed loop: candidates per round, rounds, refinement samples, folds.
const DEFAULT_CANDIDATES: u64 = 3;
const DEFAULT_MAX_ROUNDS: u64 = 4;
const DEFAULT_REFINE_SAMPLES: u64 = 40;
const DEFAULT_FOLDS: u64 = 5;
/// Most candidates, rounds, refinement samples or folds: each is a true run or a fit.
const MAX_COUNT: u64 = 100_000;
/// Default relative resonance margin, agreement tolerance and box shrink per round.
const DEFAULT_MARGIN: f64 = 0.05;
const DEFAULT_TOLERANCE: f64 = 0.05;
const DEFAULT_SHRINK: f64 = 0.5;

fn speed_range(src: &Source, r: &Spanned<[f64; 2]>, key: &str) -> Result<SpeedRange, StudyError> {
    let [lo, hi] = *r.get_ref();
    SpeedRange::new(lo, hi).map_err(|e| src.err(Some(r.span()), key, e.to_string()))
}

/// A named value of `T` at `key`, or `default` when absent.
fn named<T: Named>(
    src: &Source,
    raw: Option<&Spanned<String>>,
    key: &str,
    default: T,
) -> Result<T, StudyError> {
    raw.map_or(Ok(default), |s| {
        T::parse_name(s.get_ref()).map_err(|e| src.err(Some(s.span()), key, e.to_string()))
    })
}

/// `[analysis]`; `harmonics` (`simulation.harmonics`) are the mesh harmonics among the
/// margin's excitations.
pub(super) fn analysis(
    src: &Source,
    raw: Option<&Spanned<RawAnalysis>>,
    harmonics: u32,
) -> Result<AnalysisSettings, StudyError> {
    let mut a = AnalysisSettings::default();
    a.orders.mesh_harmonics = harmonics;
    let Some(raw) = raw else { return Ok(a) };
    let r = raw.get_ref();
    a.steady_state = named(
        src,
        r.steady_state.as_ref(),
        "analysis.steady_state",
        SteadyState::Integrate,
    )?;
    a.stability = named(
        src,
        r.stability.as_ref(),
        "analysis.stability",
        Stability::Floquet,
    )?;
    if let Some(range) = &r.speed_range_rpm {
        a.speed_range = Some(speed_range(src, range, "analysis.speed_range_rpm")?);
    }
    if let Some(n) = r.samples_per_period {
        let [lo, hi] = SAMPLES_PER_PERIOD;
        if !(lo..=hi).contains(&n) {
            return Err(src.err(
                Some(raw.span()),
                "analysis.samples_per_period",
                format!("{n} is outside [{lo}, {hi}]"),
            ));
        }
        a.samples_per_period = n as usize;
    }
    if let Some(n) = &r.response_points {
        let [lo, hi] = crate::nonlinear::RESPONSE_POINTS.map(|b| b as u64);
        let span = Some(n.span());
        let key = "analysis.response_points";
        if *n.get_ref() != 0 && !(lo..=hi).contains(n.get_ref()) {
            return Err(src.err(
                span,
                key,
                format!(
                    "{} is outside [{lo}, {hi}] (0, the default, runs no speed response)",
                    n.get_ref()
                ),
            ));
        }
        match a.speed_range {
            None => {
                let why = "a speed response needs analysis.speed_range_rpm = [min, max]";
                return Err(src.err(span, key, why.to_string()));
            }
            Some(r) if r.max_rpm <= r.min_rpm => {
                let why = format!(
                    "a speed response needs a range of speeds, not the single speed {} rpm: give analysis.speed_range_rpm = [min, max] with min < max",
                    r.min_rpm
                );
                return Err(src.err(span, key, why));
            }
            Some(_) => {}
        }
        a.response_points = *n.get_ref() as usize;
    }
    if let Some(n) = &r.response_search_points {
        let key = "analysis.response_search_points";
        let most = crate::nonlinear::MAX_SEARCH_POINTS as u64;
        if *n.get_ref() > most {
            let why = format!(
                "{} is above {most} (each search takes about a second)",
                n.get_ref()
            );
            return Err(src.err(Some(n.span()), key, why));
        }
        if a.response_points == 0 {
            let why = "searches the speed response: set analysis.response_points too";
            return Err(src.err(Some(n.span()), key, why.to_string()));
        }
        a.response_search_points = *n.get_ref() as usize;
    }
    if let Some(e) = &r.critical_energy {
        a.critical_energy = crate::campbell::check_critical_energy(*e.get_ref())
            .map_err(|why| src.err(Some(e.span()), "analysis.critical_energy", why.to_string()))?;
    }
    let count = |raw: Option<&Spanned<u32>>, key: &str| -> Result<u32, StudyError> {
        let Some(n) = raw else { return Ok(0) };
        if *n.get_ref() > MAX_ORDERS {
            let why = format!("{} is above {MAX_ORDERS}", n.get_ref());
            return Err(src.err(Some(n.span()), key, why));
        }
        Ok(*n.get_ref())
    };
    a.orders.shaft_orders = count(r.shaft_orders.as_ref(), "analysis.shaft_orders")?;
    a.orders.sidebands = count(r.sidebands.as_ref(), "analysis.sidebands")?;
    a.orders.tooth_repeat = r.tooth_repeat.unwrap_or(false);
    Ok(a)
}

/// `[optimize]` against the study's axes and base gearbox.
pub(super) fn optimize(
    src: &Source,
    raw: Option<&Spanned<RawOptimize>>,
    axes: &[Axis],
    base: &GearboxParams,
    harmonics: u32,
    analysis: &AnalysisSettings,
    seed: u64,
) -> Result<Option<OptimizeSpec>, StudyError> {
    let Some(raw) = raw else { return Ok(None) };
    let r = raw.get_ref();
    let at = Located {
        src,
        span: raw.span(),
    };
    let metric = metric(&at, r.metric.as_ref(), harmonics)?;
    if metric == Metric::DynamicFactorPeak && analysis.response_points == 0 {
        return Err(at.err(
            "metric",
            "dynamic_factor_peak is the worst dynamic factor over the speed range: set analysis.response_points (and analysis.speed_range_rpm)".to_string(),
        ));
    }
    if metric == Metric::DynamicFactorWorst && analysis.steady_state != SteadyState::Periodic {
        return Err(at.err(
            "metric",
            "dynamic_factor_worst is the worst over the steady states the attractor search finds, which runs only with analysis.steady_state = \"periodic\": set it, or minimise dynamic_factor_max".to_string(),
        ));
    }
    let variables = design_variables(&at, r.variables.as_deref(), axes)?;
    let discrete = discrete_variables(axes);
    let resonance = resonance(&at, r, base, harmonics, analysis)?;
    let is_variable = |k: ParamKey| {
        variables.iter().any(|v| v.key.overlaps(k))
            || discrete
                .iter()
                .any(|d| d.keys.iter().any(|x| x.overlaps(k)))
    };
    let costs = costs(src, r, &metric, &is_variable)?;
    let model_axes = super::axes::model_axes(axes);
    let unused = |k: ParamKey| crate::model::unused_by_all(k, base.models, &model_axes);
    // A spread is relative to the value: a key held at 0 has none to scatter.
    let fixed_at_zero =
        |k: ParamKey| !is_variable(k) && k.targets().iter().all(|t| t.get(base) == Some(0.0));
    let tolerances = tolerances(src, r.tolerances.as_ref(), seed, &unused, &fixed_at_zero)?;
    let constraints = r
        .constraint
        .iter()
        .enumerate()
        .map(|(i, c)| constraint(src, i, c, &variables))
        .collect::<Result<_, _>>()?;
    let tolerance = r.tolerance.unwrap_or(DEFAULT_TOLERANCE);
    if !(tolerance > 0.0 && tolerance.is_finite()) {
        return Err(at.err(
            "tolerance",
            format!("{} must be a positive relative error", Shown(tolerance)),
        ));
    }
    let shrink = r.shrink.unwrap_or(DEFAULT_SHRINK);
    if !(shrink > 0.0 && shrink < 1.0) {
        return Err(at.err("shrink", format!("{shrink} must be in (0, 1)")));
    }
    let folds = at.count("folds", r.folds, DEFAULT_FOLDS)?;
    if folds < 2 {
        return Err(at.err("folds", "cross-validation needs at least 2 folds".into()));
    }
    let defaults = KrigingSettings::default();
    let ei_tolerance = r.ei_tolerance.unwrap_or(defaults.ei_tolerance);
    if !(0.0..1.0).contains(&ei_tolerance) {
        return Err(at.err(
            "ei_tolerance",
            format!("{ei_tolerance} must be in [0, 1): a fraction of the metric's spread"),
        ));
    }
    let kriging = KrigingSettings {
        batch: at.count("batch", r.batch, defaults.batch as u64)?,
        max_evaluations: at.count(
            "max_evaluations",
            r.max_evaluations,
            defaults.max_evaluations as u64,
        )?,
        ei_tolerance,
    };
    let mut spec = OptimizeSpec {
        metric,
        variables,
        discrete,
        base: base.clone(),
        costs,
        tolerances,
        surrogate: named(
            src,
            r.surrogate.as_ref(),
            "optimize.surrogate",
            SurrogateKind::Kriging,
        )?,
        kriging,
        convexity: named(
            src,
            r.convexity.as_ref(),
            "optimize.convexity",
            Convexity::DiagonalDominance,
        )?,
        transform: named(
            src,
            r.transform.as_ref(),
            "optimize.transform",
            Transform::Log,
        )?,
        folds,
        resonance,
        constraints,
        candidates: at.count("candidates", r.candidates, DEFAULT_CANDIDATES)?,
        tolerance,
        max_rounds: at.count("max_rounds", r.max_rounds, DEFAULT_MAX_ROUNDS)?,
        refine_samples: at.count("refine_samples", r.refine_samples, DEFAULT_REFINE_SAMPLES)?,
        shrink,
    };
    if let (SurrogateKind::Quadratic, Some(what)) = (spec.surrogate, spec.needs_kriging()) {
        return Err(at.err(
            "surrogate",
            format!("{what} need surrogate = \"kriging\" (the quadratic path is continuous, single-objective and nominal)"),
        ));
    }
    spec.resonance.critical_modes = critical_modes(
        spec.dimension(),
        &|u: &[f64]| spec.design(u),
        analysis.critical_energy,
    )
    .map_err(|why| at.err("variables", why.to_string()))?;
    Ok(Some(spec))
}

/// The `[optimize]` table's location, for its errors.
struct Located<'a> {
    src: &'a Source<'a>,
    span: std::ops::Range<usize>,
}

impl Located<'_> {
    fn err(&self, key: &str, message: String) -> StudyError {
        self.src
            .err(Some(self.span.clone()), format!("optimize.{key}"), message)
    }

    /// A count in 1..=MAX_COUNT, or `default`.
    fn count(&self, key: &str, v: Option<u64>, default: u64) -> Result<usize, StudyError> {
        match v {
            None => Ok(default as usize),
            Some(n) if (1..=MAX_COUNT).contains(&n) => Ok(n as usize),
            Some(_) => Err(self.err(key, format!("must be between 1 and {MAX_COUNT}"))),
        }
    }
}

/// The minimised column: a dynamic factor (at the operating point or the worst over the
/// speed range), the signal RMS or an `amp_` column.
fn metric(
    at: &Located,
    raw: Option<&Spanned<String>>,
    harmonics: u32,
) -> Result<Metric, StudyError> {
    let names = amplitude_names(harmonics);
    let Some(text) = raw.map(|m| m.get_ref().as_str()) else {
        return Ok(Metric::DynamicFactorMax);
    };
    let fixed = [
        ("dynamic_factor_max", Metric::DynamicFactorMax),
        ("dynamic_factor_1", Metric::DynamicFactor(1)),
        ("dynamic_factor_2", Metric::DynamicFactor(2)),
        ("dynamic_factor_peak", Metric::DynamicFactorPeak),
        ("dynamic_factor_worst", Metric::DynamicFactorWorst),
        ("signal_rms", Metric::SignalRms),
    ];
    if let Some((_, m)) = fixed.iter().find(|(n, _)| *n == text) {
        return Ok(m.clone());
    }
    let amplitude = text
        .strip_prefix("amp_")
        .and_then(|n| names.iter().position(|x| x == n));
    if let Some(i) = amplitude {
        return Ok(Metric::Amplitude(i, names[i].clone()));
    }
    let mut valid: Vec<String> = fixed.iter().map(|(n, _)| n.to_string()).collect();
    valid.extend(names.iter().map(|n| format!("amp_{n}")));
    Err(at.err(
        "metric",
        UnknownName::new("metric", text, &valid).to_string(),
    ))
}

/// The design variables: single-key sampled range axes, every axis one of them.
fn design_variables(
    at: &Located,
    raw: Option<&[Spanned<String>]>,
    axes: &[Axis],
) -> Result<Vec<DesignVariable>, StudyError> {
    let ranges: Vec<DesignVariable> = axes
        .iter()
        .filter_map(|a| match (&a.domain, a.keys.as_slice()) {
            (
                AxisDomain::Range {
                    from,
                    to,
                    count: None,
                    ..
                },
                [k],
            ) => Some(DesignVariable {
                key: *k,
                min: from.min(*to),
                max: from.max(*to),
            }),
            _ => None,
        })
        .collect();
    let chosen: Vec<DesignVariable> = match raw {
        None => ranges.clone(),
        Some(vs) => vs
            .iter()
            .map(|v| {
                let key = ParamKey::parse(v.get_ref())
                    .map_err(|e| at.src.err(Some(v.span()), "optimize.variables", e.to_string()))?;
                ranges.iter().find(|r| r.key == key).copied().ok_or_else(|| {
                    at.src.err(Some(v.span()), "optimize.variables", format!("{key} is not a sampled range axis of this study; design variables are single-key `from`/`to` axes sampled with lhs, sobol or random"))
                })
            })
            .collect::<Result<_, _>>()?,
    };
    let discrete = |a: &Axis| matches!(a.domain, AxisDomain::Points(_) | AxisDomain::Models(_));
    if chosen.is_empty() && !axes.iter().any(discrete) {
        return Err(at.err("variables", "the study has no sampled range axis to optimize over; add `[[axis]]` entries with `from` and `to` and sample them with lhs, sobol or random".into()));
    }
    let is_variable = |k: &ParamKey| chosen.iter().any(|v| v.key == *k);
    if let Some(a) = axes
        .iter()
        .find(|a| !discrete(a) && (a.keys.is_empty() || !a.keys.iter().all(is_variable)))
    {
        return Err(at.err("variables", format!("axis {} is not a design variable; optimize needs every axis to be one (fix the others in [base.set])", a.name())));
    }
    if chosen.iter().any(|v| v.key == ParamKey::SpeedRpm) {
        return Err(at.err("variables", "the speed cannot be a design variable: the design must hold over the speed range (analysis.speed_range_rpm); put the speed's scatter in [optimize.tolerances]".into()));
    }
    if let Some(v) = chosen
        .iter()
        .find(|v| v.key.requirement() == Requirement::TeethCount)
    {
        return Err(at.err("variables", format!("{} is a whole number: list its values (with the mating gear's, to hold the ratio) as a coupled axis, `keys = [...]` and `values = [[...], ...]`, which optimizes them as a discrete variable", v.key)));
    }
    Ok(chosen)
}

/// Resonance avoidance: the speed range, the margin and the harmonics avoided.
fn resonance(
    at: &Located,
    r: &RawOptimize,
    base: &GearboxParams,
    harmonics: u32,
    analysis: &AnalysisSettings,
) -> Result<ResonanceAvoidance, StudyError> {
    let range = match (&r.speed_range_rpm, analysis.speed_range) {
        (Some(s), _) => speed_range(at.src, s, "optimize.speed_range_rpm")?,
        (None, Some(s)) => s,
        (None, None) => {
            SpeedRange::at(base.speed_rpm).map_err(|e| at.err("speed_range_rpm", e.to_string()))?
        }
    };
    let criterion = named(
        at.src,
        r.criterion.as_ref(),
        "optimize.criterion",
        ResonanceCriterion::ResonanceMargin,
    )?;
    let api684 = criterion == ResonanceCriterion::Api684;
    if api684 && r.resonance_margin.is_some() {
        return Err(at.err(
            "resonance_margin",
            "criterion = \"api684\" fixes the separation at 10 %: remove resonance_margin, or choose criterion = \"resonance_margin\"".to_string(),
        ));
    }
    let margin = if api684 {
        crate::campbell::api684::REQUIRED_SEPARATION
    } else {
        r.resonance_margin.unwrap_or(DEFAULT_MARGIN)
    };
    if !(0.0..1.0).contains(&margin) {
        return Err(at.err(
            "resonance_margin",
            format!("{} must be in [0, 1): a relative distance", Shown(margin)),
        ));
    }
    let gearbox = base.validate().map_err(|e| at.err("base", e.to_string()))?;
    let mut orders = analysis.orders;
    orders.mesh_harmonics = match r.harmonics {
        Some(h) if (1..=MAX_ORDERS).contains(&h) => h,
        Some(h) => return Err(at.err("harmonics", format!("{h}: give 1 to {MAX_ORDERS}"))),
        None => harmonics,
    };
    if api684 {
        orders = crate::campbell::api684::orders(orders.mesh_harmonics);
    }
    Ok(ResonanceAvoidance {
        criterion,
        range,
        excitations: excitations(&gearbox, &orders),
        orders,
        margin,
        critical_energy: analysis.critical_energy,
        // Set once the whole section is known ([`critical_modes`]).
        critical_modes: Vec::new(),
    })
}

/// One `[[optimize.constraint]]`: a linear budget over design variables.
fn constraint(
    src: &Source,
    i: usize,
    c: &Spanned<RawConstraint>,
    variables: &[DesignVariable],
) -> Result<LinearConstraint, StudyError> {
    let cr = c.get_ref();
    let at = format!("optimize.constraint[{i}]");
    let err = |key: String, message: String| src.err(Some(c.span()), key, message);
    let mut terms = Vec::new();
    for (k, a) in &cr.terms {
        let key = ParamKey::parse(k).map_err(|e| err(format!("{at}.terms"), e.to_string()))?;
        if !variables.iter().any(|v| v.key == key) {
            return Err(err(
                format!("{at}.terms"),
                format!("{key} is not a design variable; constraints are on design variables"),
            ));
        }
        if !a.is_finite() {
            return Err(err(
                format!("{at}.terms"),
                format!("coefficient of {key} is not finite"),
            ));
        }
        terms.push((key, *a));
    }
    if terms.is_empty() || (cr.min.is_none() && cr.max.is_none()) {
        return Err(err(
            at,
            "a constraint needs `terms` and `min` or `max`".into(),
        ));
    }
    Ok(LinearConstraint {
        name: cr
            .name
            .clone()
            .unwrap_or_else(|| format!("constraint[{i}]")),
        terms,
        lower: cr.min,
        upper: cr.max,
    })
}
