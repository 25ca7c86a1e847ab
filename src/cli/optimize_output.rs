//! What `gearsweep optimize` writes: optimum.json, candidates.parquet, parity.png and (for
//! Kriging) history.png and the Pareto front.

use polars::prelude::*;
use serde_json::json;

use gearsweep::floquet;
use gearsweep::optimize::{OptimizeSpec, Outcome, StopReason};
use gearsweep::row::VariantRow;
use gearsweep::study::Study;

use gearsweep::dataset::parts::{polars_err, write_part};
use gearsweep::dataset::{write_with, OutputFolder};

use super::charts::plot_parity;
use super::optimize_chart::{plot_history, History};
use super::optimize_data::BruteForce;
use super::CliError;

/// optimum.json, candidates.parquet and parity.png into `out`.
/// optimum.json is written last: its presence says the optimisation finished.
pub fn write_results(
    folder: &OutputFolder,
    spec: &OptimizeSpec,
    outcome: &Outcome,
    optimum: &serde_json::Value,
    identity: &str,
    brute: Option<&BruteForce>,
) -> Result<(), CliError> {
    let out = folder.dir();
    let mut table = candidates_frame(spec, outcome)?;
    write_part(out, "candidates.parquet", &mut table, identity)?;
    if !outcome.kriging_rounds.is_empty() {
        history_plot(out, spec, outcome, brute)?;
    }
    super::optimize_front::write_front(out, spec, outcome, identity)?;
    parity_plot(out, spec, outcome)?;
    let text = serde_json::to_string_pretty(optimum).expect("serialisable");
    Ok(folder.write("optimum.json", text.as_bytes())?)
}

/// history.png: the Kriging loop's proposals and its best so far.
fn history_plot(
    out: &std::path::Path,
    spec: &OptimizeSpec,
    outcome: &Outcome,
    brute: Option<&BruteForce>,
) -> Result<(), CliError> {
    let start = outcome.kriging_rounds[0].best_before;
    let (mut proposals, mut best) = (Vec::new(), Vec::new());
    let mut so_far = start;
    let mut index = 0;
    for c in outcome.kriging_rounds.iter().flat_map(|r| &r.proposals) {
        index += 1;
        if let Some(t) = c.true_value {
            proposals.push((index, t));
            if so_far.is_nan() || t < so_far {
                so_far = t;
                best.push((index, t));
            }
        }
    }
    best.push((index, so_far));
    let metric = spec.metric.column();
    let history = History {
        proposals: &proposals,
        start,
        best: &best,
        reference: brute.map(|b| {
            let label = format!("brute force's best of {} feasible variants", b.feasible);
            (b.best, label)
        }),
        metric: &metric,
    };
    let png = out.join("history.png");
    let title = format!(
        "Kriging search for the lowest {metric}, {} rounds",
        outcome.kriging_rounds.len()
    );
    let foot = format!(
        "gearsweep optimize, surrogate = kriging, batches of {}; stopped: {}\nevery proposal met the box, the budgets and the resonance margin before it was run",
        spec.kriging.batch,
        outcome.stop.map_or("-", StopReason::describe)
    );
    write_with(&png, |tmp| {
        plot_history(tmp, &history, &title, &foot)
            .map_err(|e| CliError::Internal(format!("plotting {}: {e}", png.display())))
    })
}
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
/// The baseline's margin over the optimisation's speed range, excitations and constrained
/// modes.
pub fn base_margin(spec: &OptimizeSpec, row: &VariantRow) -> f64 {
    spec.resonance.margin_of(&row.natural_hz).margin
}

pub fn optimum_json(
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
            "design": spec.variables.iter().zip(&b.values).map(|(v, x)| (v.key.name(), json!(x)))
                .chain(spec.discrete.iter().zip(&b.levels).map(|(d, l)| (d.name.clone(), json!(l))))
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
            "Design variables are scaled linearly to [-1, 1] over their study ranges; the surrogate is a quadratic in them.",
            "True values come from the study's own analysis settings (steady_state, stability).",
        ],
    })
}

fn candidates_frame(spec: &OptimizeSpec, o: &Outcome) -> Result<DataFrame, CliError> {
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
        let pick = |f: fn(&gearsweep::optimize::Estimate) -> f64| {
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
    Ok(DataFrame::new(c.len(), cols).map_err(polars_err("building the candidates table"))?)
}

fn parity_plot(dir: &std::path::Path, spec: &OptimizeSpec, o: &Outcome) -> Result<(), CliError> {
    let cands: Vec<(f64, f64, usize)> = o
        .candidates()
        .into_iter()
        .filter_map(|c| c.true_value.map(|t| (t, c.predicted, c.round)))
        .collect();
    let png = dir.join("parity.png");
    let Some(last) = o.rounds.last() else {
        // Kriging: each proposal's predicted mean, made before it was evaluated.
        let title = format!(
            "Kriging prediction against true {}, {} rounds",
            spec.metric.column(),
            o.kriging_rounds.len()
        );
        let foot = "gearsweep optimize, surrogate = kriging; triangles: each proposal's predicted mean, made before its true run; the colour cycles with the round";
        return write_with(&png, |tmp| {
            plot_parity(tmp, &[], &cands, &spec.metric.column(), &title, foot)
                .map_err(|e| CliError::Internal(format!("plotting {}: {e}", png.display())))
        });
    };
    let inside = |u: &[f64]| {
        u.iter()
            .zip(last.lower.iter().zip(&last.upper))
            .all(|(x, (lo, hi))| *x >= lo - 1e-9 && *x <= hi + 1e-9)
    };
    let samples: Vec<(f64, f64)> = o
        .samples
        .iter()
        .filter(|s| inside(&s.u))
        .map(|s| (s.y, spec.transform.inverse(last.surrogate.eval(&s.u))))
        .collect();
    let title = format!(
        "Surrogate against true {}, {} rounds",
        spec.metric.column(),
        o.rounds.len()
    );
    let foot = format!(
        "gearsweep optimize; grey: samples in the last box against the last surrogate (R^2 {:.3}); triangles: candidates by round (red 1, blue 2, green 3, ...)",
        last.fit.r_squared
    );
    write_with(&png, |tmp| {
        plot_parity(tmp, &samples, &cands, &spec.metric.column(), &title, &foot)
            .map_err(|e| CliError::Internal(format!("plotting {}: {e}", png.display())))
    })
}
