//! front.parquet and front.png: the Pareto front of an optimisation with `objectives`.

use std::path::Path;

use polars::prelude::*;

use gearsweep::optimize::{OptimizeSpec, Outcome};

use gearsweep::dataset::parts::{polars_err, write_part};
use gearsweep::dataset::write_with;

use super::pareto_chart::{plot_front, FrontPlot};
use super::CliError;

/// Writes the front (one row per design, by ascending cost, the knee marked) and its chart.
pub fn write_front(
    out: &Path,
    spec: &OptimizeSpec,
    outcome: &Outcome,
    identity: &str,
) -> Result<(), CliError> {
    let Some(cost) = spec.costs.first() else {
        return Ok(());
    };
    let f = &outcome.front;
    let metric = spec.metric.column();
    let mut cols = Vec::new();
    for (j, v) in spec.variables.iter().enumerate() {
        let values: Vec<f64> = f.iter().map(|p| v.from_scaled(p.u[j])).collect();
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
    let mut table =
        DataFrame::new(f.len(), cols).map_err(polars_err("building the front table"))?;
    write_part(out, "front.parquet", &mut table, identity)?;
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
