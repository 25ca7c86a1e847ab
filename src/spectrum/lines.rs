//! Line amplitudes by a weighted least-squares fit of known frequencies over the window.
//!
//! The windowed transform at a frequency holds that line plus what every other line leaks
//! there through the window; for a weak line beside a strong one (a runout sideband next to
//! the mesh tone) the leakage is most of it. Fitting y_n = d + sum_l a_l cos(w_l n) +
//! b_l sin(w_l n) to the window by least squares with the window's weights separates them:
//! its normal equations read, line by line, "the windowed transform at w_a is the sum of every
//! line's image through the window", so solving them removes the neighbours' leakage exactly
//! when the signal is those lines. The Gram matrix comes in closed form from the window's
//! own transform (a cosine-sum window: sums of Dirichlet kernels), and the right-hand side is
//! the windowed transform already formed for the windowed amplitudes, so the fit costs a
//! small dense solve and no pass over the signal.

use nalgebra::{DMatrix, DVector};
use rustfft::num_complex::Complex;

use super::window::{Window, WindowKind};

/// Frequencies closer than this many bins are one frequency (the same line named twice, as
/// the seed's 3 f_m1 and 5 f_m2), sharing one fitted amplitude.
const COINCIDENT_BINS: f64 = 1e-6;

/// Singular values below this fraction of the largest are dropped when the Gram matrix is
/// too ill-conditioned for Cholesky.
const RANK_TOLERANCE: f64 = 1e-12;

/// How far apart (bins) two lines must be for the window to give each an amplitude of its
/// own: half its main lobe's half-width, 1 bin for Hann and 1/2 for the rectangle. Closer
/// lines' equations are near-singular (a review found a line 0.56 bins from another read
/// 44 % low, and an absent one given its neighbour's value): they are fitted as one
/// regressor, and only the strongest is reported. Wider, it would leave unresolved the
/// runout sidebands of the seed's default window, which lie 1.1 bins from other sidebands
/// and are resolved there (tested against a 16x longer window).
pub fn resolution_bins(kind: WindowKind) -> f64 {
    match kind {
        WindowKind::Hann => 1.0,
        WindowKind::Rectangular => 0.5,
    }
}

/// The fitted amplitude of each line at `omega[l]` (radians per sample), from `dtft[l]` =
/// sum_n w_n y_n exp(-i omega_l n) of the mean-removed signal y and the window `window`.
///
/// Lines closer than [`resolution_bins`] to each other form a cluster, fitted as one
/// regressor at its member with the largest windowed transform (so that its content does not
/// leak into the other lines' fits); that member carries the fitted amplitude, the others get
/// NaN: the window cannot tell them from it. A cluster within [`resolution_bins`] of 0 Hz or
/// Nyquist (or beyond) is all NaN.
pub(crate) fn fit_line_amplitudes(
    window: &Window,
    omega: &[f64],
    dtft: &[Complex<f64>],
) -> Vec<f64> {
    let n = window.len();
    let bin = std::f64::consts::TAU / n as f64;
    let reach = resolution_bins(window.kind) * bin;
    let clusters = clusters(omega, reach);
    // One regressor per cluster, at its strongest member.
    let (mut centres, mut rhs) = (Vec::new(), Vec::new());
    let mut regressor = vec![None; omega.len()];
    let mut resolved = vec![false; omega.len()];
    for members in &clusters {
        let w = omega[members[0]];
        if !(w > reach && w < std::f64::consts::PI - reach) {
            continue;
        }
        let strongest = *members
            .iter()
            .max_by(|a, b| dtft[**a].norm().total_cmp(&dtft[**b].norm()))
            .expect("a cluster has a member");
        // The cluster's fit is its strongest member's (the mesh tone beside its sidebands),
        // and that of the same frequency under other names; the rest are unresolved.
        for m in members {
            regressor[*m] = Some(centres.len());
            resolved[*m] = (omega[*m] - omega[strongest]).abs() < COINCIDENT_BINS * bin;
        }
        centres.push(omega[strongest]);
        rhs.push(dtft[strongest]);
    }
    let coefficients = solve(&gram(window.kind, n, &centres), &right_hand_side(&rhs));
    regressor
        .iter()
        .zip(&resolved)
        .map(|(g, &ok)| match (g, ok) {
            (Some(g), true) => coefficients[1 + 2 * g].hypot(coefficients[2 + 2 * g]),
            _ => f64::NAN,
        })
        .collect()
}

/// The lines grouped into clusters whose neighbours lie closer than `reach` (radians per
/// sample), each cluster in increasing frequency.
fn clusters(omega: &[f64], reach: f64) -> Vec<Vec<usize>> {
    let mut order: Vec<usize> = (0..omega.len()).collect();
    order.sort_by(|a, b| omega[*a].total_cmp(&omega[*b]));
    let mut out: Vec<Vec<usize>> = Vec::new();
    for i in order {
        match out.last_mut() {
            Some(c) if omega[i] - omega[*c.last().expect("nonempty")] < reach => c.push(i),
            _ => out.push(vec![i]),
        }
    }
    out
}

/// The weighted Gram matrix of [1, cos(w_1 n), sin(w_1 n), cos(w_2 n), ...] over the window.
fn gram(kind: WindowKind, n: usize, omega: &[f64]) -> DMatrix<f64> {
    let size = 1 + 2 * omega.len();
    // sum w cos(nu n) = Re W(nu), sum w sin(nu n) = -Im W(nu); W(-nu) = conj W(nu) for a
    // real window, so each pair needs W at its difference and its sum only.
    let w = |nu: f64| window_transform(kind, n, nu);
    let mut g = DMatrix::zeros(size, size);
    g[(0, 0)] = w(0.0).re;
    for (a, &wa) in omega.iter().enumerate() {
        let (ca, sa) = (1 + 2 * a, 2 + 2 * a);
        let at = w(wa);
        g[(0, ca)] = at.re;
        g[(0, sa)] = -at.im;
        for (b, &wb) in omega.iter().enumerate().skip(a) {
            let (cb, sb) = (1 + 2 * b, 2 + 2 * b);
            let (diff, sum) = (w(wa - wb), w(wa + wb));
            g[(ca, cb)] = 0.5 * (diff.re + sum.re);
            g[(sa, sb)] = 0.5 * (diff.re - sum.re);
            // cos(a) sin(b) = (sin(b + a) + sin(b - a)) / 2, and its mirror; S(-nu) = -S(nu).
            let (s_sum, s_diff) = (-sum.im, -diff.im);
            g[(ca, sb)] = 0.5 * (s_sum - s_diff);
            g[(sa, cb)] = 0.5 * (s_sum + s_diff);
        }
    }
    // The upper triangle is filled; mirror it.
    for i in 0..size {
        for j in 0..i {
            g[(i, j)] = g[(j, i)];
        }
    }
    g
}

/// [sum w y, sum w y cos(w_1 n), sum w y sin(w_1 n), ...] from the windowed transforms.
fn right_hand_side(dtft: &[Complex<f64>]) -> DVector<f64> {
    let mut r = DVector::zeros(1 + 2 * dtft.len());
    for (l, y) in dtft.iter().enumerate() {
        r[1 + 2 * l] = y.re;
        r[2 + 2 * l] = -y.im;
    }
    r
}

/// G x = r by Cholesky, or by a truncated SVD where G is too ill-conditioned for it.
fn solve(g: &DMatrix<f64>, r: &DVector<f64>) -> DVector<f64> {
    if let Some(ch) = g.clone().cholesky() {
        let x = ch.solve(r);
        if x.iter().all(|v| v.is_finite()) {
            return x;
        }
    }
    let svd = g.clone().svd(true, true);
    let smax = svd.singular_values.max();
    svd.solve(r, RANK_TOLERANCE * smax)
        .unwrap_or_else(|_| DVector::from_element(r.len(), f64::NAN))
}

/// W(nu) = sum_{n < N} w_n exp(-i nu n) of the window, in closed form: the periodic Hann
/// window 1/2 - 1/2 cos(2 pi n / N) is 1/2 D(nu) - 1/4 D(nu - 2 pi / N) - 1/4 D(nu + 2 pi / N)
/// with the Dirichlet sum D (Harris, "On the use of windows for harmonic analysis with the
/// discrete Fourier transform", Proc. IEEE 66, 1978).
pub(crate) fn window_transform(kind: WindowKind, n: usize, nu: f64) -> Complex<f64> {
    let bin = std::f64::consts::TAU / n as f64;
    match kind {
        WindowKind::Rectangular => dirichlet(n, nu),
        WindowKind::Hann => {
            dirichlet(n, nu) * 0.5 - (dirichlet(n, nu - bin) + dirichlet(n, nu + bin)) * 0.25
        }
    }
}

/// D(nu) = sum_{n < N} exp(-i nu n) = exp(-i nu (N - 1) / 2) sin(N nu / 2) / sin(nu / 2).
fn dirichlet(n: usize, nu: f64) -> Complex<f64> {
    // 2 pi-periodic: reduce to (-pi, pi], where only nu = 0 is the removable point.
    let nu = nu - std::f64::consts::TAU * (nu / std::f64::consts::TAU).round();
    let len = n as f64;
    let half = 0.5 * nu;
    let ratio = if half.abs() < 1e-9 {
        // sin(N x) / sin(x) = N (1 - (N^2 - 1) x^2 / 6 + ...)
        len * (1.0 - (len * len - 1.0) * half * half / 6.0)
    } else {
        (len * half).sin() / half.sin()
    };
    Complex::from_polar(ratio, -half * (len - 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_closed_form_window_transform_is_the_sum() {
        for kind in [WindowKind::Hann, WindowKind::Rectangular] {
            let n = 512;
            let w = Window::new(kind, n);
            for nu in [0.0, 1e-7, 0.003, 0.0123, 1.0, 2.9, -0.7, 3.1, 6.2] {
                let direct: Complex<f64> = w
                    .coeffs
                    .iter()
                    .enumerate()
                    .map(|(i, c)| Complex::from_polar(*c, -nu * i as f64))
                    .sum();
                let closed = window_transform(kind, n, nu);
                assert!(
                    (direct - closed).norm() < 1e-9 * w.sum,
                    "{kind:?} at {nu}: {direct} against {closed}"
                );
            }
        }
    }
}
