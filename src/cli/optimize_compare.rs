//! `gearsweep optimize --compare DIR`: the optimiser's answer against the best feasible
//! design of a brute-force dataset over the same variables (every row checked against the
//! same box, budgets and resonance margin).

use std::path::Path;

use serde::Serialize;

use gearsweep::optimize::OptimizeSpec;

use super::dataset::{self, VARIANTS};
use super::CliError;

/// The brute force's best feasible design.
#[derive(Debug, Clone, Serialize)]
pub struct BruteForce {
    pub dataset: String,
    /// Rows read, rows usable (completed, stable), rows feasible.
    pub variants: usize,
    pub usable: usize,
    pub feasible: usize,
    pub best: f64,
    /// The best design's values, in variable order.
    pub design: Vec<f64>,
}

/// Reads `dir`'s variants and finds the feasible row with the lowest metric.
pub fn brute_force_best(spec: &OptimizeSpec, dir: &Path) -> Result<BruteForce, CliError> {
    let parts = dataset::parts(&dir.join(VARIANTS))?;
    let Some(df) = dataset::concat_parts(&parts)? else {
        return Err(CliError::Input(format!(
            "--compare {}: no results there; run the brute-force study first",
            dir.display()
        )));
    };
    let column = |name: &str| -> Result<Vec<Option<f64>>, CliError> {
        let c = df.column(name).map_err(|_| {
            CliError::Input(format!(
                "--compare {}: the dataset has no column '{name}'; compare with a study over the same design variables and metric",
                dir.display()
            ))
        })?;
        let c = c
            .cast(&polars::prelude::DataType::Float64)
            .map_err(|e| CliError::Input(format!("column '{name}': {e}")))?;
        Ok(c.f64().expect("cast to f64").iter().collect())
    };
    let y = column(&spec.metric.column())?;
    let xs: Vec<Vec<Option<f64>>> = spec
        .variables
        .iter()
        .map(|v| column(&v.key.value_key().name()))
        .collect::<Result<_, _>>()?;
    let modes = gearsweep::modal::MODE_COUNT;
    let f_n: Vec<Vec<Option<f64>>> = (1..=modes)
        .map(|j| column(&format!("f_n{j}_hz")))
        .collect::<Result<_, _>>()?;
    let (usable, _, _) = dataset::usable_rows(&df)?;
    let linear = spec.scaled_constraints();
    let mut out = BruteForce {
        dataset: dir.display().to_string(),
        variants: df.height(),
        usable: usable.iter().filter(|u| **u).count(),
        feasible: 0,
        best: f64::INFINITY,
        design: Vec::new(),
    };
    for r in (0..df.height()).filter(|&r| usable[r]) {
        let (Some(v), Some(values), Some(freqs)) = (
            y[r].filter(|v| v.is_finite()),
            xs.iter().map(|c| c[r]).collect::<Option<Vec<f64>>>(),
            f_n.iter().map(|c| c[r]).collect::<Option<Vec<f64>>>(),
        ) else {
            continue;
        };
        let u: Vec<f64> = spec
            .variables
            .iter()
            .zip(&values)
            .map(|(var, x)| var.to_scaled(*x))
            .collect();
        let in_box = u.iter().all(|x| (-1.0 - 1e-12..=1.0 + 1e-12).contains(x));
        let within_budget = linear.iter().all(|(row, b)| {
            row.iter().zip(&u).map(|(a, x)| a * x).sum::<f64>() <= b + 1e-12 * b.abs().max(1.0)
        });
        let clear = spec.resonance.margin_of(&freqs).margin >= spec.resonance.margin;
        if in_box && within_budget && clear {
            out.feasible += 1;
            if v < out.best {
                out.best = v;
                out.design = values;
            }
        }
    }
    if out.feasible == 0 {
        return Err(CliError::Input(format!(
            "--compare {}: no feasible row (in the box, within the budgets, clear of resonance); is it a study over the same variables?",
            dir.display()
        )));
    }
    Ok(out)
}
