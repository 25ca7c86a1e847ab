//! Several objectives: the metric and linear costs of the design values. The answer is the
//! Pareto front of the evaluated feasible designs; the search refines toward it by
//! epsilon-constraint (each proposal of a batch minimises the metric under its own cap on
//! the cost, the caps spread over the front's cost range), and the recommended design is the
//! front's knee: the point farthest below the chord joining its ends, both objectives
//! normalised to [0, 1] over the front (Das, Structural Optimization 18, 1999).

use serde::Serialize;

use super::OptimizeSpec;
use crate::model::ParamKey;

/// A cost `sum coef * value` of keys of the design (physical units), minimised.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinearCost {
    pub name: String,
    pub terms: Vec<(ParamKey, f64)>,
}

impl LinearCost {
    /// Its value at scaled design point `u`.
    pub fn at(&self, spec: &OptimizeSpec, u: &[f64]) -> f64 {
        let design = spec.design(u);
        self.terms
            .iter()
            .map(|(k, a)| a * k.value_key().get(&design).expect("value keys have values"))
            .sum()
    }
}

/// One design of the front.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParetoPoint {
    pub u: Vec<f64>,
    /// The metric (or its quantile under tolerances).
    pub metric: f64,
    pub cost: f64,
    /// The recommended design.
    pub knee: bool,
}

/// The indices of the non-dominated points of (metric, cost), by ascending cost.
pub fn front(points: &[(f64, f64)]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..points.len())
        .filter(|&i| points[i].0.is_finite() && points[i].1.is_finite())
        .collect();
    order.sort_by(|&a, &b| {
        (points[a].1, points[a].0)
            .partial_cmp(&(points[b].1, points[b].0))
            .expect("finite")
    });
    let mut out: Vec<usize> = Vec::new();
    let mut best = f64::INFINITY;
    for i in order {
        if points[i].0 < best {
            best = points[i].0;
            out.push(i);
        }
    }
    out
}

/// The knee of a front given by ascending cost: the point farthest below the chord from the
/// cheapest to the lowest-metric end, on normalised axes (None for an empty front; the only
/// point of a one-point front).
pub fn knee(front: &[(f64, f64)]) -> Option<usize> {
    let (first, last) = (front.first()?, front.last()?);
    let metric_span = (first.0 - last.0).max(f64::MIN_POSITIVE);
    let cost_span = (last.1 - first.1).max(f64::MIN_POSITIVE);
    // Normalised: cost c in [0, 1], metric m in [0, 1], the chord m + c = 1.
    let below = |p: &(f64, f64)| {
        let c = (p.1 - first.1) / cost_span;
        let m = (p.0 - last.0) / metric_span;
        1.0 - c - m
    };
    (0..front.len()).max_by(|&a, &b| below(&front[a]).total_cmp(&below(&front[b])))
}

/// The caps of a batch of `q`: evenly spread over [lo, hi] (the front's cost range, or the
/// box's), shifted each round so successive batches fill in between.
pub(crate) fn caps(lo: f64, hi: f64, q: usize, round: usize) -> Vec<f64> {
    const GOLDEN: f64 = 0.618_033_988_749_895;
    let shift = (round as f64 * GOLDEN).fract();
    (0..q)
        .map(|i| lo + (hi - lo) * ((i as f64 + shift) / q as f64))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_front_drops_dominated_points_and_the_knee_is_the_bend() {
        let points = [(4.0, 0.0), (3.0, 3.0), (1.0, 1.0), (0.0, 4.0), (2.0, 2.5)];
        // (3, 3) is dominated by (1, 1); (2, 2.5) by (1, 1).
        assert_eq!(front(&points), vec![0, 2, 3]);
        let f: Vec<(f64, f64)> = front(&points).iter().map(|&i| points[i]).collect();
        assert_eq!(knee(&f), Some(1));
        let c = caps(0.0, 1.0, 4, 0);
        assert_eq!(c, vec![0.0, 0.25, 0.5, 0.75]);
    }
}
