//! Constrained efficient global optimisation (EGO) on a Kriging surrogate. Each round fits
//! Kriging to every true value so far, proposes a batch of designs that maximise the
//! expected improvement over the feasible set, and evaluates them with the true model. The
//! feasible set is the box, the linear budgets and the critical resonance margin, the last
//! exactly from the modal model (cheap, and non-smooth, so it is not modelled). A batch of q
//! comes from the Kriging believer: each proposal is added at its predicted value with the
//! correlation parameters held, and the next maximises the expected improvement of that
//! model (Ginsbourger, Le Riche and Carraro, in Computational Intelligence in Expensive
//! Optimization Problems, 2010). The loop stops on the evaluation budget, or when no feasible
//! design is expected to improve on the best by more than a tolerance.

use super::feasible::Constraints;
use super::kriging::{expected_improvement, Kriging, KrigingError};
use super::outcome::{CandidateReport, KrigingRound, Outcome, Sample, StopReason, TrueModel};
use super::search::FrequencyModel;
use super::OptimizeSpec;
use crate::campbell::resonance_free_bands;
use crate::util::sampling::{latin_hypercube, uniform};

/// Global candidates per proposal search (Latin hypercube over the box).
const GLOBAL_POOL: u64 = 1024;
/// Best feasible designs the search also looks around, and candidates around each.
const LOCAL_CENTRES: usize = 8;
const LOCAL_POOL: u64 = 96;
/// Half-widths (scaled units) of the local candidate boxes, cycled over the centres.
const LOCAL_WIDTHS: [f64; 3] = [0.2, 0.05, 0.01];
/// Pattern-search steps that polish each proposal's expected improvement.
const POLISH_STEPS: [f64; 4] = [0.02, 0.005, 0.001, 0.0002];
/// After a batch's first proposal, only this many candidates (the best by expected
/// improvement) are scored again: the believer's update lowers the improvement near the
/// proposals and leaves it nearly unchanged elsewhere.
const SHORTLIST: usize = 256;
/// Most moves of the polish at one step size.
const MAX_POLISH_MOVES: usize = 50;
/// Most points a Kriging fit takes (O(n^3) per likelihood evaluation): the best by true
/// value, then an even stride through the rest.
const MAX_FIT_POINTS: usize = 300;
/// The correlation parameters are estimated by maximum likelihood in round 1 and every this
/// many rounds after; in between they are held (a fit with them held costs one Cholesky
/// factorisation instead of a likelihood optimisation: 0.02 s against 1.5 s at 300 points).
const THETA_REFIT_EVERY: usize = 5;
/// Cross-validation folds of each round's quality.
const QUALITY_FOLDS: usize = 5;
/// Proposals closer than this (scaled, max norm) to a known point are not made.
const MIN_SEPARATION: f64 = 1e-6;

/// A feasible design: its point and natural frequencies.
struct Feasible {
    u: Vec<f64>,
    natural_hz: Vec<f64>,
}

/// The feasible set, with each design's natural frequencies from the modal model.
struct FeasibleSet<'a> {
    constraints: Constraints<'a>,
    freq: &'a FrequencyModel<'a>,
}

impl FeasibleSet<'_> {
    fn check(&self, u: &[f64]) -> Option<Feasible> {
        if !self.constraints.within_budgets(u) {
            return None;
        }
        let natural_hz = (self.freq)(u)?;
        self.constraints
            .clear_of_resonance(&natural_hz)
            .then(|| Feasible {
                u: u.to_vec(),
                natural_hz,
            })
    }
}

/// Runs the loop from the study's samples; `evaluate` gives true values (None for a run
/// that did not complete or is unstable), `seed` fixes the candidate pools.
pub fn optimise_kriging(
    spec: &OptimizeSpec,
    samples: Vec<Sample>,
    freq: &FrequencyModel,
    evaluate: &mut TrueModel,
    seed: u64,
) -> Result<Outcome, KrigingError> {
    let settings = &spec.kriging;
    let set = FeasibleSet {
        constraints: Constraints::of(spec),
        freq,
    };
    if let Some(bad) = samples
        .iter()
        .find(|s| !spec.transform.forward(s.y).is_finite())
    {
        return Err(KrigingError::Transform { value: bad.y });
    }
    // Every true value with the round that proposed it (0: the study's own samples).
    let mut known: Vec<(Sample, usize)> = samples.into_iter().map(|s| (s, 0)).collect();
    let mut failed: Vec<Vec<f64>> = Vec::new();
    let mut rounds = Vec::new();
    let mut evaluations = 0;
    let mut theta: Option<Vec<f64>> = None;
    let mut previous_low = false;
    let stop = loop {
        let round = rounds.len() + 1;
        let left = settings.max_evaluations.saturating_sub(evaluations);
        if left == 0 {
            break StopReason::Budget;
        }
        let Some(best) = best_feasible(&set, &known) else {
            break StopReason::NoFeasibleDesign;
        };
        let (mut fit_u, mut fit_z) = fit_points(spec, &known);
        impute_failures(&mut fit_u, &mut fit_z, &failed);
        let held = theta
            .as_deref()
            .filter(|_| !(round - 1).is_multiple_of(THETA_REFIT_EVERY));
        let theta_estimated = held.is_none();
        let model = Kriging::fit(&fit_u, &fit_z, held)?;
        theta = Some(model.theta.clone());
        let quality = model.quality(&fit_u, &fit_z, QUALITY_FOLDS);
        let spread = fit_z.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - fit_z.iter().copied().fold(f64::INFINITY, f64::min);
        let seen: Vec<Vec<f64>> = known
            .iter()
            .map(|(s, _)| s.u.clone())
            .chain(failed.iter().cloned())
            .collect();
        let pool: Vec<Feasible> = candidate_pool(&best_centres(&set, &known), spec, seed, round)
            .into_iter()
            .filter(|u| far_from(u, &seen))
            .filter_map(|u| set.check(&u))
            .collect();
        let feasible_candidates = pool.len();
        let z_best = spec.transform.forward(known[best].0.y);
        let q = settings.batch.min(left);
        let believer = Believer {
            model,
            u: fit_u,
            z: fit_z,
        };
        let (proposals, first_ei) = believer.propose(z_best, &set, pool, q);
        let relative_ei = first_ei / spread.max(f64::MIN_POSITIVE);
        let mut summary = KrigingRound {
            round,
            fit: quality,
            theta_estimated,
            best_before: known[best].0.y,
            max_expected_improvement: relative_ei,
            feasible_candidates,
            proposals: Vec::new(),
        };
        if proposals.is_empty() {
            rounds.push(summary);
            break StopReason::NoFeasibleDesign;
        }
        // One low round may be a pool that missed an unexplored basin: its proposals are
        // run and a fresh pool is drawn; two in a row end the loop.
        let low = relative_ei < settings.ei_tolerance;
        if low && previous_low {
            rounds.push(summary);
            break StopReason::NoExpectedImprovement;
        }
        previous_low = low;
        let points: Vec<Vec<f64>> = proposals.iter().map(|(p, _)| p.u.clone()).collect();
        let truth = evaluate(&points);
        evaluations += points.len();
        for (rank, ((p, mean), t)) in proposals.iter().zip(&truth).enumerate() {
            match t {
                // A value the transform cannot take is a failure to the fit, not a datum
                // dropped silently: it is imputed like one and kept out of `known`.
                Some(y) if !spec.transform.forward(*y).is_finite() => failed.push(p.u.clone()),
                Some(y) => known.push((
                    Sample {
                        u: p.u.clone(),
                        y: *y,
                    },
                    round,
                )),
                None => failed.push(p.u.clone()),
            }
            let predicted = spec.transform.inverse(*mean);
            let r = CandidateReport::new(spec, (round, rank), &p.u, &p.natural_hz, predicted, *t);
            summary.proposals.push(r);
        }
        rounds.push(summary);
    };
    let best = best_feasible(&set, &known).map(|i| {
        let (s, round) = &known[i];
        let f = set.check(&s.u).expect("feasible");
        CandidateReport::new(spec, (*round, 0), &s.u, &f.natural_hz, s.y, Some(s.y))
    });
    let r = &spec.resonance;
    Ok(Outcome {
        rounds: Vec::new(),
        kriging_rounds: rounds,
        stop: Some(stop),
        converged: stop == StopReason::NoExpectedImprovement,
        best,
        bands: resonance_free_bands(&r.excitations, r.range, r.margin, f64::INFINITY),
        evaluations,
        samples: known.into_iter().map(|(s, _)| s).collect(),
    })
}

/// The index of the feasible known design with the lowest true value.
fn best_feasible(set: &FeasibleSet, known: &[(Sample, usize)]) -> Option<usize> {
    known
        .iter()
        .enumerate()
        .filter(|(_, (s, _))| s.y.is_finite() && set.check(&s.u).is_some())
        .min_by(|a, b| a.1 .0.y.total_cmp(&b.1 .0.y))
        .map(|(i, _)| i)
}

/// The best feasible known designs, best first, at most [`LOCAL_CENTRES`].
fn best_centres(set: &FeasibleSet, known: &[(Sample, usize)]) -> Vec<Vec<f64>> {
    let mut order: Vec<&Sample> = known.iter().map(|(s, _)| s).collect();
    order.sort_by(|a, b| a.y.total_cmp(&b.y));
    order
        .into_iter()
        .filter(|s| set.check(&s.u).is_some())
        .take(LOCAL_CENTRES)
        .map(|s| s.u.clone())
        .collect()
}

/// The fitted points: all when few, else the best half of [`MAX_FIT_POINTS`] by true value
/// and an even stride through the rest; values on the transformed scale.
fn fit_points(spec: &OptimizeSpec, known: &[(Sample, usize)]) -> (Vec<Vec<f64>>, Vec<f64>) {
    let mut order: Vec<&Sample> = known
        .iter()
        .map(|(s, _)| s)
        .filter(|s| spec.transform.forward(s.y).is_finite())
        .collect();
    order.sort_by(|a, b| a.y.total_cmp(&b.y));
    if order.len() > MAX_FIT_POINTS {
        let half = MAX_FIT_POINTS / 2;
        let rest = &order[half..];
        let stride = rest.len() as f64 / (MAX_FIT_POINTS - half) as f64;
        let picked: Vec<&Sample> = (0..MAX_FIT_POINTS - half)
            .map(|k| rest[(k as f64 * stride) as usize])
            .collect();
        order.truncate(half);
        order.extend(picked);
    }
    (
        order.iter().map(|s| s.u.clone()).collect(),
        order.iter().map(|s| spec.transform.forward(s.y)).collect(),
    )
}

/// The loop's failed or unstable proposals enter the fit at the worst fitted value, so the
/// model expects nothing there and the search turns away (without them it would propose
/// the same region again and again).
fn impute_failures(u: &mut Vec<Vec<f64>>, z: &mut Vec<f64>, failed: &[Vec<f64>]) {
    let worst = z.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    for f in failed {
        if far_from(f, u) {
            u.push(f.clone());
            z.push(worst);
        }
    }
}

/// Candidates: a Latin hypercube over the box, and points around the best designs.
fn candidate_pool(
    centres: &[Vec<f64>],
    spec: &OptimizeSpec,
    seed: u64,
    round: usize,
) -> Vec<Vec<f64>> {
    let d = spec.variables.len();
    let round_seed = seed ^ (0x4547_4F00 + round as u64);
    let mut pool: Vec<Vec<f64>> = (0..GLOBAL_POOL)
        .map(|i| {
            (0..d)
                .map(|j| 2.0 * latin_hypercube(i, GLOBAL_POOL, j as u64, round_seed) - 1.0)
                .collect()
        })
        .collect();
    for (c, centre) in centres.iter().enumerate() {
        let width = LOCAL_WIDTHS[c % LOCAL_WIDTHS.len()];
        for i in 0..LOCAL_POOL {
            let index = c as u64 * LOCAL_POOL + i;
            pool.push(
                centre
                    .iter()
                    .enumerate()
                    .map(|(j, x)| {
                        let r = 2.0 * uniform(round_seed, j as u64 + 1, index) - 1.0;
                        (x + width * r).clamp(-1.0, 1.0)
                    })
                    .collect(),
            );
        }
    }
    pool
}

/// Whether `u` is at least [`MIN_SEPARATION`] from every point of `points`.
fn far_from(u: &[f64], points: &[Vec<f64>]) -> bool {
    points.iter().all(|p| {
        p.iter()
            .zip(u)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
            > MIN_SEPARATION
    })
}

/// The Kriging believer: the model, with its fitted points, grown by each proposal.
struct Believer {
    model: Kriging,
    u: Vec<Vec<f64>>,
    z: Vec<f64>,
}

impl Believer {
    /// Up to `q` proposals with their predicted (transformed) values, and the expected
    /// improvement of the first.
    fn propose(
        mut self,
        z_best: f64,
        set: &FeasibleSet,
        mut pool: Vec<Feasible>,
        q: usize,
    ) -> (Vec<(Feasible, f64)>, f64) {
        let mut out = Vec::new();
        let mut first_ei = 0.0;
        while out.len() < q && !pool.is_empty() {
            let points: Vec<Vec<f64>> = pool.iter().map(|c| c.u.clone()).collect();
            let ei: Vec<f64> = self
                .model
                .predict(&points)
                .into_iter()
                .map(|(m, s)| expected_improvement(z_best, m, s))
                .collect();
            let mut order: Vec<usize> = (0..ei.len()).collect();
            order.sort_by(|a, b| ei[*b].total_cmp(&ei[*a]));
            let Some(&k) = order.first() else { break };
            let top = ei[k];
            let mut ranked: Vec<Option<Feasible>> = pool.into_iter().map(Some).collect();
            let start = ranked[k].take().expect("present");
            pool = order
                .iter()
                .skip(1)
                .take(SHORTLIST)
                .filter_map(|&i| ranked[i].take())
                .collect();
            let (chosen, value) = self.polish(start, top, z_best, set);
            if out.is_empty() {
                first_ei = value;
            }
            let mean = self.model.predict(std::slice::from_ref(&chosen.u))[0].0;
            pool.retain(|c| far_from(&c.u, std::slice::from_ref(&chosen.u)));
            self.u.push(chosen.u.clone());
            self.z.push(mean);
            out.push((chosen, mean));
            if out.len() < q {
                match Kriging::fit(&self.u, &self.z, Some(&self.model.theta)) {
                    Ok(m) => self.model = m,
                    Err(_) => break,
                }
            }
        }
        (out, first_ei)
    }

    /// A compass search on the expected improvement from `start`, feasible steps only.
    fn polish(&self, start: Feasible, ei: f64, z_best: f64, set: &FeasibleSet) -> (Feasible, f64) {
        let (mut best, mut value) = (start, ei);
        for step in POLISH_STEPS {
            let mut moved = true;
            for _ in 0..MAX_POLISH_MOVES {
                if !moved {
                    break;
                }
                moved = false;
                for j in 0..best.u.len() {
                    for sign in [-1.0, 1.0] {
                        let mut u = best.u.clone();
                        u[j] += sign * step;
                        let Some(c) = set.check(&u) else { continue };
                        let (m, s) = self.model.predict(std::slice::from_ref(&c.u))[0];
                        let e = expected_improvement(z_best, m, s);
                        if e > value {
                            (best, value, moved) = (c, e, true);
                        }
                    }
                }
            }
        }
        (best, value)
    }
}
