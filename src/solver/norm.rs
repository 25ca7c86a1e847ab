//! Error norms and the initial step, as in SciPy's `integrate/_ivp/common.py`.

use nalgebra::SVector;

/// Root-mean-square norm of `x ./ scale`.
#[inline]
pub(crate) fn rms_norm<const N: usize>(x: &SVector<f64, N>, scale: &SVector<f64, N>) -> f64 {
    let sum: f64 = x
        .iter()
        .zip(scale.iter())
        .map(|(a, s)| (a / s).powi(2))
        .sum();
    (sum / N as f64).sqrt()
}

/// Error scale atol + rtol * max(|a|, |b|), elementwise.
#[inline]
pub(crate) fn error_scale<const N: usize>(
    a: &SVector<f64, N>,
    b: &SVector<f64, N>,
    rtol: f64,
    atol: f64,
) -> SVector<f64, N> {
    a.zip_map(b, |x, y| atol + rtol * x.abs().max(y.abs()))
}

/// RMS of e ./ (atol + rtol max(|a|, |b|)) over the first `components` entries, in one pass:
/// the error norm of a step from a to b.
#[inline]
pub fn scaled_rms<const N: usize>(
    e: &SVector<f64, N>,
    a: &SVector<f64, N>,
    b: &SVector<f64, N>,
    rtol: f64,
    atol: f64,
    components: usize,
) -> f64 {
    let n = N.min(components);
    let mut sum = 0.0;
    for i in 0..n {
        let (x, y) = (a[i].abs(), b[i].abs());
        // A plain comparison, not f64::max: NaN handling is not needed here (a NaN makes
        // the sum NaN either way) and costs several instructions per element.
        let m = if x > y { x } else { y };
        let r = e[i] / (atol + rtol * m);
        sum += r * r;
    }
    (sum / n as f64).sqrt()
}

/// Empirical first step (Hairer, Norsett and Wanner, "Solving ODEs I", sec. II.4), as SciPy's
/// `select_initial_step`. `order` is the error estimator's order; `f0 = f(t0, y0)`.
pub fn select_initial_step<const N: usize>(
    f: impl Fn(f64, &SVector<f64, N>) -> SVector<f64, N>,
    t0: f64,
    y0: &SVector<f64, N>,
    f0: &SVector<f64, N>,
    order: u32,
    rtol: f64,
    atol: f64,
) -> f64 {
    let scale = y0.map(|y| atol + y.abs() * rtol);
    let d0 = rms_norm(y0, &scale);
    let d1 = rms_norm(f0, &scale);
    let h0 = if d0 < 1e-5 || d1 < 1e-5 {
        1e-6
    } else {
        0.01 * d0 / d1
    };
    let y1 = y0 + f0 * h0;
    let f1 = f(t0 + h0, &y1);
    let d2 = rms_norm(&(f1 - f0), &scale) / h0;
    let h1 = if d1 <= 1e-15 && d2 <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        (0.01 / d1.max(d2)).powf(1.0 / f64::from(order + 1))
    };
    (100.0 * h0).min(h1)
}
