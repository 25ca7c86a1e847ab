//! The largest value of a smooth function of the state on a step ([`refine_max`]), read from
//! the step's interpolant that an [`super::OnStep`] observer is handed. A peak tooth force read from samples is low by the share of the
//! peak that falls between them; read from each step's interpolant it is the solution's own
//! to the interpolant's accuracy.

/// Evenly spaced probes of one step, ends included.
pub const PROBES: usize = 9;
/// A refined maximum's location is settled to this share of its bracket (two probe
/// intervals, a quarter of the step). Near a maximum the value's error is quadratic in the
/// location's: 1e-5 of the bracket leaves about 1e-12 of the value for the usual step
/// (omega h < 1), far below the interpolant's accuracy, while the parabola's values still
/// differ well above rounding (tighter, Brent falls back to golden sections on noise).
const REFINE_TOL: f64 = 1e-5;
/// Evaluations one refinement may take (Brent's method needs 5-10 on a smooth peak).
const REFINE_MAX_EVALS: usize = 60;
/// A step's probed maximum more than this share of the running maximum's size (or of a
/// given scale, when larger) below it is not refined (a peak between two probes exceeds
/// them by far less).
pub const REFINE_SHARE: f64 = 0.01;

/// The probe times of a step [t0, t1], ends included.
pub(crate) fn probe_times(t0: f64, t1: f64) -> [f64; PROBES] {
    probe_times_in(t0, t1, PROBES - 1)
}

/// `intervals` + 1 evenly spaced probe times of a step [t0, t1] (1 <= intervals < PROBES),
/// ends included, in the first `intervals + 1` entries (the rest repeat t1).
pub(crate) fn probe_times_in(t0: f64, t1: f64, intervals: usize) -> [f64; PROBES] {
    debug_assert!((1..PROBES).contains(&intervals));
    let h = (t1 - t0) / intervals as f64;
    std::array::from_fn(|k| {
        if k >= intervals {
            t1
        } else {
            t0 + h * k as f64
        }
    })
}

/// The largest value of `f` on [t0, t1], `f` smooth there: probed at [`PROBES`] points, the
/// bracket around the largest probe refined by Brent's method unless that probe is more
/// than [`REFINE_SHARE`] of its size below `running` (the largest value seen so far).
#[cfg(test)]
pub(crate) fn step_max(f: impl Fn(f64) -> f64, t0: f64, t1: f64, running: f64) -> f64 {
    let times = probe_times(t0, t1);
    let values = times.map(&f);
    refine_max(f, &times, &values, running, 0.0)
}

/// The largest value of `f` on a step from values already probed at `times` (several functions of one step's
/// state then share its interpolant's evaluations).
/// The bracket is left unrefined when its best probe is more than [`REFINE_SHARE`] of
/// max(|running|, `scale`) below `running`: a scale (the size of the values' swing) keeps
/// the margin from vanishing where the extreme itself is near zero.
pub(crate) fn refine_max(
    f: impl Fn(f64) -> f64,
    times: &[f64],
    values: &[f64],
    running: f64,
    scale: f64,
) -> f64 {
    let last = times.len() - 1;
    let (best_k, best) =
        values
            .iter()
            .copied()
            .enumerate()
            .fold(
                (0, f64::NEG_INFINITY),
                |m, (k, v)| if v > m.1 { (k, v) } else { m },
            );
    let h = times[last] - times[0];
    if h <= 0.0 || h.is_nan() || best < running - REFINE_SHARE * running.abs().max(scale) {
        return best;
    }
    let (a, b) = (
        times[best_k.saturating_sub(1)],
        times[(best_k + 1).min(last)],
    );
    best.max(brent_max(f, a, b, times[best_k], best))
}

/// The largest value of `f` on [a, b] found by Brent's method (Brent 1973, "Algorithms for
/// Minimization without Derivatives", ch. 5, as SciPy's `fminbound`): parabolic steps
/// through the three best points where they behave, golden sections where not, from the
/// known point (x0, f0) until the location is settled to [`REFINE_TOL`] of b - a.
fn brent_max(f: impl Fn(f64) -> f64, a: f64, b: f64, x0: f64, f0: f64) -> f64 {
    const GOLDEN: f64 = 0.381_966_011_250_105_1; // (3 - sqrt 5) / 2
                                                 // Local coordinates u = t - a: the tolerance is then a share of the bracket, not of t.
    let g = |u: f64| -f(a + u);
    let (mut lo, mut hi) = (0.0, b - a);
    let tol = REFINE_TOL * hi;
    // x the best point, w the second best, v the previous w.
    let (mut x, mut fx) = (x0 - a, -f0);
    let (mut w, mut fw, mut v, mut fv) = (x, fx, x, fx);
    let (mut d, mut e) = (0.0f64, 0.0f64);
    for _ in 0..REFINE_MAX_EVALS {
        let xm = 0.5 * (lo + hi);
        if (x - xm).abs() <= 2.0 * tol - 0.5 * (hi - lo) {
            break;
        }
        let mut parabolic = false;
        if e.abs() > tol {
            let r = (x - w) * (fx - fv);
            let q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            let mut q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            }
            q = q.abs();
            if p.abs() < (0.5 * q * e).abs() && p > q * (lo - x) && p < q * (hi - x) {
                e = d;
                d = p / q;
                parabolic = true;
                let u = x + d;
                if u - lo < 2.0 * tol || hi - u < 2.0 * tol {
                    d = tol.copysign(xm - x);
                }
            }
        }
        if !parabolic {
            e = if x >= xm { lo - x } else { hi - x };
            d = GOLDEN * e;
        }
        let u = x + if d.abs() >= tol { d } else { tol.copysign(d) };
        let fu = g(u);
        if fu <= fx {
            if u >= x {
                lo = x;
            } else {
                hi = x;
            }
            (v, fv, w, fw, x, fx) = (w, fw, x, fx, u, fu);
        } else {
            if u < x {
                lo = u;
            } else {
                hi = u;
            }
            if fu <= fw || w == x {
                (v, fv, w, fw) = (w, fw, u, fu);
            } else if fu <= fv || v == x || v == w {
                (v, fv) = (u, fu);
            }
        }
    }
    -fx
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

    #[test]
    fn brent_settles_a_smooth_peak_in_few_evaluations() {
        // A smooth, asymmetric peak off the probes: golden sections alone took 42
        // evaluations to settle it; Brent's parabolic steps take a handful.
        let calls = std::cell::Cell::new(0);
        let peak = 0.3 + 1e-3f64.sqrt();
        let f = |t: f64| {
            calls.set(calls.get() + 1);
            (6.0 * (t - peak)).cos() + 0.2 * (t - peak).powi(3)
        };
        let m = step_max(f, 0.0, 1.0, f64::NEG_INFINITY);
        assert!((m - 1.0).abs() < 1e-13, "{m}");
        let refining = calls.get() - super::PROBES;
        assert!(refining <= 12, "{refining} evaluations");
    }

    #[test]
    fn an_extreme_near_zero_is_refined_by_the_scale_of_the_swing() {
        // A swing of 1000 whose peak, 0.3, lies between probes 9.7 below it, beside a running
        // maximum of 0: 1 % of the running value is no margin at all, and the peak was
        // missed; 1 % of the swing refines it.
        let f = |t: f64| 0.3 - 1000.0 * (t - 0.4).powi(2);
        let times = [0.0, 0.5, 1.0];
        let values = times.map(f);
        assert_eq!(super::refine_max(f, &times, &values, 0.0, 0.0), values[1]);
        let m = super::refine_max(f, &times, &values, 0.0, 1000.0);
        assert!((m - 0.3).abs() < 1e-9, "{m}");
    }
}
