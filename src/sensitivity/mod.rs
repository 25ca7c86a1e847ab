//! Sensitivity: the Saltelli design and the Sobol indices estimated from it, and Morris's
//! elementary effects ([`morris_effects`]).
//!
//! Saltelli et al., "Variance based sensitivity analysis of model output. Design and
//! estimator for the total sensitivity index", Comput. Phys. Commun. 181 (2010): from two
//! independent quasi-random matrices A and B (the two halves of one 2d-dimensional Sobol
//! point per row) and the d matrices AB_i (A with column i taken from B), N (d + 2) model
//! runs give the first-order index S_i = mean(f(B) (f(AB_i) - f(A))) / V (their eq. (b) of
//! table 2) and the total index ST_i = mean((f(A) - f(AB_i))^2) / (2 V) (Jansen's estimator,
//! their eq. (f)), V the variance of f over A and B together. Confidence intervals by
//! bootstrap over the N rows (Archer, Saltelli and Sobol, J. Stat. Comput. Simul. 58, 1997).

use serde::Serialize;

use crate::util::sampling::{sobol, uniform};

mod morris;

pub use morris::{delta, morris_coordinate, morris_effects, MorrisEffect, DEFAULT_LEVELS};

/// The largest number of inputs: the base Sobol point has 2d coordinates.
pub const MAX_INPUTS: usize = crate::util::sampling::SOBOL_MAX_DIMENSIONS / 2;
/// Confidence level of the bootstrap intervals.
pub const CONFIDENCE: f64 = 0.95;

/// Which of a Saltelli block's d + 2 runs a variant is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SaltelliRun {
    A,
    B,
    /// A with input i (0-based) from B.
    Ab(usize),
}

impl SaltelliRun {
    /// Position of the run inside its block: A, B, AB_0, ..., AB_{d-1}.
    fn offset(self) -> usize {
        match self {
            SaltelliRun::A => 0,
            SaltelliRun::B => 1,
            SaltelliRun::Ab(i) => 2 + i,
        }
    }
}

/// Variant `index` of a Saltelli design over `d` inputs: its block (base row) and run.
pub(crate) fn saltelli_run(index: u64, d: usize) -> (u64, SaltelliRun) {
    let width = d as u64 + 2;
    let (row, k) = (index / width, (index % width) as usize);
    let run = match k {
        0 => SaltelliRun::A,
        1 => SaltelliRun::B,
        k => SaltelliRun::Ab(k - 2),
    };
    (row, run)
}

/// Coordinate `i` in [0, 1) of variant `index` of a Saltelli design over `d` inputs.
pub fn saltelli_coordinate(index: u64, d: usize, i: usize, seed: u64) -> f64 {
    let (row, run) = saltelli_run(index, d);
    let from_b = match run {
        SaltelliRun::A => false,
        SaltelliRun::B => true,
        SaltelliRun::Ab(j) => j == i,
    };
    sobol(row, if from_b { d + i } else { i }, seed)
}

/// One index with its bootstrap interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Estimate {
    pub value: f64,
    /// The central [`CONFIDENCE`] bootstrap percentile interval.
    pub low: f64,
    pub high: f64,
}

/// First-order and total Sobol indices of one output.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SobolIndices {
    pub first: Vec<Estimate>,
    pub total: Vec<Estimate>,
    /// Variance of the output over A and B.
    pub variance: f64,
    /// Base rows used (N), and those dropped because a run of the row had no finite value
    /// (a failed or unstable variant): dropping whole rows keeps the estimators' pairing, but
    /// the indices then describe the inputs' effect where the model completes.
    pub rows_used: usize,
    pub rows_dropped: usize,
    pub bootstrap: usize,
}

/// Why indices could not be estimated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SensitivityError {
    #[error("{values} values are not whole Saltelli blocks of d + 2 = {width} runs")]
    NotWholeBlocks { values: usize, width: usize },
    #[error("only {rows} complete base rows (of {total}); at least 2 are needed: fewer variants failed, or a larger base sample")]
    TooFewRows { rows: usize, total: usize },
    #[error("the output does not vary over the sample (variance 0): no input influences it")]
    NoVariance,
}

/// (first, total) indices of one bootstrap resample.
type Resample = (Vec<f64>, Vec<f64>);

/// The Sobol indices of the outputs `values` of a Saltelli design over `d` inputs, in
/// variant order (non-finite values mark failed runs), with `bootstrap` resamples drawn from
/// `seed`.
pub fn sobol_indices(
    values: &[f64],
    d: usize,
    bootstrap: usize,
    seed: u64,
) -> Result<SobolIndices, SensitivityError> {
    let width = d + 2;
    if !values.len().is_multiple_of(width) {
        return Err(SensitivityError::NotWholeBlocks {
            values: values.len(),
            width,
        });
    }
    let blocks: Vec<&[f64]> = values
        .chunks(width)
        .filter(|b| b.iter().all(|v| v.is_finite()))
        .collect();
    let total = values.len() / width;
    if blocks.len() < 2 {
        return Err(SensitivityError::TooFewRows {
            rows: blocks.len(),
            total,
        });
    }
    let all: Vec<usize> = (0..blocks.len()).collect();
    let point = estimate(&blocks, &all, d).ok_or(SensitivityError::NoVariance)?;
    let mut resampled: Vec<Resample> = Vec::with_capacity(bootstrap);
    for b in 0..bootstrap {
        let rows: Vec<usize> = (0..blocks.len())
            .map(|r| {
                let u = uniform(seed, b as u64, r as u64);
                ((u * blocks.len() as f64) as usize).min(blocks.len() - 1)
            })
            .collect();
        if let Some(e) = estimate(&blocks, &rows, d) {
            resampled.push((e.0, e.1));
        }
    }
    let interval = |value: f64, pick: &dyn Fn(&Resample) -> f64| {
        let mut v: Vec<f64> = resampled.iter().map(pick).collect();
        v.sort_by(f64::total_cmp);
        let (low, high) = percentiles(&v);
        Estimate {
            value,
            low: low.min(value),
            high: high.max(value),
        }
    };
    let first = (0..d).map(|i| interval(point.0[i], &|e| e.0[i])).collect();
    let total_idx = (0..d).map(|i| interval(point.1[i], &|e| e.1[i])).collect();
    Ok(SobolIndices {
        first,
        total: total_idx,
        variance: point.2,
        rows_used: blocks.len(),
        rows_dropped: total - blocks.len(),
        bootstrap: resampled.len(),
    })
}

/// (first, total, variance) from the base rows `rows` of `blocks`; `None` when V = 0.
fn estimate(blocks: &[&[f64]], rows: &[usize], d: usize) -> Option<(Vec<f64>, Vec<f64>, f64)> {
    let n = rows.len() as f64;
    let (a, b) = (0, 1);
    let mean = rows
        .iter()
        .map(|&r| blocks[r][a] + blocks[r][b])
        .sum::<f64>()
        / (2.0 * n);
    let variance = rows
        .iter()
        .map(|&r| (blocks[r][a] - mean).powi(2) + (blocks[r][b] - mean).powi(2))
        .sum::<f64>()
        / (2.0 * n);
    if variance <= 0.0 {
        return None;
    }
    let mut first = vec![0.0; d];
    let mut total = vec![0.0; d];
    for i in 0..d {
        let ab = SaltelliRun::Ab(i).offset();
        let (mut s, mut t) = (0.0, 0.0);
        for &r in rows {
            let x = blocks[r];
            s += x[b] * (x[ab] - x[a]);
            t += (x[a] - x[ab]).powi(2);
        }
        first[i] = s / n / variance;
        total[i] = t / (2.0 * n) / variance;
    }
    Some((first, total, variance))
}

/// The central [`CONFIDENCE`] interval of sorted `v` (NaN when empty).
fn percentiles(v: &[f64]) -> (f64, f64) {
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let tail = (1.0 - CONFIDENCE) / 2.0;
    let at = |q: f64| v[((q * (v.len() - 1) as f64).round() as usize).min(v.len() - 1)];
    (at(tail), at(1.0 - tail))
}
