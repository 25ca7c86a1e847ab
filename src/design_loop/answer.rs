//! The answer of an optimization as data: optimum.json, the candidates table and the Pareto
//! front table, the same for every frontend.

use polars::prelude::*;
use serde_json::json;

use crate::dataset::parts::polars_err;
use crate::dataset::DatasetError;
use crate::floquet;
use crate::optimize::{Level, OptimizeSpec, Outcome};
use crate::row::VariantRow;
use crate::study::Study;

use super::data::BruteForce;

/// What the minimised number is: the metric at the operating point or over the speed range,
/// and under tolerances its quantile.
pub fn metric_meaning(study: &Study, spec: &OptimizeSpec) -> String {
    let nominal = spec
        .metric
        .meaning(study.base.speed_rpm, study.analysis.speed_range);
    match &spec.tolerances {
        None => nominal,
        Some(t) => format!(
            "the {:.0} % quantile over {} scattered copies of each design of {nominal}",
            100.0 * t.quantile,
            t.samples
        ),
    }
}
/// The baseline's margin over the optimization's speed range, excitations and constrained
/// modes.
pub fn base_margin(spec: &OptimizeSpec, row: &VariantRow) -> f64 {
    spec.resonance.margin_of(&row.natural_hz).margin
}

/// optimum.json: the answer, the baseline, every round and what the metric means.
pub(crate) fn optimum_json(
    study: &Study,
    spec: &OptimizeSpec,
    o: &Outcome,
    base: &VariantRow,
    best: Option<&VariantRow>,
    fl: Option<&floquet::FloquetAnalysis>,
    wall_s: f64,
) -> serde_json::Value {
    let metrics = |r: &VariantRow| {
        json!({
            "status": r.status,
            "steady_method": r.steady_method,
            "dynamic_factor": r.dynamic_factor,
            "dynamic_factor_max": r.dynamic_factor_max(),
            "mesh_force_min_n": r.mesh_force_min,
            "signal_rms": r.signal_rms,
            "natural_hz": r.natural_hz,
            "floquet_max_modulus": r.floquet_max_modulus,
            "stable": r.stable,
        })
    };
    let base_params: serde_json::Map<String, serde_json::Value> = spec
        .variables
        .iter()
        .map(|v| (v.key.name(), json!(v.key.value_key().get(&study.base))))
        .collect();
    json!({
        "study": study.name,
        "metric": spec.metric.column(),
        "metric_meaning": metric_meaning(study, spec),
        "converged": o.converged,
        "discrete_variables": spec.discrete,
        "objectives": spec.costs,
        "tolerances": spec.tolerances,
        "front": o.front,
        "surrogate": spec.surrogate.name(),
        "stop": o.stop,
        "kriging_rounds": o.kriging_rounds,
        "tolerance": spec.tolerance,
        "resonance": spec.resonance,
        "resonance_free_bands_hz": o.bands,
        "recommended": o.best.as_ref().map(|b| json!({
            "design": design_json(spec, b),
            "levels": spec.discrete.iter().zip(&b.levels).map(|(d, l)| (d.name.clone(), json!(l)))
                .collect::<serde_json::Map<_, _>>(),
            "cost": b.cost,
            "quantile_estimate": b.estimate,
            "violation_probability": b.violation,
            "scaled": b.u,
            "round": b.round,
            "predicted": b.predicted,
            "true": b.true_value,
            "relative_error": b.relative_error,
            "resonance_margin": b.margin,
            "natural_hz": b.natural_hz,
            "floquet": fl,
            "true_metrics": best.map(metrics),
        })),
        "baseline": {
            "design": base_params,
            "metric": spec.metric.of_row(base),
            "resonance_margin": base_margin(spec, base),
            "true_metrics": metrics(base),
        },
        "rounds": o.rounds,
        "evaluations": o.evaluations,
        "wall_s": wall_s,
        "notes": [
            surrogate_note(spec),
            "True values come from the study's own analysis settings (steady_state, stability).",
        ],
    })
}

/// What the surrogate was, for optimum.json's notes.
fn surrogate_note(spec: &OptimizeSpec) -> &'static str {
    match spec.surrogate {
        crate::optimize::SurrogateKind::Quadratic => "Design variables are scaled linearly to [-1, 1] over their study ranges; the surrogate is a quadratic in them (a local refinement).",
        crate::optimize::SurrogateKind::Kriging => "Design variables are scaled linearly to [-1, 1] over their study ranges; the surrogate is Kriging (a Gaussian process) in them, searched globally by constrained expected improvement.",
    }
}

/// One row per candidate of every round, as candidates.parquet holds them.
pub(crate) fn candidates_frame(
    spec: &OptimizeSpec,
    o: &Outcome,
) -> Result<DataFrame, DatasetError> {
    let c = o.candidates();
    let mut cols = vec![
        Column::new(
            "round".into(),
            c.iter().map(|x| x.round as u32).collect::<Vec<_>>(),
        ),
        Column::new(
            "rank".into(),
            c.iter().map(|x| x.rank as u32).collect::<Vec<_>>(),
        ),
    ];
    for (j, v) in spec.variables.iter().enumerate() {
        cols.push(Column::new(
            v.key.name().into(),
            c.iter().map(|x| x.values[j]).collect::<Vec<_>>(),
        ));
    }
    for (j, d) in spec.discrete.iter().enumerate() {
        cols.push(Column::new(
            d.name.clone().into(),
            c.iter().map(|x| x.levels[j].clone()).collect::<Vec<_>>(),
        ));
    }
    if let Some(cost) = spec.costs.first() {
        let costs: Vec<Option<f64>> = c.iter().map(|x| x.cost).collect();
        cols.push(Column::new(cost.name.clone().into(), costs));
        let caps: Vec<Option<f64>> = c.iter().map(|x| x.cap).collect();
        cols.push(Column::new("cost_cap".into(), caps));
    }
    if spec.tolerances.is_some() {
        let pick = |f: fn(&crate::optimize::Estimate) -> f64| {
            c.iter()
                .map(|x| x.estimate.map(|e| f(&e)))
                .collect::<Vec<Option<f64>>>()
        };
        cols.push(Column::new("quantile_lower".into(), pick(|e| e.lower)));
        cols.push(Column::new("quantile_upper".into(), pick(|e| e.upper)));
        let p: Vec<Option<f64>> = c.iter().map(|x| x.violation.map(|e| e.value)).collect();
        cols.push(Column::new("violation_probability".into(), p));
    }
    cols.push(Column::new(
        "predicted".into(),
        c.iter().map(|x| x.predicted).collect::<Vec<_>>(),
    ));
    cols.push(Column::new(
        "true".into(),
        c.iter().map(|x| x.true_value).collect::<Vec<Option<f64>>>(),
    ));
    cols.push(Column::new(
        "relative_error".into(),
        c.iter()
            .map(|x| x.relative_error)
            .collect::<Vec<Option<f64>>>(),
    ));
    cols.push(Column::new(
        "resonance_margin".into(),
        c.iter().map(|x| x.margin.margin).collect::<Vec<_>>(),
    ));
    cols.push(Column::new(
        "resonance_mode".into(),
        c.iter().map(|x| x.margin.mode as u32).collect::<Vec<_>>(),
    ));
    cols.push(Column::new(
        "resonance_order".into(),
        c.iter().map(|x| x.margin.order.clone()).collect::<Vec<_>>(),
    ));
    for m in 0..c.first().map_or(0, |x| x.natural_hz.len()) {
        cols.push(Column::new(
            format!("f_n{}_hz", m + 1).into(),
            c.iter().map(|x| x.natural_hz[m]).collect::<Vec<_>>(),
        ));
    }
    cols.push(Column::new(
        "bands".into(),
        c.iter()
            .map(|x| {
                x.band_of_mode
                    .iter()
                    .map(|b| b.map_or("free".to_string(), |b| b.to_string()))
                    .collect::<Vec<_>>()
                    .join(",")
            })
            .collect::<Vec<_>>(),
    ));
    DataFrame::new(c.len(), cols).map_err(polars_err("building the candidates table"))
}

/// The Pareto front (one row per design, by ascending cost, the knee marked), as
/// front.parquet holds it; `None` without a cost objective.
pub(crate) fn front_frame(
    spec: &OptimizeSpec,
    outcome: &Outcome,
) -> Result<Option<DataFrame>, DatasetError> {
    let Some(cost) = spec.costs.first() else {
        return Ok(None);
    };
    let f = &outcome.front;
    let metric = spec.metric.column();
    let mut cols = Vec::new();
    for (j, v) in spec.variables.iter().enumerate() {
        let values: Vec<f64> = f.iter().map(|p| v.physical(p.u[j])).collect();
        cols.push(Column::new(v.key.name().into(), values));
    }
    for (j, d) in spec.discrete.iter().enumerate() {
        let nc = spec.variables.len();
        let labels: Vec<String> = f.iter().map(|p| d.label(d.level_of(p.u[nc + j]))).collect();
        cols.push(Column::new(d.name.clone().into(), labels));
    }
    cols.push(Column::new(
        metric.clone().into(),
        f.iter().map(|p| p.metric).collect::<Vec<_>>(),
    ));
    cols.push(Column::new(
        cost.name.clone().into(),
        f.iter().map(|p| p.cost).collect::<Vec<_>>(),
    ));
    cols.push(Column::new(
        "knee".into(),
        f.iter().map(|p| p.knee).collect::<Vec<_>>(),
    ));
    DataFrame::new(f.len(), cols)
        .map(Some)
        .map_err(polars_err("building the front table"))
}

/// The brute force's best beside the answer, as optimum.json's `brute_force`.
pub(crate) fn comparison_json(
    b: &BruteForce,
    outcome: &Outcome,
    study_runs: usize,
) -> serde_json::Value {
    let answer = outcome.best.as_ref().and_then(|c| c.true_value);
    json!({
        "comparison": b,
        "answer": answer,
        "gap_percent": answer.map(|a| 100.0 * (a - b.best) / b.best),
        "answer_evaluations": study_runs + outcome.evaluations,
        "study_runs": study_runs,
        "loop_evaluations": outcome.evaluations,
    })
}

/// A design as each key with its number: the continuous variables, then every key of each
/// discrete level (a coupled tooth pair gives both counts); a model choice by its value.
fn design_json(spec: &OptimizeSpec, b: &crate::optimize::CandidateReport) -> serde_json::Value {
    let mut design: serde_json::Map<String, serde_json::Value> = spec
        .variables
        .iter()
        .zip(&b.values)
        .map(|(v, x)| (v.key.name(), json!(x)))
        .collect();
    let nc = spec.variables.len();
    for (j, d) in spec.discrete.iter().enumerate() {
        match &d.levels[d.level_of(b.u[nc + j])] {
            Level::Values(values) => {
                for (k, v) in d.keys.iter().zip(values) {
                    design.insert(k.name(), json!(v));
                }
            }
            Level::Model(choice) => {
                design.insert(choice.policy().name().to_string(), json!(choice.value()));
            }
        }
    }
    serde_json::Value::Object(design)
}
