//! Validation of the parts of `[optimize]` beyond continuous variables: discrete design
//! variables from the study's listed-value and model axes, the objectives and their
//! `[[optimize.cost]]` tables, and `[optimize.tolerances]`.

use toml::Spanned;

use super::error::StudyError;
use super::raw::{RawCost, RawOptimize, RawTolerances};
use super::source::Source;
use super::{Axis, AxisDomain};
use crate::model::{ParamKey, Requirement};
use crate::optimize::{
    DiscreteKind, DiscreteVariable, Level, LinearCost, Metric, Spread, Tolerance, Tolerances,
};

/// Defaults of `[optimize.tolerances]`.
const DEFAULT_SCENARIOS: u64 = 32;
const DEFAULT_QUANTILE: f64 = 0.95;
const DEFAULT_CONFIDENCE: f64 = 0.95;
/// Fewest and most scenarios per design.
const SCENARIOS: [u64; 2] = [4, 4096];

/// The discrete design variables: every listed-values axis (ordinal, levels in the order
/// listed; a coupled axis holds a stage ratio) and every model axis (categorical).
pub(super) fn discrete_variables(axes: &[Axis]) -> Vec<DiscreteVariable> {
    axes.iter()
        .filter_map(|a| match &a.domain {
            AxisDomain::Points(points) => Some(DiscreteVariable {
                name: a.name(),
                keys: a.keys.clone(),
                kind: DiscreteKind::Ordinal,
                levels: points.iter().cloned().map(Level::Values).collect(),
            }),
            AxisDomain::Models(choices) => Some(DiscreteVariable {
                name: a.name(),
                keys: Vec::new(),
                kind: DiscreteKind::Categorical,
                levels: choices.iter().copied().map(Level::Model).collect(),
            }),
            _ => None,
        })
        .collect()
}

/// The linear costs the objectives name, after the metric (at most one: the front is of
/// the metric against one cost).
pub(super) fn costs(
    src: &Source,
    r: &RawOptimize,
    metric: &Metric,
    is_variable: &dyn Fn(ParamKey) -> bool,
) -> Result<Vec<LinearCost>, StudyError> {
    let declared: Vec<LinearCost> = r
        .cost
        .iter()
        .enumerate()
        .map(|(i, c)| cost(src, i, c, is_variable))
        .collect::<Result<_, _>>()?;
    check_cost_names(src, r, &declared, metric)?;
    let Some(objectives) = &r.objectives else {
        return Ok(Vec::new());
    };
    let err = |m: String| src.err(Some(objectives.span()), "optimize.objectives", m);
    let names = objectives.get_ref();
    if names.len() != 2 {
        return Err(err(format!(
            "give two objectives, the metric and one [[optimize.cost]] (got {}): the front is of the metric against one cost",
            names.len()
        )));
    }
    if names[0] != metric.column() {
        return Err(err(format!(
            "the first objective is the metric, {}; set `metric = \"{}\"` to minimise that instead",
            metric.column(),
            names[0]
        )));
    }
    let found = declared.iter().find(|c| c.name == names[1]).cloned();
    let known: Vec<&str> = declared.iter().map(|c| c.name.as_str()).collect();
    let cost = found.ok_or_else(|| {
        err(format!(
            "'{}' is not an [[optimize.cost]] of this study (declared: {}); add one with `name` and `terms`",
            names[1],
            if known.is_empty() { "none".into() } else { known.join(", ") }
        ))
    })?;
    Ok(vec![cost])
}

/// Column names a front table already has beside a cost's.
const FRONT_COLUMNS: [&str; 1] = ["knee"];
/// Largest coefficient magnitude of a cost term: a larger one overflows the cost of a design
/// to infinity for ordinary key values.
const MAX_COEFFICIENT: f64 = 1e100;

/// Every cost named, once, and by no name a front table's other columns have (the metric,
/// a key, `knee`): each becomes a column of front.parquet.
fn check_cost_names(
    src: &Source,
    r: &RawOptimize,
    declared: &[LinearCost],
    metric: &Metric,
) -> Result<(), StudyError> {
    for (i, (c, raw)) in declared.iter().zip(&r.cost).enumerate() {
        let err = |m: String| src.err(Some(raw.span()), format!("optimize.cost[{i}].name"), m);
        let name = c.name.trim();
        if name.is_empty() {
            return Err(err("a cost needs a name (it is the front's column)".into()));
        }
        if declared[..i].iter().any(|d| d.name == c.name) {
            return Err(err(format!(
                "a second cost named '{name}'; give each cost its own name"
            )));
        }
        if name == metric.column() || FRONT_COLUMNS.contains(&name) || ParamKey::parse(name).is_ok()
        {
            return Err(err(format!(
                "'{name}' is the name of the metric, a key or another column of front.parquet; name the cost after what it measures (for example \"shaft_cost\")"
            )));
        }
    }
    Ok(())
}

fn cost(
    src: &Source,
    i: usize,
    c: &Spanned<RawCost>,
    is_variable: &dyn Fn(ParamKey) -> bool,
) -> Result<LinearCost, StudyError> {
    let at = format!("optimize.cost[{i}].terms");
    let err = |m: String| src.err(Some(c.span()), at.clone(), m);
    let mut terms = Vec::new();
    for (k, a) in &c.get_ref().terms {
        let key = ParamKey::parse(k).map_err(|e| err(e.to_string()))?;
        if !is_variable(key) {
            return Err(err(format!(
                "{key} is not set by a design variable; a cost is of the design's values"
            )));
        }
        if !a.is_finite() || a.abs() > MAX_COEFFICIENT {
            return Err(err(format!(
                "coefficient of {key} is {a:.3e}; give a finite one of magnitude at most {MAX_COEFFICIENT:e} (rescale the cost's unit)"
            )));
        }
        terms.push((key, *a));
    }
    if terms.is_empty() {
        return Err(err("a cost needs at least one term".into()));
    }
    Ok(LinearCost {
        name: c.get_ref().name.clone(),
        terms,
    })
}

/// `[optimize.tolerances]`, drawn with the study's seed.
pub(super) fn tolerances(
    src: &Source,
    raw: Option<&Spanned<RawTolerances>>,
    seed: u64,
    unused: &dyn Fn(ParamKey) -> Option<String>,
    fixed_at_zero: &dyn Fn(ParamKey) -> bool,
) -> Result<Option<Tolerances>, StudyError> {
    let Some(raw) = raw else { return Ok(None) };
    let r = raw.get_ref();
    let err =
        |key: &str, m: String| src.err(Some(raw.span()), format!("optimize.tolerances.{key}"), m);
    let mut entries: Vec<Tolerance> = Vec::new();
    for (name, s) in &r.spread {
        let key = ParamKey::parse(name).map_err(|e| err("spread", e.to_string()))?;
        if key.requirement() == Requirement::TeethCount {
            return Err(err(
                "spread",
                format!("{key} is a whole number; tooth counts have no tolerance"),
            ));
        }
        if let Some(why) = unused(key) {
            return Err(err(
                "spread",
                format!("{key} has no effect in this study ({why}); scattering it would change nothing: remove it or choose the model that uses it"),
            ));
        }
        if fixed_at_zero(key) {
            return Err(err(
                "spread",
                format!("{key} is 0 in this study's base and no design variable moves it; a spread relative to the value scatters nothing: remove it, or give the key a value in [base.set]"),
            ));
        }
        let spread = match (s.normal, s.uniform) {
            (Some(sigma), None) if sigma > 0.0 && sigma < 0.5 => Spread::Normal { sigma },
            (None, Some(h)) if h > 0.0 && h < 1.0 => Spread::Uniform { half_width: h },
            _ => {
                return Err(err(
                    "spread",
                    format!("{key}: give one of `normal = sigma` (0 < sigma < 0.5) or `uniform = half_width` (0 < h < 1), relative to the value"),
                ))
            }
        };
        if let Some(other) = entries.iter().find(|t| t.key.overlaps(key)) {
            return Err(err(
                "spread",
                format!(
                    "{key} overlaps {} (an alias scatters every mesh it sets): give the meshes their own spreads or the alias alone",
                    other.key
                ),
            ));
        }
        entries.push(Tolerance { key, spread });
    }
    if entries.is_empty() {
        return Err(err(
            "spread",
            "no key has a tolerance; add e.g. `spread.\"shaft1.stiffness\" = { normal = 0.1 }`"
                .into(),
        ));
    }
    let samples = r.samples.unwrap_or(DEFAULT_SCENARIOS);
    if !(SCENARIOS[0]..=SCENARIOS[1]).contains(&samples) {
        return Err(err(
            "samples",
            format!("{samples}: give {} to {}", SCENARIOS[0], SCENARIOS[1]),
        ));
    }
    let fraction = |key: &str, v: Option<f64>, default: Option<f64>| match v.or(default) {
        Some(x) if x > 0.0 && x < 1.0 => Ok(Some(x)),
        None => Ok(None),
        Some(x) => Err(err(key, format!("{x} must be in (0, 1)"))),
    };
    Ok(Some(Tolerances {
        entries,
        samples: samples as usize,
        quantile: fraction("quantile", r.quantile, Some(DEFAULT_QUANTILE))?.expect("default"),
        max_probability: fraction("max_probability", r.max_probability, None)?,
        confidence: fraction("confidence", r.confidence, Some(DEFAULT_CONFIDENCE))?
            .expect("default"),
        seed,
    }))
}
