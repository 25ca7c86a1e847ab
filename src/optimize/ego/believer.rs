//! The Kriging believer's batch: each proposal is added to the model at its predicted value
//! with the correlation parameters held, and the next maximises the expected improvement of
//! that model.

use super::super::kriging::{expected_improvement, Kriging};
use super::super::OptimizeSpec;
use super::pool::{far_from, Feasible, FeasibleSet};
use super::record::Proposal;

/// After a batch's first proposal, only this many candidates (the best by expected
/// improvement) are scored again: the believer's update lowers the improvement near the
/// proposals and leaves it nearly unchanged elsewhere.
const SHORTLIST: usize = 256;
/// Pattern-search steps that polish each proposal's expected improvement (continuous
/// coordinates; a discrete one moves a level, in the first pass).
const POLISH_STEPS: [f64; 4] = [0.02, 0.005, 0.001, 0.0002];
/// Most moves of the polish at one step size.
const MAX_POLISH_MOVES: usize = 50;

/// The model with its fitted inputs, grown by each proposal.
pub struct Believer<'a> {
    spec: &'a OptimizeSpec,
    model: Kriging,
    x: Vec<Vec<f64>>,
    z: Vec<f64>,
}

impl<'a> Believer<'a> {
    pub fn new(spec: &'a OptimizeSpec, model: Kriging, x: Vec<Vec<f64>>, z: Vec<f64>) -> Self {
        Believer { spec, model, x, z }
    }

    fn ei(&self, u: &[f64], best: f64) -> f64 {
        let (m, s) = self.model.predict(&[self.spec.features(u)])[0];
        expected_improvement(best, m, s)
    }

    /// One proposal per target (best value to improve on, fitted scale, and cost cap), and
    /// the expected improvement of the first.
    pub(crate) fn propose(
        mut self,
        set: &FeasibleSet,
        mut pool: Vec<Feasible>,
        targets: &[(f64, Option<f64>)],
    ) -> (Vec<Proposal>, f64) {
        let mut out = Vec::new();
        let mut first_ei = 0.0;
        for (i, &(best, cap)) in targets.iter().enumerate() {
            let admitted: Vec<usize> = (0..pool.len())
                .filter(|&k| set.under_cap(&pool[k].u, cap))
                .collect();
            let inputs: Vec<Vec<f64>> = admitted
                .iter()
                .map(|&k| self.spec.features(&pool[k].u))
                .collect();
            let ei: Vec<f64> = self
                .model
                .predict(&inputs)
                .into_iter()
                .map(|(m, s)| expected_improvement(best, m, s))
                .collect();
            let mut order: Vec<usize> = (0..ei.len()).collect();
            order.sort_by(|a, b| ei[*b].total_cmp(&ei[*a]));
            let Some(&top) = order.first() else { continue };
            let start = admitted[top];
            let (chosen, value) = self.polish(&pool[start], ei[top], best, cap, set);
            if i == 0 {
                first_ei = value;
            }
            // The rest of the pool: the shortlist by this target's ranking (all of it when
            // caps differ, since the next target ranks other candidates first).
            let keep: Vec<usize> = if cap.is_some() {
                (0..pool.len()).filter(|&k| k != start).collect()
            } else {
                order
                    .iter()
                    .skip(1)
                    .take(SHORTLIST)
                    .map(|&j| admitted[j])
                    .collect()
            };
            let mut slots: Vec<Option<Feasible>> = pool.into_iter().map(Some).collect();
            pool = keep.into_iter().filter_map(|k| slots[k].take()).collect();
            pool.retain(|c| far_from(&c.u, std::slice::from_ref(&chosen.u)));
            let input = self.spec.features(&chosen.u);
            let mean = self.model.predict(std::slice::from_ref(&input))[0].0;
            self.x.push(input);
            self.z.push(mean);
            out.push(Proposal {
                u: chosen.u,
                natural_hz: chosen.natural_hz,
                mean,
                cap,
                feasible: true,
                violation: chosen.violation,
                truth: None,
                estimate: None,
            });
            if i + 1 < targets.len() {
                match Kriging::fit(&self.x, &self.z, Some(&self.model.theta)) {
                    Ok(m) => self.model = m,
                    Err(_) => break,
                }
            }
        }
        (out, first_ei)
    }

    /// A compass search on the expected improvement from `start`, feasible steps under the
    /// cap only.
    fn polish(
        &self,
        start: &Feasible,
        ei: f64,
        best: f64,
        cap: Option<f64>,
        set: &FeasibleSet,
    ) -> (Feasible, f64) {
        let nc = self.spec.variables.len();
        let mut chosen = Feasible {
            u: start.u.clone(),
            natural_hz: start.natural_hz.clone(),
            violation: start.violation,
        };
        let mut value = ei;
        for (pass, step) in POLISH_STEPS.into_iter().enumerate() {
            let mut moved = true;
            for _ in 0..MAX_POLISH_MOVES {
                if !moved {
                    break;
                }
                moved = false;
                for j in 0..chosen.u.len() {
                    let delta = match j.checked_sub(nc) {
                        None => step,
                        Some(k) if pass == 0 => self.spec.discrete[k].step(),
                        Some(_) => continue,
                    };
                    for sign in [-1.0, 1.0] {
                        let mut u = chosen.u.clone();
                        u[j] += sign * delta;
                        self.spec.snap(&mut u);
                        if !set.under_cap(&u, cap) {
                            continue;
                        }
                        let Some(c) = set.check(&u) else { continue };
                        let e = self.ei(&c.u, best);
                        if e > value {
                            (chosen, value, moved) = (c, e, true);
                        }
                    }
                }
            }
        }
        (chosen, value)
    }
}
