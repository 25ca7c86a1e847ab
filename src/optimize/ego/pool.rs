//! The feasible set and the candidate designs the expected improvement is scored on.

use super::super::feasible::Constraints;
use super::super::robust::Estimate;
use super::super::search::FrequencyModel;
use super::super::OptimizeSpec;
use crate::util::sampling::{latin_hypercube, uniform};

/// Global candidates per proposal search (Latin hypercube over the box).
const GLOBAL_POOL: u64 = 1024;
/// Best feasible designs the search also looks around, and candidates around each.
pub const LOCAL_CENTRES: usize = 8;
const LOCAL_POOL: u64 = 96;
/// Half-widths (scaled units) of the local candidate boxes, cycled over the centres.
const LOCAL_WIDTHS: [f64; 3] = [0.2, 0.05, 0.01];
/// Chance that a local candidate moves a discrete variable one level (each way).
const LEVEL_MOVE: f64 = 1.0 / 6.0;
/// Proposals closer than this (scaled, max norm) to a known point are not made.
const MIN_SEPARATION: f64 = 1e-6;

/// A feasible candidate: its point, natural frequencies and (under tolerances) its
/// probability of missing the margin.
pub struct Feasible {
    pub u: Vec<f64>,
    pub natural_hz: Vec<f64>,
    pub violation: Option<Estimate>,
}

/// A design's standing against the constraints.
pub struct Assessment {
    pub natural_hz: Vec<f64>,
    pub violation: Option<Estimate>,
    pub feasible: bool,
}

/// The feasible set: box and budgets, then the resonance margin at the nominal design or,
/// under tolerances with `max_probability`, the probability of missing it.
pub struct FeasibleSet<'a> {
    spec: &'a OptimizeSpec,
    constraints: Constraints<'a>,
    freq: &'a FrequencyModel<'a>,
}

impl<'a> FeasibleSet<'a> {
    pub fn new(spec: &'a OptimizeSpec, freq: &'a FrequencyModel<'a>) -> FeasibleSet<'a> {
        FeasibleSet {
            spec,
            constraints: Constraints::of(spec),
            freq,
        }
    }

    /// How `u` stands (None: not physical, no modal analysis).
    pub(crate) fn assess(&self, u: &[f64]) -> Option<Assessment> {
        let natural_hz = (self.freq)(u)?;
        let in_budget = self.constraints.within_budgets(u);
        let nominal = self.constraints.clear_of_resonance(u, &natural_hz);
        let limit = self
            .spec
            .tolerances
            .as_ref()
            .and_then(|t| Some((t, t.max_probability?)));
        let (violation, feasible) = match limit {
            None => (None, in_budget && nominal),
            // A design that misses the margin itself misses it in about half its
            // scenarios: not scattered when the allowed probability is below a half.
            Some((_, p)) if p < 0.5 && !nominal => (None, false),
            Some(_) if !in_budget => (None, false),
            Some((t, p)) => {
                let margins: Vec<f64> = t
                    .scenarios(&self.spec.design(u))
                    .iter()
                    .map(|s| self.scenario_margin(u, s))
                    .collect();
                let e = t.violation_probability(&margins, self.spec.resonance.margin);
                (Some(e), e.value <= p)
            }
        };
        Some(Assessment {
            natural_hz,
            violation,
            feasible,
        })
    }

    /// `u` as a feasible candidate, or None.
    pub fn check(&self, u: &[f64]) -> Option<Feasible> {
        let a = self.assess(u).filter(|a| a.feasible)?;
        Some(Feasible {
            u: u.to_vec(),
            natural_hz: a.natural_hz,
            violation: a.violation,
        })
    }

    /// A scattered design's critical margin from its own modal analysis (NaN: failed).
    fn scenario_margin(&self, u: &[f64], design: &crate::model::GearboxParams) -> f64 {
        let Ok(g) = design.validate() else {
            return f64::NAN;
        };
        match crate::modal::analyse(&g) {
            Ok(m) => self.spec.margin_at(u, &m.natural_frequencies_hz()).margin,
            Err(_) => f64::NAN,
        }
    }

    /// Whether a cost cap admits `u`.
    pub(crate) fn under_cap(&self, u: &[f64], cap: Option<f64>) -> bool {
        match (cap, self.spec.costs.first()) {
            (Some(c), Some(cost)) => cost.at(self.spec, u) <= c,
            _ => true,
        }
    }
}

/// Candidates, on the discrete levels: a Latin hypercube over the box, and points around
/// the best designs (continuous coordinates within a box, discrete ones a level away now
/// and then).
pub(crate) fn candidate_pool(
    centres: &[Vec<f64>],
    spec: &OptimizeSpec,
    seed: u64,
    round: usize,
) -> Vec<Vec<f64>> {
    let d = spec.dimension();
    let nc = spec.variables.len();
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
            let point = centre
                .iter()
                .enumerate()
                .map(|(j, x)| {
                    let r = uniform(round_seed, j as u64 + 1, index);
                    if j < nc {
                        return (x + width * (2.0 * r - 1.0)).clamp(-1.0, 1.0);
                    }
                    let step = spec.discrete[j - nc].step();
                    let moved = match r {
                        r if r < LEVEL_MOVE => x - step,
                        r if r > 1.0 - LEVEL_MOVE => x + step,
                        _ => *x,
                    };
                    moved.clamp(-1.0, 1.0)
                })
                .collect();
            pool.push(point);
        }
    }
    for u in &mut pool {
        spec.snap(u);
    }
    pool
}

/// Whether `u` is at least [`MIN_SEPARATION`] from every point of `points`.
pub(crate) fn far_from(u: &[f64], points: &[Vec<f64>]) -> bool {
    points.iter().all(|p| {
        p.iter()
            .zip(u)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
            > MIN_SEPARATION
    })
}
