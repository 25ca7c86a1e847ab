//! Morris's elementary effects (Morris, "Factorial sampling plans for preliminary
//! computational experiments", Technometrics 33, 1991), with Campolongo, Cariboni and
//! Saltelli's mu* (Environ. Model. Softw. 22, 2007): r trajectories of d + 1 points on a
//! p-level grid of the unit cube, each moving one input at a time by Delta = p / (2 (p - 1)),
//! in a random order and direction. The effect of input i on trajectory t is
//! (f(x_k) - f(x_{k-1})) / (+-Delta), in units of the output per whole range of the input.

use serde::Serialize;

use crate::util::hash::hash_words;
use crate::util::sampling::{permute, uniform};

/// Default grid levels p.
pub const DEFAULT_LEVELS: u32 = 4;

/// Stream tags keeping the design's draws apart.
const LEVEL_STREAM: u64 = 0x4D4F_5201;
const DIRECTION_STREAM: u64 = 0x4D4F_5202;
const ORDER_STREAM: u64 = 0x4D4F_5203;

/// The step on the unit cube.
pub fn delta(levels: u32) -> f64 {
    f64::from(levels) / (2.0 * f64::from(levels - 1))
}

/// Position (0-based) at which trajectory `t` moves input `i`.
fn step_of(t: u64, d: usize, i: usize, seed: u64) -> usize {
    permute(i as u64, d as u64, hash_words(&[seed, ORDER_STREAM, t])) as usize
}

/// +1 or -1: the direction trajectory `t` moves input `i`.
fn direction(t: u64, i: usize, seed: u64) -> f64 {
    if uniform(seed, DIRECTION_STREAM ^ i as u64, t) < 0.5 {
        1.0
    } else {
        -1.0
    }
}

/// Coordinate `i` in [0, 1] of variant `index` of a Morris design over `d` inputs: point
/// k = index mod (d + 1) of trajectory index / (d + 1).
pub fn morris_coordinate(index: u64, d: usize, i: usize, levels: u32, seed: u64) -> f64 {
    let width = d as u64 + 1;
    let (t, k) = (index / width, (index % width) as usize);
    let step = delta(levels);
    // Start on the grid levels from which the move stays inside [0, 1].
    let low_levels = u64::from(levels / 2);
    let level = ((uniform(seed, LEVEL_STREAM ^ i as u64, t) * low_levels as f64) as u64)
        .min(low_levels - 1);
    let base = level as f64 / f64::from(levels - 1);
    let s = direction(t, i, seed);
    let start = if s > 0.0 { base } else { base + step };
    let moved = step_of(t, d, i, seed) < k;
    if moved {
        start + s * step
    } else {
        start
    }
}

/// mu*, mu and sigma of one input's elementary effects.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MorrisEffect {
    /// Mean of |EE|: the input's overall influence.
    pub mu_star: f64,
    /// Mean of EE (effects of both signs cancel in it).
    pub mu: f64,
    /// Standard deviation of EE: nonlinearity or interaction.
    pub sigma: f64,
    /// Effects computed (trajectories whose two runs around the step both completed).
    pub effects: usize,
}

/// The elementary effects of a Morris design's outputs `values` (variant order; non-finite
/// marks a failed run, and only the effects that need it are lost).
pub fn morris_effects(values: &[f64], d: usize, levels: u32, seed: u64) -> Vec<MorrisEffect> {
    let width = d + 1;
    let step = delta(levels);
    let mut effects: Vec<Vec<f64>> = vec![Vec::new(); d];
    for (t, run) in values.chunks_exact(width).enumerate() {
        for (i, e) in effects.iter_mut().enumerate() {
            let k = step_of(t as u64, d, i, seed);
            let (before, after) = (run[k], run[k + 1]);
            if before.is_finite() && after.is_finite() {
                e.push((after - before) / (direction(t as u64, i, seed) * step));
            }
        }
    }
    effects
        .iter()
        .map(|e| {
            let n = e.len() as f64;
            let mu = e.iter().sum::<f64>() / n;
            let mu_star = e.iter().map(|v| v.abs()).sum::<f64>() / n;
            let sigma = if e.len() > 1 {
                (e.iter().map(|v| (v - mu).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
            } else {
                f64::NAN
            };
            MorrisEffect {
                mu_star,
                mu,
                sigma,
                effects: e.len(),
            }
        })
        .collect()
}
