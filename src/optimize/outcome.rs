//! What an optimization reports, shared by the quadratic loop ([`super::refine`]) and the
//! Kriging one ([`super::ego`]): samples, candidates, rounds and the outcome.

use serde::{Deserialize, Serialize};

use super::kriging::KrigingQuality;
use super::pareto::ParetoPoint;
use super::robust::Estimate;
use super::surrogate::{FitQuality, Quadratic};
use super::OptimizeSpec;
use crate::campbell::ResonanceMargin;

/// The true model: designs to their metric (None for a run that did not complete or is
/// unstable). The caller may run them in parallel.
pub type TrueModel<'a> = dyn FnMut(&[crate::model::GearboxParams]) -> Vec<Option<f64>> + 'a;

/// A design point (scaled) and its true metric.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    #[serde(with = "crate::util::json_float::vec")]
    pub u: Vec<f64>,
    #[serde(with = "crate::util::json_float")]
    pub y: f64,
}

/// One candidate, predicted and (when simulated) true.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CandidateReport {
    pub round: usize,
    /// Rank by predicted value in its round, 1 = best.
    pub rank: usize,
    pub u: Vec<f64>,
    /// Design values, physical units, in variable order.
    pub values: Vec<f64>,
    /// The discrete variables' levels (`28/70`, `contact_length`), in their order.
    pub levels: Vec<String>,
    /// The linear cost of a Pareto search (`objectives`), and the cap it was proposed under.
    pub cost: Option<f64>,
    pub cap: Option<f64>,
    /// Under tolerances: the metric's quantile (the true value) with its interval, and
    /// P[margin < resonance_margin] with its interval.
    pub estimate: Option<Estimate>,
    pub violation: Option<Estimate>,
    pub predicted: f64,
    /// The true metric (None: not simulated, or the run did not complete).
    pub true_value: Option<f64>,
    /// |predicted - true| / |true|.
    pub relative_error: Option<f64>,
    pub natural_hz: Vec<f64>,
    /// Band index of each mode (`None`: not critical, free).
    pub band_of_mode: Vec<Option<usize>>,
    pub margin: ResonanceMargin,
}

impl CandidateReport {
    /// The report of a candidate at scaled point `u` with natural frequencies `natural_hz`,
    /// its prediction (metric units) and its truth; `rank` is 0-based. No band assignment
    /// (the quadratic loop sets its own).
    pub fn new(
        spec: &OptimizeSpec,
        (round, rank): (usize, usize),
        u: &[f64],
        natural_hz: &[f64],
        predicted: f64,
        truth: Option<f64>,
    ) -> CandidateReport {
        CandidateReport {
            round,
            rank: rank + 1,
            values: spec
                .variables
                .iter()
                .zip(u)
                .map(|(v, x)| v.physical(*x))
                .collect(),
            levels: spec.level_labels(u),
            cost: spec.costs.first().map(|c| c.at(spec, u)),
            cap: None,
            estimate: None,
            violation: None,
            u: u.to_vec(),
            predicted,
            true_value: truth,
            relative_error: truth.map(|t| (predicted - t).abs() / t.abs()),
            margin: spec.margin_at(u, natural_hz),
            natural_hz: natural_hz.to_vec(),
            band_of_mode: Vec::new(),
        }
    }
}

/// One round of the loop.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RoundReport {
    pub round: usize,
    /// The box searched, scaled units.
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    pub fit: FitQuality,
    /// The fitted surrogate, over the scaled variables, of the transformed metric (the fit
    /// quality is in the same units).
    pub surrogate: Quadratic,
    /// Smallest Hessian eigenvalue of the fit (negative: not convex).
    pub min_curvature: Option<f64>,
    /// The fit was not convex and its convex part was minimised instead.
    pub convexified: bool,
    /// Band assignments examined and candidates found.
    pub pieces: usize,
    pub found: usize,
    pub candidates: Vec<CandidateReport>,
    /// New samples drawn for the next round.
    pub new_samples: usize,
    /// Best candidate's prediction agreed with the truth within the tolerance.
    pub agreed: bool,
}

/// The loop's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outcome {
    /// The quadratic loop's rounds (empty for Kriging).
    pub rounds: Vec<RoundReport>,
    /// The Kriging loop's rounds (empty for the quadratic one).
    pub kriging_rounds: Vec<KrigingRound>,
    /// Why the loop stopped early: the Kriging loop's reason, or the quadratic loop's
    /// `NoFeasibleDesign` when a round found no feasible candidate (`None` when it ran its
    /// rounds or converged).
    pub stop: Option<StopReason>,
    /// The recommended design: the simulated candidate of the last round with the lowest true
    /// metric.
    pub best: Option<CandidateReport>,
    pub converged: bool,
    /// Resonance-free frequency bands used, Hz.
    pub bands: Vec<[f64; 2]>,
    /// True evaluations made (candidates and refinement samples).
    pub evaluations: usize,
    /// Every sample with a true value at the end (the study's and the loop's).
    pub samples: Vec<Sample>,
    /// With `objectives`: the Pareto front of the evaluated feasible designs, by ascending
    /// cost, its knee marked (the recommendation `best`).
    pub front: Vec<ParetoPoint>,
}

impl Outcome {
    /// Every candidate of every round, quadratic or Kriging, in round order.
    pub fn candidates(&self) -> Vec<&CandidateReport> {
        self.rounds
            .iter()
            .flat_map(|r| r.candidates.iter())
            .chain(self.kriging_rounds.iter().flat_map(|r| r.proposals.iter()))
            .collect()
    }

    /// Rounds run, of either loop.
    pub fn round_count(&self) -> usize {
        self.rounds.len() + self.kriging_rounds.len()
    }
}

/// Why the loop stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// `max_evaluations` true evaluations were made.
    Budget,
    /// The largest expected improvement of a feasible design fell below `ei_tolerance`
    /// times the spread of the fitted values, in two rounds in a row.
    NoExpectedImprovement,
    /// No candidate design met the box, the budgets and the resonance margin.
    NoFeasibleDesign,
}

impl StopReason {
    /// What it means, for a report.
    pub fn describe(self) -> &'static str {
        match self {
            StopReason::Budget => "max_evaluations reached while improvement was still expected",
            StopReason::NoExpectedImprovement => {
                "no feasible design expected to improve by more than ei_tolerance"
            }
            StopReason::NoFeasibleDesign => "no feasible candidate left",
        }
    }
}

/// One round of the Kriging loop, with its proposals: as reported ([`CandidateReport`]) or
/// as the loop's saved state records them ([`super::ego::Proposal`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KrigingRound<P = CandidateReport> {
    pub round: usize,
    /// The fit's cross-validated quality, on the transformed metric (None: the robust
    /// start, which evaluates study designs under the tolerances before any fit).
    pub fit: Option<KrigingQuality>,
    /// The correlation parameters were estimated this round (else held from the last
    /// estimate, every few rounds).
    pub theta_estimated: bool,
    /// Best true value of a feasible design before the round, metric units (NaN before
    /// any).
    #[serde(with = "crate::util::json_float")]
    pub best_before: f64,
    /// The largest expected improvement of the round's first proposal, relative to the
    /// spread of the fitted values (NaN in a round without a fit).
    #[serde(with = "crate::util::json_float")]
    pub max_expected_improvement: f64,
    /// Feasible candidates the search found.
    pub feasible_candidates: usize,
    pub proposals: Vec<P>,
}

impl<P> KrigingRound<P> {
    /// The same round with each proposal (and its 0-based rank) mapped.
    pub(crate) fn with_proposals<Q>(&self, mut f: impl FnMut(usize, &P) -> Q) -> KrigingRound<Q> {
        KrigingRound {
            round: self.round,
            fit: self.fit.clone(),
            theta_estimated: self.theta_estimated,
            best_before: self.best_before,
            max_expected_improvement: self.max_expected_improvement,
            feasible_candidates: self.feasible_candidates,
            proposals: self
                .proposals
                .iter()
                .enumerate()
                .map(|(rank, p)| f(rank, p))
                .collect(),
        }
    }
}
