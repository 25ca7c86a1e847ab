//! The datasets an optimization reads: the study's own runs as design rows, and for
//! `--compare DIR` a brute-force dataset over the same variables, whose best feasible row
//! (checked against the same box, budgets and resonance margin) the answer is measured
//! against.

use std::path::Path;

use serde::Serialize;

use crate::dataset::parts::f64_column;
use crate::dataset::StudyFile;
use crate::dataset::{Dataset, ReadPolicy};
use crate::optimize::feasible::Constraints;
use crate::optimize::{DiscreteVariable, Level, OptimizeSpec};
use crate::study::AxisDomain;

use super::state::design_keys;

use super::error::NoRowCause;
use super::DesignLoopError;

/// The brute force's best feasible design.
#[derive(Debug, Clone, Serialize)]
pub struct BruteForce {
    pub dataset: String,
    /// Rows read, rows usable (completed, not unstable, with a metric), rows feasible.
    pub variants: usize,
    pub usable: usize,
    pub feasible: usize,
    pub best: f64,
    /// The best design's values, in variable order.
    pub design: Vec<f64>,
}

/// Reads `dir`'s variants and finds the feasible row with the lowest metric. The dataset is
/// read with its own study (a brute force is a study of its own), which must describe the
/// same gearbox, simulation and analysis as `file`'s and vary nothing but the optimization's
/// design variables: otherwise its rows are other gearboxes' and the comparison is refused,
/// naming the first difference.
pub(crate) fn brute_force_best(
    spec: &OptimizeSpec,
    file: &StudyFile,
    dir: &Path,
) -> Result<BruteForce, DesignLoopError> {
    let what = format!("--compare {}", dir.display());
    let (dataset, other) = Dataset::open_own(dir, ReadPolicy::Complete).map_err(|source| {
        DesignLoopError::Compare {
            what: what.clone(),
            source,
        }
    })?;
    if let Some(differs) = other_settings(spec, file, &other) {
        return Err(DesignLoopError::OtherGearbox {
            what,
            other: other.study.name.clone(),
            study: file.study.name.clone(),
            differs,
        });
    }
    let (rows, variants) = design_rows(spec, &dataset, &what)?;
    let constraints = Constraints::of(spec);
    let feasible: Vec<&DesignRow> = rows
        .iter()
        .filter(|r| {
            constraints.within_budgets(&r.u) && constraints.clear_of_resonance(&r.u, &r.natural_hz)
        })
        .collect();
    let Some(best) = feasible.iter().min_by(|a, b| a.y.total_cmp(&b.y)) else {
        return Err(DesignLoopError::NoFeasibleRow { what });
    };
    Ok(BruteForce {
        dataset: dir.display().to_string(),
        variants,
        usable: rows.len(),
        feasible: feasible.len(),
        best: best.y,
        design: best.values.clone(),
    })
}

/// The first way the brute force `other` is not a study of `file`'s gearbox and settings: a
/// section that differs (the setting named where the files tell it), or an axis over
/// anything but the design variables.
fn other_settings(spec: &OptimizeSpec, file: &StudyFile, other: &StudyFile) -> Option<String> {
    let (ours, theirs) = (&file.study, &other.study);
    let sections = [
        (
            theirs.base != ours.base || theirs.preset != ours.preset,
            "base",
        ),
        (theirs.simulation != ours.simulation, "simulation"),
        (theirs.analysis != ours.analysis, "analysis"),
    ];
    if let Some((_, section)) = sections.iter().find(|d| d.0) {
        let rest: Vec<String> = ["study", "axis", "sampling", "intervals", "output"]
            .iter()
            .chain(sections.iter().map(|s| &s.1).filter(|s| *s != section))
            .map(|s| s.to_string())
            .collect();
        let skip: Vec<&str> = rest.iter().map(String::as_str).collect();
        let named = file.difference_from(&other.text, &skip);
        return Some(named.unwrap_or_else(|| format!("[{section}] (with its defaults)")));
    }
    let design = design_keys(spec);
    theirs.axes.iter().find_map(|axis| {
        let held = match &axis.domain {
            AxisDomain::Profiles { .. } => true,
            AxisDomain::Models(_) => !spec.discrete.iter().any(|d| d.name == axis.name()),
            _ => axis.keys.iter().any(|k| !design.contains(k)),
        };
        held.then(|| {
            format!(
                "axis {}, which this optimization holds at the base design (its variables: {})",
                axis.name(),
                design
                    .iter()
                    .map(|k| k.name())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
    })
}

/// A usable row of a dataset over the optimization's variables.
pub struct DesignRow {
    /// Scaled design point.
    pub u: Vec<f64>,
    /// The design values, physical units, in variable order.
    pub values: Vec<f64>,
    /// The metric (finite).
    pub y: f64,
    /// Natural frequencies `f_n1_hz`.., Hz (NaN where the dataset has none).
    pub natural_hz: Vec<f64>,
}

/// The dataset's rows that completed, are not unstable and have a finite metric and every
/// variable; and the number of rows read. `what` names the dataset in errors.
pub(crate) fn design_rows(
    spec: &OptimizeSpec,
    dataset: &Dataset,
    what: &str,
) -> Result<(Vec<DesignRow>, usize), DesignLoopError> {
    let df = dataset.variants();
    let col = |name: &str| {
        f64_column(df, name).map_err(|why| DesignLoopError::Column {
            what: what.to_string(),
            why: why.to_string(),
        })
    };
    let y = col(&spec.metric.column())?;
    let xs: Vec<Vec<Option<f64>>> = spec
        .variables
        .iter()
        .map(|v| col(&v.key.value_key().name()))
        .collect::<Result<_, _>>()?;
    let levels: Vec<Vec<Option<usize>>> = spec
        .discrete
        .iter()
        .map(|d| {
            discrete_levels(df, d).map_err(|why| DesignLoopError::Column {
                what: what.to_string(),
                why,
            })
        })
        .collect::<Result<_, _>>()?;
    let f_n: Vec<Vec<Option<f64>>> = (1..=crate::modal::MODE_COUNT)
        .map(|j| col(&format!("f_n{j}_hz")))
        .collect::<Result<_, _>>()?;
    let counts = dataset.usable()?;
    let usable = &counts.rows;
    let rows: Vec<DesignRow> = (0..df.height())
        .filter(|&r| usable[r])
        .filter_map(|r| {
            let y = y[r].filter(|v| v.is_finite())?;
            let values = xs.iter().map(|c| c[r]).collect::<Option<Vec<f64>>>()?;
            let mut u: Vec<f64> = spec
                .variables
                .iter()
                .zip(&values)
                .map(|(var, x)| var.scaled(*x))
                .collect();
            for (d, l) in spec.discrete.iter().zip(&levels) {
                u.push(d.coordinate(l[r]?));
            }
            let natural_hz = f_n.iter().map(|c| c[r].unwrap_or(f64::NAN)).collect();
            Some(DesignRow {
                u,
                values,
                y,
                natural_hz,
            })
        })
        .collect();
    if rows.is_empty() && df.height() > 0 {
        let completed = usable.iter().filter(|u| **u).count();
        let why = match completed {
            0 => NoRowCause::NoneCompleted {
                failed: counts.failed,
                unstable: counts.unstable,
            },
            _ if (0..df.height()).all(|r| !usable[r] || y[r].is_none_or(f64::is_nan)) => {
                NoRowCause::MetricNaN {
                    metric: spec.metric.column(),
                }
            }
            _ => NoRowCause::MissingValues,
        };
        return Err(DesignLoopError::NoUsableRow {
            what: what.to_string(),
            rows: df.height(),
            why,
        });
    }
    Ok((rows, df.height()))
}

/// The level of a discrete variable in each row (None: a value not among its levels).
fn discrete_levels(
    df: &polars::prelude::DataFrame,
    d: &DiscreteVariable,
) -> Result<Vec<Option<usize>>, String> {
    let n = df.height();
    let mut out: Vec<Option<usize>> = (0..n).map(|_| Some(0)).collect();
    let mut candidates: Vec<Vec<usize>> = vec![(0..d.levels.len()).collect(); n];
    for (j, key) in d.keys.iter().enumerate() {
        let col = f64_column(df, &key.value_key().name()).map_err(|e| e.to_string())?;
        for (r, c) in candidates.iter_mut().enumerate() {
            c.retain(|&i| matches!(&d.levels[i], Level::Values(v) if col[r] == Some(v[j])));
        }
    }
    if let Some(Level::Model(choice)) = d.levels.first() {
        let name = choice.policy().column();
        let col = df
            .column(name)
            .and_then(|c| c.str().cloned())
            .map_err(|_| format!("the dataset has no text column '{name}'"))?;
        for (r, c) in candidates.iter_mut().enumerate() {
            let value = col.get(r);
            c.retain(|&i| matches!(&d.levels[i], Level::Model(m) if Some(m.value()) == value));
        }
    }
    for (o, c) in out.iter_mut().zip(&candidates) {
        *o = c.first().copied();
    }
    Ok(out)
}
