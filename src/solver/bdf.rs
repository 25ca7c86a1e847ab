//! Variable-order BDF stepper, a line-by-line port of SciPy's `_ivp/bdf.py`: quasi-constant
//! step size in the backward-difference representation, orders 1-5, NDF modification
//! (Shampine and Reichelt, "The MATLAB ODE suite", SIAM J. Sci. Comput. 18, 1997).

use nalgebra::{SMatrix, SVector};

use super::control::Rejection;
use super::linalg::DenseLu;

use super::norm::{error_scale, rms_norm, select_initial_step};
use super::{
    min_step, DenseOutput, ErrorNorm, JacobianPolicy, OdeSystem, SolverStats, StepError, Stepper,
    StepperOptions,
};

/// Highest BDF order.
pub const BDF_MAX_ORDER: usize = 5;
/// Newton iterations per attempt before the step is declared non-convergent.
const NEWTON_MAXITER: usize = 4;
/// Smallest factor a step may shrink by after an error-test failure.
const MIN_FACTOR: f64 = 0.2;
/// Largest factor a step may grow by at an order/step change.
const MAX_FACTOR: f64 = 10.0;
/// NDF coefficients kappa_k (Shampine and Reichelt, Table 1; SciPy's values).
const KAPPA: [f64; BDF_MAX_ORDER + 1] = [0.0, -0.1850, -1.0 / 9.0, -0.0823, -0.0415, 0.0];
/// Number of stored differences: orders 0..=MAX_ORDER plus two for order raising.
const N_DIFF: usize = BDF_MAX_ORDER + 3;

type Square<const N: usize> = SMatrix<f64, N, N>;
type Small = [[f64; BDF_MAX_ORDER + 1]; BDF_MAX_ORDER + 1];

/// gamma_k = sum_{j=1..k} 1/j.
fn gamma(k: usize) -> f64 {
    (1..=k).map(|j| 1.0 / j as f64).sum()
}

/// alpha_k = (1 - kappa_k) gamma_k.
fn alpha(k: usize) -> f64 {
    (1.0 - KAPPA[k]) * gamma(k)
}

/// Error constant of order k: kappa_k gamma_k + 1/(k+1).
fn error_const(k: usize) -> f64 {
    KAPPA[k] * gamma(k) + 1.0 / (k as f64 + 1.0)
}

/// SciPy `compute_R`: the matrix that rescales differences when h changes by `factor`.
#[allow(clippy::needless_range_loop)] // index form mirrors SciPy's matrix algebra
fn compute_r(order: usize, factor: f64) -> Small {
    let mut m = [[0.0; BDF_MAX_ORDER + 1]; BDF_MAX_ORDER + 1];
    for j in 0..=order {
        m[0][j] = 1.0;
    }
    for i in 1..=order {
        for j in 1..=order {
            m[i][j] = (i as f64 - 1.0 - factor * j as f64) / i as f64;
        }
    }
    for i in 1..=order {
        for j in 0..=order {
            m[i][j] *= m[i - 1][j];
        }
    }
    m
}

/// SciPy `change_D`: re-expresses the differences for a step size scaled by `factor`.
fn change_differences<const N: usize>(
    d: &mut [SVector<f64, N>; N_DIFF],
    order: usize,
    factor: f64,
) {
    let r = compute_r(order, factor);
    let u = compute_r(order, 1.0);
    let mut ru = [[0.0; BDF_MAX_ORDER + 1]; BDF_MAX_ORDER + 1];
    for i in 0..=order {
        for j in 0..=order {
            ru[i][j] = (0..=order).map(|k| r[i][k] * u[k][j]).sum();
        }
    }
    let old: Vec<SVector<f64, N>> = d[..=order].to_vec();
    for (i, di) in d.iter_mut().enumerate().take(order + 1) {
        *di = SVector::zeros();
        for (j, dj) in old.iter().enumerate() {
            di.axpy(ru[j][i], dj, 1.0);
        }
    }
}

/// Interpolant over the last step (SciPy `BdfDenseOutput`).
#[derive(Debug, Clone)]
pub struct BdfInterpolant<const N: usize> {
    t: f64,
    h: f64,
    order: usize,
    d: [SVector<f64, N>; BDF_MAX_ORDER + 1],
}

impl<const N: usize> DenseOutput<N> for BdfInterpolant<N> {
    fn eval(&self, t: f64) -> SVector<f64, N> {
        let mut y = self.d[0];
        let mut p = 1.0;
        for j in 0..self.order {
            let shift = self.t - self.h * j as f64;
            p *= (t - shift) / (self.h * (j as f64 + 1.0));
            y.axpy(p, &self.d[j + 1], 1.0);
        }
        y
    }
}

/// Variable-order BDF (NDF) stepper.
pub struct Bdf<'a, S, const N: usize> {
    sys: &'a S,
    opts: StepperOptions,
    t: f64,
    y: SVector<f64, N>,
    t_prev: f64,
    h_abs: f64,
    order: usize,
    n_equal_steps: usize,
    newton_tol: f64,
    d: [SVector<f64, N>; N_DIFF],
    jac: Square<N>,
    lu: Option<DenseLu<N>>,
    dense: BdfInterpolant<N>,
    stats: SolverStats,
}

/// Outcome of the Newton iteration for one step attempt.
struct NewtonResult<const N: usize> {
    converged: bool,
    iterations: usize,
    y: SVector<f64, N>,
    d: SVector<f64, N>,
}

impl<'a, S: OdeSystem<N>, const N: usize> Bdf<'a, S, N> {
    pub fn new(sys: &'a S, t0: f64, y0: SVector<f64, N>, opts: StepperOptions) -> Self {
        assert_eq!(
            opts.error_norm,
            ErrorNorm::Rms,
            "the interleaved error norm is DOP853's only"
        );
        let f0 = sys.rhs(t0, &y0);
        let mut stats = SolverStats {
            rhs_evals: 1,
            jacobian_evals: 1,
            ..SolverStats::default()
        };
        let h_abs = opts
            .first_step
            .unwrap_or_else(|| {
                stats.rhs_evals += 1;
                let rhs = |t, y: &SVector<f64, N>| sys.rhs(t, y);
                select_initial_step(rhs, t0, &y0, &f0, 1, opts.rtol, opts.atol)
            })
            .min(opts.max_step);
        let mut d = [SVector::<f64, N>::zeros(); N_DIFF];
        d[0] = y0;
        d[1] = f0 * h_abs;
        let newton_tol = (10.0 * f64::EPSILON / opts.rtol).max(0.03f64.min(opts.rtol.sqrt()));
        Bdf {
            sys,
            opts,
            t: t0,
            y: y0,
            t_prev: t0,
            h_abs,
            order: 1,
            n_equal_steps: 0,
            newton_tol,
            jac: sys.jacobian(t0, &y0),
            lu: None,
            dense: BdfInterpolant {
                t: t0,
                h: h_abs,
                order: 0,
                d: [y0; BDF_MAX_ORDER + 1],
            },
            d,
            stats,
        }
    }

    /// Current order (1-5).
    pub fn order(&self) -> usize {
        self.order
    }

    /// Starts from an exact history instead of the order-1 start-up: `history[j]` must be the
    /// solution at `t0 - j h` for j = 0..=order. The order and step then stay fixed until the
    /// step controller changes them. Used to measure each formula's order of accuracy.
    pub fn with_history(
        sys: &'a S,
        t0: f64,
        h: f64,
        history: &[SVector<f64, N>],
        opts: StepperOptions,
    ) -> Self {
        let order = history.len() - 1;
        assert!((1..=BDF_MAX_ORDER).contains(&order), "order must be 1-5");
        let mut s = Self::new(
            sys,
            t0,
            history[0],
            StepperOptions {
                first_step: Some(h),
                ..opts
            },
        );
        // Backward differences: nabla^k y_n.
        let mut table: Vec<SVector<f64, N>> = history.to_vec();
        for k in 0..=order {
            s.d[k] = table[0];
            for j in 0..table.len() - 1 {
                table[j] = table[j] - table[j + 1];
            }
            table.pop();
        }
        s.order = order;
        s.h_abs = h;
        s
    }

    fn solve_system(
        &mut self,
        t_new: f64,
        y_predict: &SVector<f64, N>,
        c: f64,
        psi: &SVector<f64, N>,
        scale: &SVector<f64, N>,
    ) -> NewtonResult<N> {
        let lu = self.lu.as_ref().expect("LU factorised before Newton");
        let mut d = SVector::<f64, N>::zeros();
        let mut y = *y_predict;
        let mut dy_norm_old: Option<f64> = None;
        let mut converged = false;
        let mut k = 0;
        while k < NEWTON_MAXITER {
            let f = self.sys.rhs(t_new, &y);
            self.stats.rhs_evals += 1;
            if !f.iter().all(|v| v.is_finite()) {
                break;
            }
            let dy = lu.solve(&(f * c - psi - d));
            let dy_norm = rms_norm(&dy, scale);
            let rate = dy_norm_old.map(|old| dy_norm / old);
            if let Some(rate) = rate {
                let remaining = (NEWTON_MAXITER - k) as i32;
                if rate >= 1.0 || rate.powi(remaining) / (1.0 - rate) * dy_norm > self.newton_tol {
                    break;
                }
            }
            y += dy;
            d += dy;
            if dy_norm == 0.0 || rate.is_some_and(|r| r / (1.0 - r) * dy_norm < self.newton_tol) {
                converged = true;
                break;
            }
            dy_norm_old = Some(dy_norm);
            k += 1;
        }
        NewtonResult {
            converged,
            iterations: (k + 1).min(NEWTON_MAXITER),
            y,
            d,
        }
    }

    /// Factorises I - c J; false when that matrix is singular.
    fn factorise(&mut self, c: f64) -> bool {
        let m = Square::<N>::identity() - self.jac * c;
        self.lu = DenseLu::new(m);
        self.stats.lu_decompositions += 1;
        self.lu.is_some()
    }
}

impl<S: OdeSystem<N>, const N: usize> super::Restart<N> for Bdf<'_, S, N> {
    /// Back to order 1 with a fresh initial step (the differences describe the old field) and
    /// the new piece's Jacobian.
    fn restart(&mut self, t: f64, y: SVector<f64, N>) {
        let f = self.sys.rhs(t, &y);
        let (rtol, atol) = (self.opts.rtol, self.opts.atol);
        let rhs = |t, y: &SVector<f64, N>| self.sys.rhs(t, y);
        let h_abs = select_initial_step(rhs, t, &y, &f, 1, rtol, atol)
            .min(self.opts.max_step)
            .min(self.h_abs);
        self.stats.rhs_evals += 2;
        self.t = t;
        self.t_prev = t;
        self.y = y;
        self.h_abs = h_abs;
        self.order = 1;
        self.n_equal_steps = 0;
        self.d = [SVector::zeros(); N_DIFF];
        self.d[0] = y;
        self.d[1] = f * h_abs;
        self.jac = self.sys.jacobian(t, &y);
        self.stats.jacobian_evals += 1;
        self.lu = None;
    }
}

impl<S: OdeSystem<N>, const N: usize> Stepper<N> for Bdf<'_, S, N> {
    type Interpolant = BdfInterpolant<N>;

    fn t(&self) -> f64 {
        self.t
    }
    fn y(&self) -> &SVector<f64, N> {
        &self.y
    }
    fn t_prev(&self) -> f64 {
        self.t_prev
    }
    fn dense_output(&mut self) -> &BdfInterpolant<N> {
        &self.dense
    }
    fn stats(&self) -> SolverStats {
        self.stats
    }

    fn step(&mut self, t_bound: f64) -> Result<(), StepError> {
        let t = self.t;
        let floor = min_step(t);
        let (rtol, atol) = (self.opts.rtol, self.opts.atol);
        let mut h_abs = self.h_abs;
        if h_abs > self.opts.max_step {
            change_differences(&mut self.d, self.order, self.opts.max_step / h_abs);
            h_abs = self.opts.max_step;
            self.n_equal_steps = 0;
        } else if h_abs < floor {
            change_differences(&mut self.d, self.order, floor / h_abs);
            h_abs = floor;
            self.n_equal_steps = 0;
        }
        let order = self.order;
        let mut rejection = Rejection::None;
        let (t_new, y_new, d, error_norm, safety, scale) = loop {
            if h_abs < floor {
                return Err(rejection.below_floor(t, h_abs));
            }
            let mut t_new = t + h_abs;
            if t_new > t_bound {
                t_new = t_bound;
                change_differences(&mut self.d, order, (t_new - t).abs() / h_abs);
                self.n_equal_steps = 0;
                self.lu = None;
            }
            h_abs = (t_new - t).abs();
            let h = t_new - t;
            let y_predict: SVector<f64, N> = self.d[..=order].iter().sum();
            let scale = y_predict.map(|y| atol + rtol * y.abs());
            let mut psi = SVector::<f64, N>::zeros();
            for k in 1..=order {
                psi.axpy(gamma(k), &self.d[k], 1.0);
            }
            psi /= alpha(order);
            let c = h / alpha(order);
            let mut current_jac = false;
            if self.opts.jacobian == JacobianPolicy::EveryStep {
                self.jac = self.sys.jacobian(t_new, &y_predict);
                self.stats.jacobian_evals += 1;
                self.lu = None;
                current_jac = true;
            }
            let result = loop {
                if self.lu.is_none() && !self.factorise(c) {
                    return Err(StepError::SingularMatrix { t });
                }
                let r = self.solve_system(t_new, &y_predict, c, &psi, &scale);
                if r.converged || current_jac {
                    break r;
                }
                self.jac = self.sys.jacobian(t_new, &y_predict);
                self.stats.jacobian_evals += 1;
                self.lu = None;
                current_jac = true;
            };
            // A Newton iterate that overflowed is a failed iteration, as in SciPy: the step
            // is halved and tried again (the run fails only at the floor).
            let finite = result.y.iter().all(|v| v.is_finite());
            if !result.converged || !finite {
                rejection = if finite {
                    Rejection::Error
                } else {
                    Rejection::NonFinite
                };
                h_abs *= 0.5;
                change_differences(&mut self.d, order, 0.5);
                self.n_equal_steps = 0;
                self.lu = None;
                self.stats.rejected_steps += 1;
                continue;
            }
            let iters = result.iterations as f64;
            let maxit = NEWTON_MAXITER as f64;
            let safety = 0.9 * (2.0 * maxit + 1.0) / (2.0 * maxit + iters);
            let scale = error_scale(&result.y, &result.y, rtol, atol);
            let error_norm = rms_norm(&(result.d * error_const(order)), &scale);
            // A non-finite norm is rejected with the least factor (its power is NaN or 0).
            if error_norm > 1.0 || error_norm.is_nan() {
                rejection = Rejection::of(error_norm);
                let factor = MIN_FACTOR.max(safety * error_norm.powf(-1.0 / (order as f64 + 1.0)));
                h_abs *= factor;
                change_differences(&mut self.d, order, factor);
                self.n_equal_steps = 0;
                self.stats.rejected_steps += 1;
                // Newton converged, so the LU stays (as in SciPy).
                continue;
            }
            break (t_new, result.y, result.d, error_norm, safety, scale);
        };

        self.stats.steps += 1;
        self.n_equal_steps += 1;
        self.t_prev = t;
        self.t = t_new;
        self.y = y_new;
        self.h_abs = h_abs;

        // Update the differences with the new point.
        self.d[order + 2] = d - self.d[order + 1];
        self.d[order + 1] = d;
        for i in (0..=order).rev() {
            let next = self.d[i + 1];
            self.d[i] += next;
        }

        if self.n_equal_steps > order {
            let norm_at = |k: usize, v: &SVector<f64, N>| rms_norm(&(v * error_const(k)), &scale);
            let error_m = if order > 1 {
                norm_at(order - 1, &self.d[order])
            } else {
                f64::INFINITY
            };
            let error_p = if order < BDF_MAX_ORDER {
                norm_at(order + 1, &self.d[order + 2])
            } else {
                f64::INFINITY
            };
            let norms = [error_m, error_norm, error_p];
            let factors: Vec<f64> = norms
                .iter()
                .enumerate()
                .map(|(i, e)| e.powf(-1.0 / (order + i) as f64))
                .collect();
            // argmax, first maximum on ties as numpy does.
            let (best, max_factor) =
                factors
                    .iter()
                    .enumerate()
                    .fold(
                        (0, f64::NEG_INFINITY),
                        |acc, (i, &f)| if f > acc.1 { (i, f) } else { acc },
                    );
            let new_order = order + best - 1;
            let factor = MAX_FACTOR.min(safety * max_factor);
            self.order = new_order;
            self.h_abs *= factor;
            change_differences(&mut self.d, new_order, factor);
            self.n_equal_steps = 0;
            self.lu = None;
        }

        let mut dd = [SVector::<f64, N>::zeros(); BDF_MAX_ORDER + 1];
        dd[..=self.order].copy_from_slice(&self.d[..=self.order]);
        self.dense = BdfInterpolant {
            t: self.t,
            h: self.h_abs,
            order: self.order,
            d: dd,
        };
        Ok(())
    }
}
