//! What the explicit Runge-Kutta pairs share: SciPy's step-size control (`_ivp/rk.py`) and
//! the weighted stage sums.

use nalgebra::SVector;

use super::StepError;

/// Components summed together in registers by [`combine`]: four AVX2 vectors.
const BLOCK: usize = 16;

/// Safety factor on the optimal step-size prediction.
const SAFETY: f64 = 0.9;
/// Smallest factor a step may shrink by after a rejection.
const MIN_FACTOR: f64 = 0.2;
/// Largest factor a step may grow by after an acceptance.
const MAX_FACTOR: f64 = 10.0;

/// Why the last attempt of a step was rejected, if one was.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Rejection {
    /// None was: the step's first attempt.
    None,
    /// The error estimate was above the tolerance.
    Error,
    /// The trial solution or its error estimate was NaN or infinite: a trial stage
    /// overflowed, as a huge first step from an equilibrium does through a quadratic fan.
    NonFinite,
}

impl Rejection {
    /// The rejection of an attempt whose error norm is `error_norm` (not below 1).
    #[inline]
    pub(super) fn of(error_norm: f64) -> Rejection {
        if error_norm.is_finite() {
            Rejection::Error
        } else {
            Rejection::NonFinite
        }
    }

    /// Whether an attempt of this step was rejected already.
    #[inline]
    pub(super) fn any(self) -> bool {
        self != Rejection::None
    }

    /// How a step fails whose size fell below the floor (`h`, at `t`) after this rejection:
    /// with a non-finite solution when every size down to the floor overflowed, else with
    /// the step size underflow the tolerance asked for.
    pub(super) fn below_floor(self, t: f64, h: f64) -> StepError {
        match self {
            Rejection::NonFinite => StepError::NonFinite { t },
            Rejection::None | Rejection::Error => StepError::StepSizeUnderflow { t, h },
        }
    }
}

/// A stepper's attempt of one step from its current state. A trait method, not a closure, so
/// that it inlines into the CPU path's compiled loop ([`super::cpu`]) with the rest.
pub(super) trait Attempt {
    /// One attempt of signed size `h`, its new state kept by the stepper: its error norm.
    fn attempt(&mut self, h: f64) -> f64;
}

/// An attempt accepted by [`step_until_accepted`].
pub(super) struct Accepted {
    /// The step's end, s, and its signed size.
    pub t_new: f64,
    pub h: f64,
    /// The size proposed for the next step.
    pub h_abs_next: f64,
}

/// The step-size loop every explicit stepper runs (SciPy's `RungeKutta._step_impl`): the
/// size clamped to [floor, max_step], an attempt of each size ([`Attempt::attempt`] keeps its
/// state and gives its error norm), an accepted one (norm below 1) growing the next size, a
/// rejected one shrinking this one, a size below the floor refused. `power(e)` is
/// e^(-1 / (error order + 1)), as each method computes it. Returns the accepted attempt, or
/// why none could be, and the attempts rejected on the way.
#[inline(always)]
pub(super) fn step_until_accepted<A: Attempt>(
    t: f64,
    t_bound: f64,
    h_abs: f64,
    max_step: f64,
    power: impl Fn(f64) -> f64,
    stepper: &mut A,
) -> (Result<Accepted, StepError>, u64) {
    let floor = super::min_step(t);
    let mut h_abs = h_abs.clamp(floor, max_step.max(floor));
    let mut rejection = Rejection::None;
    let mut rejected = 0;
    loop {
        if h_abs < floor {
            return (Err(rejection.below_floor(t, h_abs)), rejected);
        }
        let t_new = (t + h_abs).min(t_bound);
        let h = t_new - t;
        h_abs = h.abs();
        let error_norm = stepper.attempt(h);
        if error_norm < 1.0 {
            let factor = accepted_factor(error_norm, rejection.any(), &power);
            let accepted = Accepted {
                t_new,
                h,
                h_abs_next: h_abs * factor,
            };
            return (Ok(accepted), rejected);
        }
        h_abs *= rejected_factor(error_norm, &power);
        // A non-finite norm is rejected too (it is not below 1), with the least factor.
        rejection = Rejection::of(error_norm);
        rejected += 1;
    }
}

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

/// The factor a rejected attempt's step shrinks by: MIN_FACTOR for a non-finite norm (its
/// power is NaN or 0, and `max` keeps MIN_FACTOR), as SciPy's `max(MIN_FACTOR, SAFETY *
/// error_norm ** exponent)` gives, so an overflowing trial step is retried smaller.
#[inline]
pub(super) fn rejected_factor(error_norm: f64, power: impl Fn(f64) -> f64) -> f64 {
    MIN_FACTOR.max(SAFETY * power(error_norm))
}

/// h * sum_j w_j k_j, skipping zero weights, as plain element loops the compiler vectorises.
///
/// A long state (the one-period solve's 144 components) is summed a block of components at a
/// time with the stages inside, so that the block's sums stay in registers: stage by stage
/// over the whole state, each term was a load and a store of the sum besides the stage's
/// load. Each component's terms are added in the same order either way, from 0, so the bits
/// are the same.
#[inline(always)]
pub(super) fn combine<const N: usize>(k: &[SVector<f64, N>], w: &[f64], h: f64) -> SVector<f64, N> {
    let mut acc = [0.0; N];
    let blocked = N / BLOCK * BLOCK;
    for start in (0..blocked).step_by(BLOCK) {
        let mut sum = [0.0; BLOCK];
        add_terms(&mut sum, k, w, h, start);
        acc[start..start + BLOCK].copy_from_slice(&sum);
    }
    add_terms(&mut acc[blocked..], k, w, h, blocked);
    SVector::from(acc)
}

/// y + h * sum_j w_j k_j, the sums made as in [`combine`] and added to y block by block
/// (the bits of `y + combine(k, w, h)`, without a second pass over the state).
#[inline(always)]
pub(super) fn offset_combine<const N: usize>(
    y: &SVector<f64, N>,
    k: &[SVector<f64, N>],
    w: &[f64],
    h: f64,
) -> SVector<f64, N> {
    let mut out = *y;
    for start in (0..N).step_by(BLOCK) {
        let mut sum = [0.0; BLOCK];
        let len = BLOCK.min(N - start);
        add_terms(&mut sum[..len], k, w, h, start);
        for (o, s) in out.as_mut_slice()[start..start + len].iter_mut().zip(&sum) {
            *o += s;
        }
    }
    out
}

/// sum[i] += h w_j k_j[from + i], term by term.
#[inline(always)]
fn add_terms<const N: usize>(
    sum: &mut [f64],
    k: &[SVector<f64, N>],
    w: &[f64],
    h: f64,
    from: usize,
) {
    for (kj, &wj) in k.iter().zip(w) {
        if wj != 0.0 {
            let c = h * wj;
            for (a, x) in sum.iter_mut().zip(&kj.as_slice()[from..]) {
                *a += c * x;
            }
        }
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic values spread over several magnitudes and both signs, so that a change
    /// in the order of additions changes some sum's last bit.
    fn values<const N: usize>(seed: u64) -> SVector<f64, N> {
        let mut x = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        SVector::from_fn(|_, _| {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let unit = (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            unit * 10f64.powi((x % 7) as i32 - 3)
        })
    }

    /// The reference order: stage by stage over the whole state, from 0.
    fn stage_by_stage<const N: usize>(k: &[SVector<f64, N>], w: &[f64], h: f64) -> [f64; N] {
        let mut acc = [0.0; N];
        for (kj, &wj) in k.iter().zip(w) {
            if wj != 0.0 {
                for (a, x) in acc.iter_mut().zip(kj.iter()) {
                    *a += h * wj * x;
                }
            }
        }
        acc
    }

    fn check<const N: usize>() {
        let k: Vec<SVector<f64, N>> = (0..12).map(values::<N>).collect();
        let w = [
            0.3, 0.0, -1.7, 2.25e-3, 0.0, 5.5, -0.125, 1.0, 0.0, 3.0e2, -7.0, 0.01,
        ];
        let y = values::<N>(99);
        let h = 3.7e-5;
        let reference = stage_by_stage(&k, &w, h);
        let sum = combine(&k, &w, h);
        let offset = offset_combine(&y, &k, &w, h);
        let mut differing = 0;
        for i in 0..N {
            assert_eq!(
                sum[i].to_bits(),
                reference[i].to_bits(),
                "combine, component {i}"
            );
            assert_eq!(
                (y[i] + reference[i]).to_bits(),
                offset[i].to_bits(),
                "offset, {i}"
            );
            // The sums are not trivially exact: summed in another order, some bits differ.
            let reversed = (0..w.len())
                .rev()
                .filter(|&j| w[j] != 0.0)
                .fold(0.0, |a, j| a + h * w[j] * k[j][i]);
            differing += usize::from(reversed.to_bits() != reference[i].to_bits());
        }
        assert!(
            differing > 0,
            "the test data cannot tell summation orders apart"
        );
    }

    #[test]
    fn blocked_sums_have_the_stage_by_stage_bits() {
        check::<12>(); // shorter than a block: the plain loop
        check::<144>(); // the one-period solve's state: nine blocks
        check::<150>(); // blocks and a remainder
    }
}
