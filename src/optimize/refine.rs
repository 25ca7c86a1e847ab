//! The closed loop: fit the surrogate to the samples in the current box, minimise it over the
//! resonance-free pieces, evaluate the best candidates with the true model, and, until
//! prediction and truth agree, shrink the box around the best one and sample it afresh.

use super::outcome::{CandidateReport, Outcome, RoundReport, Sample, StopReason, TrueModel};
use super::search::{search, Candidate, FrequencyModel, ResonanceFree, SearchError};
use super::surrogate::{coefficient_count, fit_quadratic, fit_quality, FitError, FitQuality};
use super::{Convexity, OptimizeSpec, Quadratic};
use crate::campbell::resonance_free_bands;
use crate::util::error_kind::ErrorKind;
use crate::util::sampling::latin_hypercube;

/// Fits use at least this many times the coefficient count of points (the nearest samples
/// to the box centre make up the number when the box holds too few).
const MIN_POINTS_PER_COEFFICIENT: usize = 2;
/// Samples on the box boundary (scaled units) count as inside.
const BOX_SLACK: f64 = 1e-9;

/// Why an optimization cannot proceed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OptimizeError {
    #[error("round {round}: {source}")]
    Fit { round: usize, source: FitError },
    #[error("round {round}: {source}")]
    Search { round: usize, source: SearchError },
    #[error("round {round}: the metric value {value} has no logarithm; set `transform = \"none\"` in [optimize]")]
    Transform { round: usize, value: f64 },
    #[error("{0}")]
    Kriging(crate::optimize::kriging::KrigingError),
    #[error("{0} need surrogate = \"kriging\": the quadratic path is continuous, single-objective and nominal")]
    NeedsKriging(&'static str),
}

impl OptimizeError {
    /// A fit or search that failed, or no feasible design, found no answer; a setting the
    /// quadratic path cannot take is the request's.
    pub fn kind(&self) -> ErrorKind {
        match self {
            OptimizeError::Kriging(e) => e.kind(),
            OptimizeError::Transform { .. } | OptimizeError::NeedsKriging(_) => ErrorKind::BadInput,
            _ => ErrorKind::NoAnswer,
        }
    }
}

/// Runs the loop. `evaluate` maps scaled points to their true metric (None for a run that did
/// not complete or is unstable); the caller may run them in parallel. `seed` fixes the
/// refinement samples and the cross-validation folds.
pub(crate) fn optimize_quadratic(
    spec: &OptimizeSpec,
    mut samples: Vec<Sample>,
    freq: &FrequencyModel,
    evaluate: &mut TrueModel,
    seed: u64,
) -> Result<Outcome, OptimizeError> {
    let d = spec.variables.len();
    let r = &spec.resonance;
    let bands = resonance_free_bands(&r.excitations, r.range, r.margin, f64::INFINITY);
    let linear = spec.scaled_constraints();
    let mut trust = TrustBox::unit(d);
    let (mut rounds, mut evaluations, mut best, mut converged) = (Vec::new(), 0, None, false);
    let mut stop = None;
    for round in 1..=spec.max_rounds {
        let fit = fit_round(spec, &samples, &trust, round, seed)?;
        let inside: Vec<Vec<f64>> = fit
            .u
            .iter()
            .filter(|p| trust.contains(p))
            .cloned()
            .collect();
        let found = search(
            &fit.objective,
            &trust.lower,
            &trust.upper,
            &linear,
            &ResonanceFree {
                bands: &bands,
                critical: &r.critical_modes,
            },
            &inside,
            freq,
        )
        .map_err(|source| OptimizeError::Search { round, source })?;
        if found.candidates.is_empty() {
            // Nothing feasible left to propose: the loop ends with what it has (nothing in
            // round 1), and the answer says so, as the Kriging loop's does.
            stop = Some(StopReason::NoFeasibleDesign);
            break;
        }
        let chosen: Vec<_> = found.candidates.iter().take(spec.candidates).collect();
        let truth = evaluate(&chosen.iter().map(|c| spec.design(&c.u)).collect::<Vec<_>>());
        evaluations += chosen.len();
        let mut reports = Vec::new();
        for (rank, (c, t)) in chosen.iter().zip(&truth).enumerate() {
            if let Some(t) = t {
                samples.push(Sample {
                    u: c.u.clone(),
                    y: *t,
                });
            }
            reports.push(candidate_report(spec, &fit.model, round, rank, c, *t));
        }
        let round_best = reports
            .iter()
            .filter(|r| r.true_value.is_some())
            .min_by(|a, b| a.true_value.unwrap().total_cmp(&b.true_value.unwrap()))
            .cloned();
        let agreed = round_best
            .as_ref()
            .is_some_and(|b| b.relative_error.is_some_and(|e| e <= spec.tolerance));
        let mut new_samples = 0;
        if !agreed && round < spec.max_rounds {
            // Shrink the box around the best candidate (or its centre) and resample it.
            let centre = round_best
                .as_ref()
                .map_or_else(|| trust.centre(), |b| b.u.clone());
            trust.shrink_around(&centre, spec.shrink);
            let fresh = trust.latin_hypercube(spec.refine_samples as u64, seed ^ round as u64);
            let truth = evaluate(&fresh.iter().map(|u| spec.design(u)).collect::<Vec<_>>());
            evaluations += fresh.len();
            for (u, t) in fresh.into_iter().zip(truth) {
                if let Some(y) = t {
                    samples.push(Sample { u, y });
                    new_samples += 1;
                }
            }
        }
        rounds.push(RoundReport {
            round,
            lower: trust.lower.clone(),
            upper: trust.upper.clone(),
            fit: fit.quality,
            surrogate: fit.model,
            min_curvature: fit.min_curvature,
            convexified: fit.convexified,
            pieces: found.pieces,
            found: found.candidates.len(),
            candidates: reports,
            new_samples,
            agreed,
        });
        best = round_best;
        if agreed {
            converged = true;
            break;
        }
    }
    Ok(Outcome {
        rounds,
        kriging_rounds: Vec::new(),
        stop,
        best,
        converged,
        bands,
        evaluations,
        samples,
        front: Vec::new(),
    })
}

/// One round's surrogate: the fit, its quality, and the convex objective searched.
struct RoundFit {
    /// The fitted points' scaled coordinates.
    u: Vec<Vec<f64>>,
    model: Quadratic,
    objective: Quadratic,
    quality: FitQuality,
    min_curvature: Option<f64>,
    convexified: bool,
}

/// Fits the quadratic to the points nearest the trust box, on the transformed scale.
fn fit_round(
    spec: &OptimizeSpec,
    samples: &[Sample],
    trust: &TrustBox,
    round: usize,
    seed: u64,
) -> Result<RoundFit, OptimizeError> {
    let d = spec.variables.len();
    let points = points_for_fit(samples, &trust.lower, &trust.upper, coefficient_count(d));
    let u: Vec<Vec<f64>> = points.iter().map(|s| s.u.clone()).collect();
    let y: Vec<f64> = points.iter().map(|s| spec.transform.forward(s.y)).collect();
    if let Some(bad) = y.iter().position(|v| !v.is_finite()) {
        return Err(OptimizeError::Transform {
            round,
            value: points[bad].y,
        });
    }
    let fit_err = |source| OptimizeError::Fit { round, source };
    let model = fit_quadratic(&u, &y, spec.convexity).map_err(fit_err)?;
    let folds = spec.folds.min(u.len()).max(2);
    let quality = fit_quality(&model, &u, &y, spec.convexity, folds, seed).map_err(fit_err)?;
    let min_curvature = model.min_curvature();
    let convexified = spec.convexity == Convexity::Free && min_curvature.is_none_or(|c| c < 0.0);
    let objective = if convexified {
        model.convexified().unwrap_or_else(|| model.clone())
    } else {
        model.clone()
    };
    Ok(RoundFit {
        u,
        model,
        objective,
        quality,
        min_curvature,
        convexified,
    })
}

/// A candidate with its prediction, truth and resonance margin.
fn candidate_report(
    spec: &OptimizeSpec,
    model: &Quadratic,
    round: usize,
    rank: usize,
    c: &Candidate,
    truth: Option<f64>,
) -> CandidateReport {
    // The surrogate's own value, not its convexified part's, in metric units.
    let predicted = spec.transform.inverse(model.eval(&c.u));
    let mut report =
        CandidateReport::new(spec, (round, rank), &c.u, &c.natural_hz, predicted, truth);
    report.band_of_mode = c.band_of_mode.clone();
    report
}

/// The box of scaled coordinates a round searches and resamples, inside [-1, 1]^d.
struct TrustBox {
    lower: Vec<f64>,
    upper: Vec<f64>,
}

impl TrustBox {
    fn unit(d: usize) -> TrustBox {
        TrustBox {
            lower: vec![-1.0; d],
            upper: vec![1.0; d],
        }
    }

    fn contains(&self, u: &[f64]) -> bool {
        in_box(u, &self.lower, &self.upper)
    }

    fn centre(&self) -> Vec<f64> {
        self.lower
            .iter()
            .zip(&self.upper)
            .map(|(l, u)| 0.5 * (l + u))
            .collect()
    }

    /// `shrink` times the width, centred on `centre`, kept inside the domain at full width.
    fn shrink_around(&mut self, centre: &[f64], shrink: f64) {
        for ((lower, upper), c) in self.lower.iter_mut().zip(&mut self.upper).zip(centre) {
            let half = 0.5 * shrink * (*upper - *lower);
            let lo = (c - half).max(-1.0);
            let hi = (c + half).min(1.0);
            // Keep the width when the box meets a face of the domain.
            *lower = if hi - lo < 2.0 * half {
                (hi - 2.0 * half).max(-1.0)
            } else {
                lo
            };
            *upper = (*lower + 2.0 * half).min(1.0);
        }
    }

    /// `n` Latin hypercube points in the box.
    fn latin_hypercube(&self, n: u64, seed: u64) -> Vec<Vec<f64>> {
        (0..n)
            .map(|i| {
                (0..self.lower.len())
                    .map(|j| {
                        let s = latin_hypercube(i, n, j as u64, seed);
                        self.lower[j] + s * (self.upper[j] - self.lower[j])
                    })
                    .collect()
            })
            .collect()
    }
}

fn in_box(u: &[f64], lower: &[f64], upper: &[f64]) -> bool {
    u.iter()
        .zip(lower.iter().zip(upper))
        .all(|(x, (lo, hi))| *x >= lo - BOX_SLACK && *x <= hi + BOX_SLACK)
}

/// The samples in the box, topped up with the nearest ones outside it.
fn points_for_fit(
    samples: &[Sample],
    lower: &[f64],
    upper: &[f64],
    coefficients: usize,
) -> Vec<Sample> {
    let need = MIN_POINTS_PER_COEFFICIENT * coefficients;
    let mut inside: Vec<Sample> = samples
        .iter()
        .filter(|s| in_box(&s.u, lower, upper))
        .cloned()
        .collect();
    if inside.len() < need {
        let centre: Vec<f64> = lower
            .iter()
            .zip(upper)
            .map(|(a, b)| 0.5 * (a + b))
            .collect();
        let mut outside: Vec<&Sample> = samples
            .iter()
            .filter(|s| !in_box(&s.u, lower, upper))
            .collect();
        let dist = |s: &Sample| {
            s.u.iter()
                .zip(&centre)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        };
        outside.sort_by(|a, b| dist(a).total_cmp(&dist(b)));
        inside.extend(outside.into_iter().take(need - inside.len()).cloned());
    }
    inside
}
