//! Robust designs: manufacturing and operating tolerances as distributions on any key, the
//! metric as a quantile over the scattered designs and the resonance constraint as a
//! probability. Every design is scattered by the same draws (common random numbers), so two
//! designs are compared on the same scenarios and their difference is not sampling noise.

use serde::{Deserialize, Serialize};

use crate::model::{GearboxParams, ParamKey};
use crate::util::sampling::uniform;

/// Stream of the tolerance draws, apart from every other use of the seed.
const TOLERANCE_STREAM: u64 = 0x544F_4C45;

/// How one key scatters about its nominal value x.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "distribution", rename_all = "snake_case")]
pub enum Spread {
    /// x (1 + sigma Z), Z standard normal; `sigma` relative (0.1 = 10 %).
    Normal { sigma: f64 },
    /// x (1 + h (2 U - 1)), U uniform on [0, 1); `half_width` relative.
    Uniform { half_width: f64 },
}

impl Spread {
    /// The relative deviation for uniform draws `a`, `b` in [0, 1) (`b` for Box-Muller).
    fn deviation(self, a: f64, b: f64) -> f64 {
        match self {
            Spread::Normal { sigma } => {
                let radius = (-2.0 * (1.0 - a).ln()).sqrt();
                sigma * radius * (std::f64::consts::TAU * b).cos()
            }
            Spread::Uniform { half_width } => half_width * (2.0 * a - 1.0),
        }
    }
}

/// One key's tolerance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Tolerance {
    pub key: ParamKey,
    pub spread: Spread,
}

/// `[optimize.tolerances]`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Tolerances {
    pub entries: Vec<Tolerance>,
    /// Scenarios per design (default 32).
    pub samples: usize,
    /// The quantile of the metric minimised, 0-1 (default 0.95).
    pub quantile: f64,
    /// Largest allowed P[critical margin < resonance_margin] (default: none, the margin is
    /// then held at the nominal design only).
    pub max_probability: Option<f64>,
    /// Two-sided confidence of every reported interval (default 0.95).
    pub confidence: f64,
    /// Seed of the draws (the study's).
    pub seed: u64,
}

/// An estimate from scenarios, with its confidence interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    #[serde(with = "crate::util::json_float")]
    pub value: f64,
    #[serde(with = "crate::util::json_float")]
    pub lower: f64,
    #[serde(with = "crate::util::json_float")]
    pub upper: f64,
    /// Scenarios it is estimated from, and how many of them failed or were unstable.
    pub samples: usize,
    pub failed: usize,
}

impl Tolerances {
    /// The `samples` scattered copies of `design`, scenario s drawing the same numbers for
    /// every design.
    pub fn scenarios(&self, design: &GearboxParams) -> Vec<GearboxParams> {
        (0..self.samples as u64)
            .map(|s| {
                let mut p = design.clone();
                for (k, t) in self.entries.iter().enumerate() {
                    let stream = TOLERANCE_STREAM ^ (2 * k as u64 + 1) << 8;
                    let a = uniform(self.seed, stream, s);
                    let b = uniform(self.seed, stream + 1, s);
                    let key = t.key.value_key();
                    let nominal = key.get(&p).expect("value keys have values");
                    t.key
                        .set(&mut p, nominal * (1.0 + t.spread.deviation(a, b)));
                }
                p
            })
            .collect()
    }

    /// The metric's quantile over one design's scenario values; a failed scenario counts as
    /// the worst (+inf), so a design failing often cannot look good. The interval is the
    /// distribution-free one of order statistics (binomial on the count below the quantile).
    pub fn quantile_of(&self, values: &[Option<f64>]) -> Estimate {
        let mut x: Vec<f64> = values
            .iter()
            .map(|v| v.filter(|y| y.is_finite()).unwrap_or(f64::INFINITY))
            .collect();
        x.sort_by(f64::total_cmp);
        let n = x.len();
        let failed = x.iter().filter(|v| v.is_infinite()).count();
        let at = |i: usize| x[i.clamp(1, n) - 1];
        let (lo, hi) = order_statistic_bounds(n, self.quantile, self.confidence);
        Estimate {
            value: at((self.quantile * n as f64).ceil() as usize),
            lower: at(lo),
            upper: at(hi),
            samples: n,
            failed,
        }
    }

    /// P[margin < required] from the scenarios' margins (NaN: the scenario failed, counted
    /// as a violation), with its Wilson score interval.
    pub(crate) fn violation_probability(&self, margins: &[f64], required: f64) -> Estimate {
        let n = margins.len();
        let failed = margins.iter().filter(|m| m.is_nan()).count();
        let k = margins
            .iter()
            .filter(|m| m.is_nan() || **m < required)
            .count();
        let (lower, upper) = wilson(k, n, z_of(self.confidence));
        Estimate {
            value: k as f64 / n.max(1) as f64,
            lower,
            upper,
            samples: n,
            failed,
        }
    }
}

/// The 1-based order statistics (l, u) with P[x_(l) <= xi_q <= x_(u)] >= confidence, the
/// count of samples below the q-quantile being Binomial(n, q).
fn order_statistic_bounds(n: usize, q: f64, confidence: f64) -> (usize, usize) {
    let tail = 0.5 * (1.0 - confidence);
    // cdf[k] = P[B <= k].
    let mut pmf = vec![0.0; n + 1];
    let mut log_choose = 0.0;
    for (k, p) in pmf.iter_mut().enumerate() {
        if k > 0 {
            log_choose += ((n - k + 1) as f64).ln() - (k as f64).ln();
        }
        *p = (log_choose + k as f64 * q.ln() + (n - k) as f64 * (1.0 - q).ln()).exp();
    }
    let cdf: Vec<f64> = pmf
        .iter()
        .scan(0.0, |s, p| {
            *s += p;
            Some(*s)
        })
        .collect();
    // x_(l) <= xi_q unless B <= l - 1; x_(u) >= xi_q unless B >= u.
    let lower = (1..=n).rev().find(|&l| cdf[l - 1] <= tail).unwrap_or(1);
    let upper = (1..=n).find(|&u| 1.0 - cdf[u - 1] <= tail).unwrap_or(n);
    (lower, upper)
}

/// The standard normal quantile of a two-sided confidence (Acklam's rational approximation
/// refined by one Newton step on erfc, better than 1e-12).
fn z_of(confidence: f64) -> f64 {
    let p = 0.5 * (1.0 + confidence);
    let t = (-2.0 * (1.0 - p).ln()).sqrt();
    // Abramowitz and Stegun 26.2.23, then Newton on Phi(z) = p.
    let mut z = t
        - (2.515_517 + 0.802_853 * t + 0.010_328 * t * t)
            / (1.0 + 1.432_788 * t + 0.189_269 * t * t + 0.001_308 * t.powi(3));
    for _ in 0..3 {
        let phi = 0.5 * libm::erfc(-z / std::f64::consts::SQRT_2);
        let density = (-0.5 * z * z).exp() / (std::f64::consts::TAU).sqrt();
        z -= (phi - p) / density;
    }
    z
}

/// Wilson's score interval of a proportion k / n (Wilson, JASA 22, 1927).
fn wilson(k: usize, n: usize, z: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let z2 = z * z;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = z / (1.0 + z2 / n) * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_normal_quantile_and_the_wilson_interval_match_tables() {
        assert!((z_of(0.95) - 1.959_963_984_540_054).abs() < 1e-10);
        assert!((z_of(0.90) - 1.644_853_626_951_472).abs() < 1e-10);
        // Wilson 95 % for 1 of 32: (0.00554, 0.157) (hand computed from the formula).
        let (lo, hi) = wilson(1, 32, z_of(0.95));
        assert!(
            (lo - 0.005_539).abs() < 1e-5 && (hi - 0.157_4).abs() < 1e-3,
            "{lo} {hi}"
        );
    }

    #[test]
    fn the_median_interval_of_order_statistics_is_the_binomial_one() {
        // n = 10, median, 95 %: x_(2) .. x_(9) (P[B <= 1] = 0.0107, P[B >= 9] = 0.0107).
        assert_eq!(order_statistic_bounds(10, 0.5, 0.95), (2, 9));
        // n = 32, q = 0.9: the upper bound runs to the end.
        let (l, u) = order_statistic_bounds(32, 0.9, 0.95);
        assert!(l < 29 && u == 32, "{l} {u}");
    }
}
