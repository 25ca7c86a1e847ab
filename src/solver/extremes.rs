//! What a run sees between its output samples: every accepted step handed to an [`OnStep`]
//! observer with its interpolant, and the largest value of a smooth function of the state on
//! a step ([`step_max`]). A peak tooth force read from samples is low by the share of the
//! peak that falls between them; read from each step's interpolant it is the solution's own
//! to the interpolant's accuracy.

use super::DenseOutput;

/// Evenly spaced probes of one step, ends included.
pub const PROBES: usize = 9;
/// Golden-section iterations refining an interior maximum: each shrinks the bracket by
/// 0.618, so 40 take it to 1e-8 of the step.
const REFINE: usize = 40;
/// A step's probed maximum more than this share of the running maximum's size below it is
/// not refined (a peak between two probes exceeds them by far less).
pub const REFINE_SHARE: f64 = 0.01;

/// Sees every accepted step: its interval [t0, t1] (cut at a switch, so one smooth piece) and
/// its interpolant.
pub trait OnStep<const N: usize> {
    fn step<D: DenseOutput<N>>(&mut self, t0: f64, t1: f64, dense: &D);
}

/// No step observer.
impl<const N: usize> OnStep<N> for () {
    fn step<D: DenseOutput<N>>(&mut self, _: f64, _: f64, _: &D) {}
}

impl<const N: usize, T: OnStep<N>> OnStep<N> for &mut T {
    #[inline]
    fn step<D: DenseOutput<N>>(&mut self, t0: f64, t1: f64, dense: &D) {
        (**self).step(t0, t1, dense);
    }
}

/// The probe times of a step [t0, t1], ends included.
pub fn probe_times(t0: f64, t1: f64) -> [f64; PROBES] {
    let h = (t1 - t0) / (PROBES - 1) as f64;
    std::array::from_fn(|k| {
        if k == PROBES - 1 {
            t1
        } else {
            t0 + h * k as f64
        }
    })
}

/// The largest value of `f` on [t0, t1], `f` smooth there: probed at [`PROBES`] points, the
/// bracket around the largest probe refined by golden-section search unless that probe is
/// more than [`REFINE_SHARE`] below `running` (the largest value seen so far).
pub fn step_max(f: impl Fn(f64) -> f64, t0: f64, t1: f64, running: f64) -> f64 {
    let times = probe_times(t0, t1);
    let values = times.map(&f);
    refine_max(f, &times, &values, running)
}

/// [`step_max`] from values already probed at `times` (several functions of one step's
/// state then share its interpolant's evaluations).
pub fn refine_max(
    f: impl Fn(f64) -> f64,
    times: &[f64; PROBES],
    values: &[f64; PROBES],
    running: f64,
) -> f64 {
    let (best_k, best) =
        values
            .iter()
            .copied()
            .enumerate()
            .fold(
                (0, f64::NEG_INFINITY),
                |m, (k, v)| if v > m.1 { (k, v) } else { m },
            );
    let h = times[PROBES - 1] - times[0];
    if h <= 0.0 || h.is_nan() || best < running - REFINE_SHARE * running.abs() {
        return best;
    }
    let (mut a, mut b) = (
        times[best_k.saturating_sub(1)],
        times[(best_k + 1).min(PROBES - 1)],
    );
    let ratio = 0.5 * (5f64.sqrt() - 1.0);
    let (mut c, mut d) = (b - ratio * (b - a), a + ratio * (b - a));
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..REFINE {
        if fc > fd {
            (b, d, fd) = (d, c, fc);
            c = b - ratio * (b - a);
            fc = f(c);
        } else {
            (a, c, fc) = (c, d, fd);
            d = a + ratio * (b - a);
            fd = f(d);
        }
    }
    best.max(fc).max(fd)
}

#[cfg(test)]
mod tests {
    use super::step_max;

    #[test]
    fn a_peak_between_probes_is_found() {
        // A narrow peak of height 1 at t = 0.0625 (between the probes at 0 and 0.125).
        let f = |t: f64| 1.0 - 400.0 * (t - 0.0625).powi(2);
        let probed = f(0.0).max(f(0.125));
        assert!(probed < 0.94);
        let m = step_max(f, 0.0, 1.0, f64::NEG_INFINITY);
        assert!((m - 1.0).abs() < 1e-12, "{m}");
        // At an end, the end's value.
        let g = |t: f64| t;
        assert_eq!(step_max(g, 0.0, 2.0, f64::NEG_INFINITY), 2.0);
        // Well below the running maximum: the probes' value, not refined.
        assert_eq!(step_max(f, 0.0, 1.0, 10.0), probed);
        // The minimum as the maximum of -f.
        let m = -step_max(|t| -(1.0 + 400.0 * (t - 0.0625).powi(2)), 0.0, 1.0, -10.0);
        assert!((m - 1.0).abs() < 1e-12, "{m}");
    }
}
