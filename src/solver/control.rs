//! What the explicit Runge-Kutta pairs share: SciPy's step-size control (`_ivp/rk.py`) and
//! the weighted stage sums.

use nalgebra::SVector;

/// Safety factor on the optimal step-size prediction.
const SAFETY: f64 = 0.9;
/// Smallest factor a step may shrink by after a rejection.
const MIN_FACTOR: f64 = 0.2;
/// Largest factor a step may grow by after an acceptance.
const MAX_FACTOR: f64 = 10.0;

/// The factor the next step grows by after an accepted attempt with `error_norm` (< 1);
/// `power(e)` is e^(-1 / (error order + 1)). Never above 1 right after a rejection.
#[inline]
pub(super) fn accepted_factor(error_norm: f64, rejected: bool, power: impl Fn(f64) -> f64) -> f64 {
    let factor = if error_norm == 0.0 {
        MAX_FACTOR
    } else {
        MAX_FACTOR.min(SAFETY * power(error_norm))
    };
    if rejected {
        factor.min(1.0)
    } else {
        factor
    }
}

/// The factor a rejected attempt's step shrinks by.
#[inline]
pub(super) fn rejected_factor(error_norm: f64, power: impl Fn(f64) -> f64) -> f64 {
    MIN_FACTOR.max(SAFETY * power(error_norm))
}

/// h * sum_j w_j k_j, skipping zero weights, as plain element loops the compiler vectorises.
#[inline(always)]
pub(super) fn combine<const N: usize>(k: &[SVector<f64, N>], w: &[f64], h: f64) -> SVector<f64, N> {
    let mut acc = [0.0; N];
    for (kj, &wj) in k.iter().zip(w) {
        if wj != 0.0 {
            let c = h * wj;
            for (a, x) in acc.iter_mut().zip(kj.as_slice()) {
                *a += c * x;
            }
        }
    }
    SVector::from(acc)
}

/// [`combine`] for the first `n` components only, the rest 0 (all of them when n >= N).
#[inline(always)]
pub(super) fn combine_leading<const N: usize>(
    k: &[SVector<f64, N>],
    w: &[f64],
    h: f64,
    n: usize,
) -> SVector<f64, N> {
    if n >= N {
        return combine(k, w, h);
    }
    let mut acc = SVector::<f64, N>::zeros();
    for (kj, &wj) in k.iter().zip(w) {
        if wj != 0.0 {
            let c = h * wj;
            for (a, x) in acc.as_mut_slice()[..n].iter_mut().zip(&kj.as_slice()[..n]) {
                *a += c * x;
            }
        }
    }
    acc
}
