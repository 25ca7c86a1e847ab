//! The charts of `gearsweep optimize`: parity.png and (for Kriging) history.png and the
//! Pareto front; the answer's data files are the library's ([`gearsweep::driver`]).

use std::path::Path;

use gearsweep::dataset::write_with;
use gearsweep::driver::BruteForce;
use gearsweep::optimize::{OptimizeSpec, Outcome, StopReason};

use super::charts::plot_parity;
use super::optimize_chart::{plot_history, History};
use super::CliError;

/// history.png (Kriging), front.png (several objectives) and parity.png into `out`.
pub fn write_charts(
    out: &Path,
    spec: &OptimizeSpec,
    outcome: &Outcome,
    brute: Option<&BruteForce>,
) -> Result<(), CliError> {
    if !outcome.kriging_rounds.is_empty() {
        history_plot(out, spec, outcome, brute)?;
    }
    if !spec.costs.is_empty() {
        super::optimize_front::write_front_chart(out, spec, outcome)?;
    }
    parity_plot(out, spec, outcome)
}

/// history.png: the Kriging loop's proposals and its best so far.
fn history_plot(
    out: &Path,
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
fn parity_plot(dir: &Path, spec: &OptimizeSpec, o: &Outcome) -> Result<(), CliError> {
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
