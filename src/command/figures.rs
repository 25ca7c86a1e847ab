//! The charts of the study-level answers: a sensitivity analysis's indices and an
//! optimization's history, parity and Pareto front, each with its title and footnote, drawn
//! beside the answer's data files.

use std::path::Path;

use crate::chart::campbell::plot_parity;
use crate::chart::optimize::{plot_history, History};
use crate::chart::pareto::{plot_front, FrontPlot};
use crate::chart::save;
use crate::chart::sensitivity::{plot_effects, plot_family, plot_indices, FamilySeries};
use crate::design_loop::sensitivity::{Analysis, MetricIndices, SensitivityAnswer};
use crate::design_loop::BruteForce;
use crate::optimize::{OptimizeSpec, Outcome, StopReason};

use super::CommandError;

/// Every chart of a sensitivity answer into `out`: one per metric, `<sobol|morris>_<metric>.png`,
/// and one per vector-metric `pattern` (`*` in a metric name). `study` is named in footnotes.
pub fn sensitivity_charts(
    out: &Path,
    study: &Path,
    answer: &SensitivityAnswer,
    patterns: &[String],
) -> Result<(), CommandError> {
    let (inputs, results) = (&answer.inputs, &answer.results);
    for r in results.iter().filter(|r| r.family.is_none()) {
        sensitivity_chart(out, study, inputs, r)?;
    }
    for pattern in patterns.iter().filter(|p| p.contains('*')) {
        family_chart(out, study, inputs, pattern, results)?;
    }
    Ok(())
}

/// `sobol_<metric>.png` or `morris_<metric>.png`, written atomically.
fn sensitivity_chart(
    out: &Path,
    study: &Path,
    inputs: &[String],
    r: &MetricIndices,
) -> Result<(), CommandError> {
    let (kind, foot) = match &r.analysis {
        Analysis::Undefined(_) => return Ok(()),
        Analysis::Sobol(i) => (
            "sobol",
            format!(
                "gearsweep sensitivity {}: {} base rows of {} used ({} failed and {} unstable variants, or no value: rows dropped), {} bootstrap resamples",
                study.display(),
                i.rows_used,
                i.rows_used + i.rows_dropped,
                r.failed,
                r.unstable,
                i.bootstrap
            ),
        ),
        Analysis::Morris(_) => (
            "morris",
            format!(
                "gearsweep sensitivity {}: Morris elementary effects, {} per whole axis range ({} failed and {} unstable variants' steps lost)",
                study.display(),
                r.metric,
                r.failed,
                r.unstable
            ),
        ),
    };
    let png = out.join(format!("{kind}_{}.png", r.metric));
    Ok(save(&png, |tmp| match &r.analysis {
        Analysis::Sobol(i) => plot_indices(tmp, inputs, i, &r.metric, &foot),
        Analysis::Morris(e) => plot_effects(tmp, inputs, e, &r.metric, &foot),
        Analysis::Undefined(_) => Ok(()),
    })?)
}

/// A vector metric's chart, `<sobol|morris>_<pattern with * as "all">.png`: per axis, its
/// total index (or mu*) across the elements.
fn family_chart(
    out: &Path,
    study: &Path,
    inputs: &[String],
    pattern: &str,
    results: &[MetricIndices],
) -> Result<(), CommandError> {
    let members: Vec<&MetricIndices> = results
        .iter()
        .filter(|r| r.family.as_deref() == Some(pattern))
        .collect();
    let elements: Vec<String> = members.iter().map(|r| r.metric.clone()).collect();
    let mut kind = "sobol";
    let mut first = vec![vec![f64::NAN; elements.len()]; inputs.len()];
    let mut total = first.clone();
    for (e, r) in members.iter().enumerate() {
        for k in 0..inputs.len() {
            match &r.analysis {
                Analysis::Sobol(i) => {
                    first[k][e] = i.first[k].value;
                    total[k][e] = i.total[k].value;
                }
                Analysis::Morris(m) => {
                    kind = "morris";
                    first[k][e] = m[k].mu;
                    total[k][e] = m[k].mu_star;
                }
                Analysis::Undefined(_) => {}
            }
        }
    }
    let undefined = members
        .iter()
        .filter(|r| matches!(r.analysis, Analysis::Undefined(_)))
        .count();
    let foot = format!(
        "gearsweep sensitivity {} --metric '{pattern}': {} elements, one set of indices each ({undefined} without: no variance); values in sensitivity.json",
        study.display(),
        elements.len()
    );
    let name = pattern.replace('*', "all");
    let png = out.join(format!("{kind}_{name}.png"));
    let family = FamilySeries {
        elements: &elements,
        inputs,
        solid: &total,
        dashed: &first,
        morris: kind == "morris",
    };
    Ok(save(&png, |tmp| plot_family(tmp, &family, pattern, &foot))?)
}

/// history.png (Kriging), front.png (several objectives) and parity.png into `out`.
pub fn optimize_charts(
    out: &Path,
    spec: &OptimizeSpec,
    outcome: &Outcome,
    brute: Option<&BruteForce>,
) -> Result<(), CommandError> {
    if !outcome.kriging_rounds.is_empty() {
        history_plot(out, spec, outcome, brute)?;
    }
    if !spec.costs.is_empty() {
        front_chart(out, spec, outcome)?;
    }
    parity_plot(out, spec, outcome)
}

/// history.png: the Kriging loop's proposals and its best so far.
fn history_plot(
    out: &Path,
    spec: &OptimizeSpec,
    outcome: &Outcome,
    brute: Option<&BruteForce>,
) -> Result<(), CommandError> {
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
    Ok(save(&png, |tmp| {
        plot_history(tmp, &history, &title, &foot)
    })?)
}
fn parity_plot(dir: &Path, spec: &OptimizeSpec, o: &Outcome) -> Result<(), CommandError> {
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
        return Ok(save(&png, |tmp| {
            plot_parity(tmp, &[], &cands, &spec.metric.column(), &title, foot)
        })?);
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
    Ok(save(&png, |tmp| {
        plot_parity(tmp, &samples, &cands, &spec.metric.column(), &title, &foot)
    })?)
}

/// Draws the front, every evaluated design and the knee.
fn front_chart(out: &Path, spec: &OptimizeSpec, outcome: &Outcome) -> Result<(), CommandError> {
    let Some(cost) = spec.costs.first() else {
        return Ok(());
    };
    let f = &outcome.front;
    let metric = spec.metric.column();
    let evaluated: Vec<(f64, f64)> = outcome
        .candidates()
        .iter()
        .filter_map(|c| Some((c.cost?, c.true_value?)))
        .collect();
    let front: Vec<(f64, f64)> = f.iter().map(|p| (p.cost, p.metric)).collect();
    let knee = f.iter().find(|p| p.knee).map(|p| (p.cost, p.metric));
    let png = out.join("front.png");
    let title = format!("Pareto front: {metric} against {}", cost.name);
    let foot = format!(
        "gearsweep optimize, surrogate = kriging, epsilon-constraint batches of {}; {} designs on the front of {} evaluated by the loop\nknee: farthest below the chord joining the front's ends, both objectives normalised over the front",
        spec.kriging.batch,
        f.len(),
        evaluated.len()
    );
    let plot = FrontPlot {
        evaluated: &evaluated,
        front: &front,
        knee,
        cost: &cost.name,
        metric: &metric,
    };
    Ok(save(&png, |tmp| plot_front(tmp, &plot, &title, &foot))?)
}
