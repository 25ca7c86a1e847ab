//! front.png: the Pareto front of an optimisation with `objectives` (its table,
//! front.parquet, is the library's: [`gearsweep::driver::answer::front_frame`]).

use std::path::Path;

use gearsweep::dataset::write_with;
use gearsweep::optimize::{OptimizeSpec, Outcome};

use super::pareto_chart::{plot_front, FrontPlot};
use super::CliError;

/// Draws the front, every evaluated design and the knee.
pub fn write_front_chart(
    out: &Path,
    spec: &OptimizeSpec,
    outcome: &Outcome,
) -> Result<(), CliError> {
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
    write_with(&png, |tmp| {
        plot_front(tmp, &plot, &title, &foot)
            .map_err(|e| CliError::Internal(format!("plotting {}: {e}", png.display())))
    })
}
