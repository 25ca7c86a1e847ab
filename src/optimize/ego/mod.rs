//! Constrained efficient global optimization (EGO) on a Kriging surrogate, as an ask/tell
//! state machine. Each round fits Kriging to every true value so far, proposes a batch of
//! designs that maximise the expected improvement over the feasible set ([`ask`]), and
//! takes their true values ([`tell`]). The feasible set is the box (discrete variables on
//! their levels), the linear budgets and the critical resonance margin, the last exactly
//! from the modal model (cheap, and non-smooth, so it is not modelled); under tolerances it
//! is the probability of missing the margin. A batch of q comes from the Kriging believer
//! (Ginsbourger, Le Riche and Carraro, in Computational Intelligence in Expensive
//! Optimization Problems, 2010). The state is plain data: saved after a round and read back,
//! the loop goes on exactly as if it had not stopped.
//!
//! [`ask`]: KrigingState::ask
//! [`tell`]: KrigingState::tell

mod believer;
mod pool;
mod record;

use serde::{Deserialize, Serialize};

use super::kriging::{Kriging, KrigingError};
use super::outcome::{CandidateReport, Outcome, Sample, StopReason, TrueModel};
use super::pareto::{self, ParetoPoint};
use super::search::FrequencyModel;
use super::OptimizeSpec;
use crate::campbell::resonance_free_bands;
use crate::model::GearboxParams;
use crate::util::interrupt;
use believer::Believer;
use pool::{candidate_pool, far_from, FeasibleSet};
pub use record::{Known, Proposal, RoundRecord};

/// The correlation parameters are estimated by maximum likelihood in round 1 and every this
/// many rounds after; in between they are held (a fit with them held costs one Cholesky
/// factorisation instead of a likelihood optimization: 0.02 s against 1.5 s at 300 points).
const THETA_REFIT_EVERY: usize = 5;
/// Cross-validation folds of each round's quality.
const QUALITY_FOLDS: usize = 5;
/// Most points a Kriging fit takes (O(n^3) per likelihood evaluation): the best by true
/// value, then an even stride through the rest.
const MAX_FIT_POINTS: usize = 300;
/// Under tolerances, the loop starts from at most this many study designs per design
/// coordinate, each evaluated under the tolerances (the study's own runs are nominal).
const ROBUST_START_PER_DIMENSION: usize = 10;
/// A restored design may sit this far outside the scaled box [-1, 1] (rounding in JSON).
const BOX_SLACK: f64 = 1e-9;

/// The loop's whole state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KrigingState {
    pub seed: u64,
    pub known: Vec<Known>,
    /// Proposals whose run failed (imputed at the worst value in every fit).
    pub failed: Vec<Vec<f64>>,
    pub rounds: Vec<RoundRecord>,
    /// The round asked and not yet told.
    pub pending: Option<RoundRecord>,
    pub evaluations: usize,
    pub theta: Option<Vec<f64>>,
    pub previous_low: bool,
    pub stop: Option<StopReason>,
}

/// What the loop wants next.
#[derive(Debug, Clone, PartialEq)]
pub enum Ask {
    /// These scaled design points' true values ([`KrigingState::tell`] in this order).
    Evaluate(Vec<Vec<f64>>),
    Stopped(StopReason),
}

impl KrigingState {
    /// The state before round 1, from the study's usable runs; under tolerances the study
    /// designs are asked again first, scattered.
    pub fn start(
        spec: &OptimizeSpec,
        samples: Vec<Sample>,
        freq: &FrequencyModel,
        seed: u64,
    ) -> Result<KrigingState, KrigingError> {
        if let Some(bad) = samples
            .iter()
            .find(|s| !spec.transform.forward(s.y).is_finite())
        {
            return Err(KrigingError::Transform { value: bad.y });
        }
        let mut state = KrigingState {
            seed,
            known: Vec::new(),
            failed: Vec::new(),
            rounds: Vec::new(),
            pending: None,
            evaluations: 0,
            theta: None,
            previous_low: false,
            stop: None,
        };
        let set = FeasibleSet::new(spec, freq);
        if spec.tolerances.is_some() {
            let count = (ROBUST_START_PER_DIMENSION * spec.dimension()).min(samples.len());
            let stride = samples.len() as f64 / count.max(1) as f64;
            let proposals = (0..count)
                .map(|k| &samples[(k as f64 * stride) as usize])
                .filter_map(|s| {
                    let a = set.assess(&s.u)?;
                    Some(Proposal {
                        u: s.u.clone(),
                        natural_hz: a.natural_hz,
                        mean: f64::NAN,
                        cap: None,
                        feasible: a.feasible,
                        violation: a.violation,
                        truth: None,
                        estimate: None,
                    })
                })
                .collect();
            state.pending = Some(RoundRecord {
                round: 0,
                fit: None,
                theta_estimated: false,
                best_before: f64::NAN,
                max_expected_improvement: f64::NAN,
                feasible_candidates: 0,
                proposals,
            });
        } else {
            for s in samples {
                let feasible = set.assess(&s.u).is_some_and(|a| a.feasible);
                state.known.push(Known {
                    sample: s,
                    round: 0,
                    feasible,
                    estimate: None,
                    violation: None,
                });
            }
        }
        Ok(state)
    }

    /// A loop restored under `spec` goes on where its own stop no longer holds: one that
    /// stopped at its budget while `spec` allows more evaluations, or for want of expected
    /// improvement (asked again, it decides that afresh under `spec`'s tolerance, at the cost
    /// of one fit). A loop with nothing feasible stays stopped.
    fn reopen(&mut self, spec: &OptimizeSpec) {
        match self.stop {
            Some(StopReason::Budget) if self.evaluations < spec.kriging.max_evaluations => {
                self.stop = None;
            }
            Some(StopReason::NoExpectedImprovement) => {
                self.stop = None;
                // The last round was low: it counts as the first of the two in a row.
                self.previous_low = true;
            }
            _ => {}
        }
    }

    /// Checks a state restored from a file against `spec`: every point of the right
    /// dimension inside the box ([-1, 1] scaled), every value finite and one the transform
    /// takes; the feasibility of each known design is decided again, so a state edited by
    /// hand cannot recommend a design outside the box or the margin.
    /// A loop read back from a saved state, made ready to go on under `spec`: checked
    /// ([`Self::check_restored`]), then reopened where its stop no longer holds
    /// ([`Self::reopen`]). Every reader of a saved state (`--resume`, `--ask`, `--tell`,
    /// `Optimizer.from_state`) restores it this way.
    pub(crate) fn restore(
        &mut self,
        spec: &OptimizeSpec,
        freq: &FrequencyModel,
    ) -> Result<(), String> {
        self.check_restored(spec, freq)?;
        self.reopen(spec);
        Ok(())
    }

    fn check_restored(&mut self, spec: &OptimizeSpec, freq: &FrequencyModel) -> Result<(), String> {
        let d = spec.dimension();
        let inside = |u: &[f64]| u.len() == d && u.iter().all(|x| x.abs() <= 1.0 + BOX_SLACK);
        let pending = self
            .pending
            .iter()
            .flat_map(|p| p.proposals.iter().map(|x| &x.u));
        let points = self
            .known
            .iter()
            .map(|k| &k.sample.u)
            .chain(&self.failed)
            .chain(pending);
        for u in points {
            if !inside(u) {
                return Err(format!(
                    "it holds the design {u:?}, outside the study's box (or of another dimension than its {d} variables)"
                ));
            }
        }
        if let Some(k) = self
            .known
            .iter()
            .find(|k| !spec.transform.forward(k.sample.y).is_finite())
        {
            return Err(format!(
                "it holds the value {} for a design, which the metric cannot take",
                k.sample.y
            ));
        }
        if spec.tolerances.is_none() {
            let set = FeasibleSet::new(spec, freq);
            for k in &mut self.known {
                k.feasible = set.assess(&k.sample.u).is_some_and(|a| a.feasible);
            }
        }
        Ok(())
    }

    /// The next points to evaluate, or why the loop has stopped. Asking again before
    /// telling gives the same points.
    pub fn ask(&mut self, spec: &OptimizeSpec, freq: &FrequencyModel) -> Result<Ask, KrigingError> {
        if let Some(stop) = self.stop {
            return Ok(Ask::Stopped(stop));
        }
        if let Some(p) = &self.pending {
            return Ok(Ask::Evaluate(
                p.proposals.iter().map(|x| x.u.clone()).collect(),
            ));
        }
        match self.next_round(spec, freq)? {
            Ok(record) => {
                let points = record.proposals.iter().map(|x| x.u.clone()).collect();
                self.pending = Some(record);
                Ok(Ask::Evaluate(points))
            }
            Err(stop) => {
                self.stop = Some(stop);
                Ok(Ask::Stopped(stop))
            }
        }
    }

    /// The designs to run for the points asked: one each, or under tolerances each one's
    /// scenarios, in order.
    pub fn designs(spec: &OptimizeSpec, points: &[Vec<f64>]) -> Vec<GearboxParams> {
        points
            .iter()
            .flat_map(|u| match &spec.tolerances {
                None => vec![spec.design(u)],
                Some(t) => t.scenarios(&spec.design(u)),
            })
            .collect()
    }

    /// The true values of the designs of the pending round ([`Self::designs`], in order).
    pub fn tell(
        &mut self,
        spec: &OptimizeSpec,
        values: &[Option<f64>],
    ) -> Result<(), KrigingError> {
        let mut record = self.pending.take().ok_or(KrigingError::NothingAsked)?;
        let per = spec.tolerances.as_ref().map_or(1, |t| t.samples);
        if values.len() != record.proposals.len() * per {
            let expected = record.proposals.len() * per;
            self.pending = Some(record);
            return Err(KrigingError::WrongCount {
                expected,
                got: values.len(),
            });
        }
        for (p, chunk) in record.proposals.iter_mut().zip(values.chunks(per)) {
            let (truth, estimate) = match &spec.tolerances {
                None => (chunk[0], None),
                Some(t) => {
                    let e = t.quantile_of(chunk);
                    (Some(e.value).filter(|v| v.is_finite()), Some(e))
                }
            };
            // A value the transform cannot take is a failure to the fit, not a datum
            // dropped silently: it is imputed like one and kept out of `known`.
            let usable = truth.filter(|y| spec.transform.forward(*y).is_finite());
            p.truth = truth;
            p.estimate = estimate;
            match usable {
                Some(y) => self.known.push(Known {
                    sample: Sample { u: p.u.clone(), y },
                    round: record.round,
                    feasible: p.feasible,
                    estimate,
                    violation: p.violation,
                }),
                None => self.failed.push(p.u.clone()),
            }
        }
        self.evaluations += record.proposals.len();
        self.rounds.push(record);
        Ok(())
    }

    /// Runs the loop to its end: ask, evaluate, tell, and `after_round` (e.g. to save the
    /// state) after every round. On the user's request to stop (`util::interrupt`) it ends
    /// with [`KrigingError::Interrupted`] before telling the round that was running.
    pub fn run(
        &mut self,
        spec: &OptimizeSpec,
        freq: &FrequencyModel,
        evaluate: &mut TrueModel,
        after_round: &mut dyn FnMut(&KrigingState),
    ) -> Result<StopReason, KrigingError> {
        loop {
            match self.ask(spec, freq)? {
                Ask::Stopped(stop) => {
                    after_round(self);
                    return Ok(stop);
                }
                Ask::Evaluate(points) => {
                    let values = evaluate(&Self::designs(spec, &points));
                    // Values from runs the user's request cut short are not the designs'.
                    if interrupt::requested() {
                        return Err(KrigingError::Interrupted);
                    }
                    self.tell(spec, &values)?;
                    after_round(self);
                }
            }
        }
    }

    /// Fits, searches and proposes the next round, or says why there is none.
    fn next_round(
        &mut self,
        spec: &OptimizeSpec,
        freq: &FrequencyModel,
    ) -> Result<Result<RoundRecord, StopReason>, KrigingError> {
        let settings = &spec.kriging;
        let round = self.rounds.iter().filter(|r| r.round > 0).count() + 1;
        let left = settings.max_evaluations.saturating_sub(self.evaluations);
        if left == 0 {
            return Ok(Err(StopReason::Budget));
        }
        let Some(best) = self.best_feasible() else {
            return Ok(Err(StopReason::NoFeasibleDesign));
        };
        let set = FeasibleSet::new(spec, freq);
        let (fit_u, fit_z) = self.fit_points(spec);
        let held = self
            .theta
            .as_deref()
            .filter(|_| !(round - 1).is_multiple_of(THETA_REFIT_EVERY));
        let theta_estimated = held.is_none();
        let model = Kriging::fit(&fit_u, &fit_z, held)?;
        self.theta = Some(model.theta.clone());
        let quality = model.quality(&fit_u, &fit_z, QUALITY_FOLDS);
        let spread = fit_z.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - fit_z.iter().copied().fold(f64::INFINITY, f64::min);
        let seen: Vec<Vec<f64>> = self
            .known
            .iter()
            .map(|k| k.sample.u.clone())
            .chain(self.failed.iter().cloned())
            .collect();
        let pool: Vec<_> = candidate_pool(&self.best_centres(), spec, self.seed, round)
            .into_iter()
            .filter(|u| far_from(u, &seen))
            .filter_map(|u| set.check(&u))
            .collect();
        let feasible_candidates = pool.len();
        let q = settings.batch.min(left);
        let believer = Believer::new(spec, model, fit_u, fit_z);
        let targets = self.targets(spec, q, round);
        let (proposals, first_ei) = believer.propose(&set, pool, &targets);
        let relative_ei = first_ei / spread.max(f64::MIN_POSITIVE);
        let record = RoundRecord {
            round,
            fit: Some(quality),
            theta_estimated,
            best_before: self.known[best].sample.y,
            max_expected_improvement: relative_ei,
            feasible_candidates,
            proposals,
        };
        if record.proposals.is_empty() {
            self.rounds.push(record);
            return Ok(Err(StopReason::NoFeasibleDesign));
        }
        // One low round may be a pool that missed an unexplored basin: its proposals are
        // run and a fresh pool is drawn; two in a row end the loop.
        let low = relative_ei < settings.ei_tolerance;
        if low && self.previous_low {
            self.rounds.push(record);
            return Ok(Err(StopReason::NoExpectedImprovement));
        }
        self.previous_low = low;
        Ok(Ok(record))
    }

    /// What each proposal of a batch of `q` improves on: the best feasible value (fitted
    /// scale), and with `objectives` a cap on the cost (the best then under that cap).
    fn targets(&self, spec: &OptimizeSpec, q: usize, round: usize) -> Vec<(f64, Option<f64>)> {
        let feasible = self.known.iter().filter(|k| k.feasible);
        let z = |k: &Known| spec.transform.forward(k.sample.y);
        let Some(cost) = spec.costs.first() else {
            let best = feasible.map(z).fold(f64::INFINITY, f64::min);
            return vec![(best, None); q];
        };
        let points: Vec<(f64, f64)> = feasible
            .clone()
            .map(|k| (z(k), cost.at(spec, &k.sample.u)))
            .collect();
        let on_front = pareto::front(&points);
        let lo = points[on_front[0]].1;
        let hi = points[*on_front.last().expect("a feasible design")].1;
        let worst = points.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
        // Below the cheapest front point nothing is known: caps reach a little under it.
        // One proposal of each batch (every other round for batches of one) is uncapped,
        // to extend the front's low-metric end.
        let reach = 0.1 * (hi - lo).abs().max(lo.abs() * 1e-3);
        let capped = if q > 1 { q - 1 } else { round % 2 };
        let best_under = |cap: f64| {
            let best = points
                .iter()
                .filter(|p| p.1 <= cap)
                .map(|p| p.0)
                .fold(f64::INFINITY, f64::min);
            if best.is_finite() {
                best
            } else {
                worst
            }
        };
        let mut targets: Vec<(f64, Option<f64>)> = pareto::caps(lo - reach, hi, capped, round)
            .into_iter()
            .map(|cap| (best_under(cap), Some(cap)))
            .collect();
        targets.extend((capped..q).map(|_| (best_under(f64::INFINITY), None)));
        targets
    }

    /// The index of the feasible known design with the lowest true value.
    fn best_feasible(&self) -> Option<usize> {
        self.known
            .iter()
            .enumerate()
            .filter(|(_, k)| k.feasible && k.sample.y.is_finite())
            .min_by(|a, b| a.1.sample.y.total_cmp(&b.1.sample.y))
            .map(|(i, _)| i)
    }

    /// The best feasible known designs, best first, at most [`pool::LOCAL_CENTRES`].
    fn best_centres(&self) -> Vec<Vec<f64>> {
        let mut order: Vec<&Known> = self.known.iter().filter(|k| k.feasible).collect();
        order.sort_by(|a, b| a.sample.y.total_cmp(&b.sample.y));
        order
            .into_iter()
            .take(pool::LOCAL_CENTRES)
            .map(|k| k.sample.u.clone())
            .collect()
    }

    /// The fitted inputs and values: all when few, else the best half of
    /// [`MAX_FIT_POINTS`] and an even stride through the rest; failures imputed at the worst
    /// value, so the model expects nothing there and the search turns away.
    fn fit_points(&self, spec: &OptimizeSpec) -> (Vec<Vec<f64>>, Vec<f64>) {
        let mut order: Vec<&Sample> = self.known.iter().map(|k| &k.sample).collect();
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
        let mut u: Vec<Vec<f64>> = order.iter().map(|s| s.u.clone()).collect();
        let mut z: Vec<f64> = order.iter().map(|s| spec.transform.forward(s.y)).collect();
        let worst = z.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        for f in &self.failed {
            if far_from(f, &u) {
                u.push(f.clone());
                z.push(worst);
            }
        }
        (u.iter().map(|x| spec.features(x)).collect(), z)
    }

    /// The report: every round, the best feasible design (the front's knee with
    /// `objectives`) and the front.
    pub fn outcome(&self, spec: &OptimizeSpec, freq: &FrequencyModel) -> Outcome {
        let set = FeasibleSet::new(spec, freq);
        let report = |k: &Known, rank: usize| {
            let natural_hz = set
                .assess(&k.sample.u)
                .map(|a| a.natural_hz)
                .unwrap_or_default();
            let mut r = CandidateReport::new(
                spec,
                (k.round, rank),
                &k.sample.u,
                &natural_hz,
                k.sample.y,
                Some(k.sample.y),
            );
            r.estimate = k.estimate;
            r.violation = k.violation;
            r
        };
        let front = self.front(spec);
        let best = match front.iter().find(|p| p.knee) {
            Some(knee) => self.known.iter().find(|k| k.sample.u == knee.u),
            None => self.best_feasible().map(|i| &self.known[i]),
        }
        .map(|k| report(k, 0));
        let kriging_rounds = self
            .rounds
            .iter()
            .map(|r| {
                r.with_proposals(|rank, p| {
                    let predicted = spec.transform.inverse(p.mean);
                    let mut c = CandidateReport::new(
                        spec,
                        (r.round, rank),
                        &p.u,
                        &p.natural_hz,
                        predicted,
                        p.truth,
                    );
                    c.cap = p.cap;
                    c.estimate = p.estimate;
                    c.violation = p.violation;
                    c
                })
            })
            .collect();
        let stop = self.stop.unwrap_or(StopReason::Budget);
        let r = &spec.resonance;
        Outcome {
            rounds: Vec::new(),
            kriging_rounds,
            stop: Some(stop),
            converged: stop == StopReason::NoExpectedImprovement,
            best,
            bands: resonance_free_bands(&r.excitations, r.range, r.margin, f64::INFINITY),
            evaluations: self.evaluations,
            samples: self.known.iter().map(|k| k.sample.clone()).collect(),
            front,
        }
    }

    /// The Pareto front of the feasible known designs (empty without `objectives`).
    fn front(&self, spec: &OptimizeSpec) -> Vec<ParetoPoint> {
        let Some(cost) = spec.costs.first() else {
            return Vec::new();
        };
        let feasible: Vec<&Known> = self.known.iter().filter(|k| k.feasible).collect();
        let points: Vec<(f64, f64)> = feasible
            .iter()
            .map(|k| (k.sample.y, cost.at(spec, &k.sample.u)))
            .collect();
        let on_front = pareto::front(&points);
        let values: Vec<(f64, f64)> = on_front.iter().map(|&i| points[i]).collect();
        let knee = pareto::knee(&values);
        on_front
            .iter()
            .enumerate()
            .map(|(j, &i)| ParetoPoint {
                u: feasible[i].sample.u.clone(),
                metric: points[i].0,
                cost: points[i].1,
                knee: Some(j) == knee,
            })
            .collect()
    }
}

/// The whole loop from the study's samples (what `gearsweep optimize` runs without
/// `--ask`/`--tell`): `evaluate` gives true values (None for a run that did not complete
/// or is unstable), `seed` fixes the candidate pools.
pub fn optimize_kriging(
    spec: &OptimizeSpec,
    samples: Vec<Sample>,
    freq: &FrequencyModel,
    evaluate: &mut TrueModel,
    seed: u64,
) -> Result<Outcome, KrigingError> {
    let mut state = KrigingState::start(spec, samples, freq, seed)?;
    state.run(spec, freq, evaluate, &mut |_| {})?;
    Ok(state.outcome(spec, freq))
}
