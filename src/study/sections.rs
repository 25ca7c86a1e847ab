//! Validation of the `[analysis]` and `[optimize]` sections.

use toml::Spanned;

use super::raw::{RawAnalysis, RawOptimize};
use super::validate::{Source, StudyError};
use super::{AnalysisSettings, Axis, AxisDomain, Stability, SteadyState};
use crate::campbell::{mesh_hz_per_rpm, SpeedRange};
use crate::model::{nearest, GearboxParams, ParamKey};
use crate::optimize::{
    Convexity, DesignVariable, LinearConstraint, Metric, OptimizeSpec, ResonanceAvoidance,
    Transform,
};
use crate::sweep::amplitude_names;

/// Fewest and most samples per period of the periodic orbit.
const SAMPLES_PER_PERIOD: [u64; 2] = [16, 1 << 16];

fn speed_range(src: &Source, r: &Spanned<[f64; 2]>, key: &str) -> Result<SpeedRange, StudyError> {
    let [lo, hi] = *r.get_ref();
    SpeedRange::new(lo, hi).map_err(|e| src.err(Some(r.span()), key, e.to_string()))
}

pub(super) fn analysis(
    src: &Source,
    raw: Option<&Spanned<RawAnalysis>>,
) -> Result<AnalysisSettings, StudyError> {
    let mut a = AnalysisSettings::default();
    let Some(raw) = raw else { return Ok(a) };
    let r = raw.get_ref();
    if let Some(s) = &r.steady_state {
        a.steady_state = match s.get_ref().as_str() {
            "integrate" => SteadyState::Integrate,
            "periodic" => SteadyState::Periodic,
            other => {
                return Err(src.err(
                    Some(s.span()),
                    "analysis.steady_state",
                    format!("unknown method '{other}'; valid: integrate, periodic"),
                ))
            }
        };
    }
    if let Some(s) = &r.stability {
        a.stability = match s.get_ref().as_str() {
            "floquet" => Stability::Floquet,
            "none" => Stability::None,
            other => {
                return Err(src.err(
                    Some(s.span()),
                    "analysis.stability",
                    format!("unknown policy '{other}'; valid: floquet, none"),
                ))
            }
        };
    }
    if let Some(range) = &r.speed_range_rpm {
        a.speed_range = Some(speed_range(src, range, "analysis.speed_range_rpm")?);
    }
    if let Some(n) = r.samples_per_period {
        if !(SAMPLES_PER_PERIOD[0]..=SAMPLES_PER_PERIOD[1]).contains(&n) {
            return Err(src.err(
                Some(raw.span()),
                "analysis.samples_per_period",
                format!(
                    "{n} is outside [{}, {}]",
                    SAMPLES_PER_PERIOD[0], SAMPLES_PER_PERIOD[1]
                ),
            ));
        }
        a.samples_per_period = n as usize;
    }
    Ok(a)
}

pub(super) fn optimize(
    src: &Source,
    raw: Option<&Spanned<RawOptimize>>,
    axes: &[Axis],
    base: &GearboxParams,
    harmonics: u32,
    analysis: &AnalysisSettings,
) -> Result<Option<OptimizeSpec>, StudyError> {
    let Some(raw) = raw else { return Ok(None) };
    let span = Some(raw.span());
    let r = raw.get_ref();
    let err =
        |key: &str, message: String| src.err(span.clone(), format!("optimize.{key}"), message);

    let names = amplitude_names(harmonics);
    let metric = match r.metric.as_ref().map(|m| m.get_ref().as_str()) {
        None | Some("dynamic_factor_max") => Metric::DynamicFactorMax,
        Some("dynamic_factor_1") => Metric::DynamicFactor(1),
        Some("dynamic_factor_2") => Metric::DynamicFactor(2),
        Some("signal_rms") => Metric::SignalRms,
        Some(other) => match other
            .strip_prefix("amp_")
            .and_then(|n| names.iter().position(|x| x == n))
        {
            Some(i) => Metric::Amplitude(i, names[i].clone()),
            None => {
                let mut valid: Vec<String> = [
                    "dynamic_factor_max",
                    "dynamic_factor_1",
                    "dynamic_factor_2",
                    "signal_rms",
                ]
                .map(String::from)
                .to_vec();
                valid.extend(names.iter().map(|n| format!("amp_{n}")));
                let hint = nearest(other, &valid)
                    .map_or(String::new(), |s| format!(" (did you mean '{s}'?)"));
                return Err(err(
                    "metric",
                    format!(
                        "unknown metric '{other}'{hint}; valid: {}",
                        valid.join(", ")
                    ),
                ));
            }
        },
    };

    // Design variables: continuous range axes of one key.
    let ranges: Vec<(ParamKey, f64, f64)> = axes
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
            ) => Some((*k, from.min(*to), from.max(*to))),
            _ => None,
        })
        .collect();
    let chosen: Vec<ParamKey> = match &r.variables {
        None => ranges.iter().map(|r| r.0).collect(),
        Some(vs) => {
            let mut out = Vec::new();
            for v in vs {
                let key = ParamKey::parse(v.get_ref())
                    .map_err(|e| src.err(Some(v.span()), "optimize.variables", e.to_string()))?;
                if !ranges.iter().any(|r| r.0 == key) {
                    return Err(src.err(Some(v.span()), "optimize.variables", format!("{key} is not a sampled range axis of this study; design variables are single-key `from`/`to` axes sampled with lhs, sobol or random")));
                }
                out.push(key);
            }
            out
        }
    };
    if chosen.is_empty() {
        return Err(err("variables", "the study has no sampled range axis to optimise over; add `[[axis]]` entries with `from` and `to` and sample them with lhs, sobol or random".into()));
    }
    if let Some(a) = axes
        .iter()
        .find(|a| !a.keys.iter().all(|k| chosen.contains(k)) || a.keys.is_empty())
    {
        return Err(err("variables", format!("axis {} is not a design variable; optimize needs every axis to be one (fix the others in [base.set])", a.name())));
    }
    if chosen.iter().any(|k| {
        matches!(k, ParamKey::SpeedRpm) || k.requirement() == crate::model::Requirement::TeethCount
    }) {
        return Err(err("variables", "speed and tooth counts cannot be design variables: they move the mesh harmonics the resonance constraint is built on".into()));
    }
    let variables: Vec<DesignVariable> = chosen
        .iter()
        .map(|k| {
            let (_, min, max) = *ranges.iter().find(|r| r.0 == *k).expect("checked");
            DesignVariable { key: *k, min, max }
        })
        .collect();

    let convexity = match r
        .convexity
        .as_ref()
        .map(|c| (c.get_ref().as_str(), c.span()))
    {
        None | Some(("diagonal_dominance", _)) => Convexity::DiagonalDominance,
        Some(("free", _)) => Convexity::Free,
        Some((other, s)) => {
            return Err(src.err(
                Some(s),
                "optimize.convexity",
                format!("unknown convexity '{other}'; valid: diagonal_dominance, free"),
            ))
        }
    };
    let transform = match r
        .transform
        .as_ref()
        .map(|c| (c.get_ref().as_str(), c.span()))
    {
        None | Some(("log", _)) => Transform::Log,
        Some(("none", _)) => Transform::None,
        Some((other, s)) => {
            return Err(src.err(
                Some(s),
                "optimize.transform",
                format!("unknown transform '{other}'; valid: log, none"),
            ))
        }
    };
    let range = match (&r.speed_range_rpm, analysis.speed_range) {
        (Some(s), _) => speed_range(src, s, "optimize.speed_range_rpm")?,
        (None, Some(s)) => s,
        (None, None) => {
            SpeedRange::at(base.speed_rpm).map_err(|e| err("speed_range_rpm", e.to_string()))?
        }
    };
    let margin = r.resonance_margin.unwrap_or(0.05);
    if !(0.0..1.0).contains(&margin) {
        return Err(err(
            "resonance_margin",
            format!("{margin} must be in [0, 1): a relative distance"),
        ));
    }
    let gearbox = base.validate().map_err(|e| err("base", e.to_string()))?;

    let mut constraints = Vec::new();
    for (i, c) in r.constraint.iter().enumerate() {
        let cr = c.get_ref();
        let at = format!("optimize.constraint[{i}]");
        let mut terms = Vec::new();
        for (k, a) in &cr.terms {
            let key = ParamKey::parse(k)
                .map_err(|e| src.err(Some(c.span()), format!("{at}.terms"), e.to_string()))?;
            if !chosen.contains(&key) {
                return Err(src.err(
                    Some(c.span()),
                    format!("{at}.terms"),
                    format!("{key} is not a design variable; constraints are on design variables"),
                ));
            }
            if !a.is_finite() {
                return Err(src.err(
                    Some(c.span()),
                    format!("{at}.terms"),
                    format!("coefficient of {key} is not finite"),
                ));
            }
            terms.push((key, *a));
        }
        if terms.is_empty() || (cr.min.is_none() && cr.max.is_none()) {
            return Err(src.err(
                Some(c.span()),
                at,
                "a constraint needs `terms` and `min` or `max`",
            ));
        }
        constraints.push(LinearConstraint {
            name: cr
                .name
                .clone()
                .unwrap_or_else(|| format!("constraint[{i}]")),
            terms,
            lower: cr.min,
            upper: cr.max,
        });
    }
    let positive = |key: &str, v: Option<u64>, default: u64| -> Result<usize, StudyError> {
        match v {
            None => Ok(default as usize),
            Some(0) => Err(err(key, "must be at least 1".into())),
            Some(n) => Ok(n as usize),
        }
    };
    let tolerance = r.tolerance.unwrap_or(0.05);
    if !(tolerance > 0.0 && tolerance.is_finite()) {
        return Err(err(
            "tolerance",
            format!("{tolerance} must be a positive relative error"),
        ));
    }
    let shrink = r.shrink.unwrap_or(0.5);
    if !(shrink > 0.0 && shrink < 1.0) {
        return Err(err("shrink", format!("{shrink} must be in (0, 1)")));
    }
    let folds = positive("folds", r.folds, 5)?;
    if folds < 2 {
        return Err(err(
            "folds",
            "cross-validation needs at least 2 folds".into(),
        ));
    }
    Ok(Some(OptimizeSpec {
        metric,
        variables,
        convexity,
        transform,
        folds,
        resonance: ResonanceAvoidance {
            range,
            mesh_hz_per_rpm: mesh_hz_per_rpm(&gearbox),
            margin,
            harmonics: match r.harmonics {
                Some(0) => return Err(err("harmonics", "must be at least 1".into())),
                Some(h) => h,
                None => harmonics,
            },
        },
        constraints,
        candidates: positive("candidates", r.candidates, 3)?,
        tolerance,
        max_rounds: positive("max_rounds", r.max_rounds, 4)?,
        refine_samples: positive("refine_samples", r.refine_samples, 40)?,
        shrink,
    }))
}
