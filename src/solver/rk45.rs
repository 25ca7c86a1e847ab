//! Explicit Runge-Kutta 5(4) stepper with SciPy's step-size control (`_ivp/rk.py`).

use nalgebra::SVector;

use super::control::{combine, combine_leading, offset_combine, step_until_accepted, Attempt};
use super::norm::{scaled_rms, select_initial_step};
use super::tableau::{RkTableau, DORMAND_PRINCE_54};
use super::{DenseOutput, ErrorNorm, OdeSystem, SolverStats, StepError, Stepper, StepperOptions};

pub(super) const STAGES: usize = 6;
pub(super) const K_ROWS: usize = 7;
const DENSE_TERMS: usize = 4;

/// One step of size `h` from (t, y), the core of the method; usable alone with a fixed step
/// (the convergence tests do). On entry `k[0]` must hold f(t, y); on return `k` holds every
/// stage derivative, the last being f(t + h, y_new). Returns (y_new, error estimate), the
/// estimate being h sum e_i K_i, the difference to the embedded 4th-order solution.
#[inline(always)]
pub fn rk_step<const N: usize, S: OdeSystem<N>>(
    sys: &S,
    tableau: &RkTableau<STAGES, K_ROWS, DENSE_TERMS>,
    t: f64,
    y: &SVector<f64, N>,
    h: f64,
    k: &mut [SVector<f64, N>; K_ROWS],
) -> (SVector<f64, N>, SVector<f64, N>) {
    let y_new = rk_solution(sys, tableau, t, y, h, k);
    (y_new, combine(&k[..], &tableau.e, h))
}

/// The stages and the 5th-order solution of [`rk_step`], without the error estimate.
///
/// The stages are spelled out with constant indices so that, with the tableau a constant,
/// every stage sum has a fixed length and fixed weights, unrolled with its zeros dropped.
#[inline(always)]
pub(crate) fn rk_solution<const N: usize, S: OdeSystem<N>>(
    sys: &S,
    tableau: &RkTableau<STAGES, K_ROWS, DENSE_TERMS>,
    t: f64,
    y: &SVector<f64, N>,
    h: f64,
    k: &mut [SVector<f64, N>; K_ROWS],
) -> SVector<f64, N> {
    stage::<N, S, 1>(sys, tableau, t, y, h, k);
    stage::<N, S, 2>(sys, tableau, t, y, h, k);
    stage::<N, S, 3>(sys, tableau, t, y, h, k);
    stage::<N, S, 4>(sys, tableau, t, y, h, k);
    stage::<N, S, 5>(sys, tableau, t, y, h, k);
    let y_new = offset_combine(y, &k[..STAGES], &tableau.b, h);
    k[STAGES] = sys.rhs(t + h, &y_new);
    y_new
}

/// Stage `I` of a step: k[I] = f(t + c_I h, y + h sum_{j<I} a_Ij k_j).
#[inline(always)]
fn stage<const N: usize, S: OdeSystem<N>, const I: usize>(
    sys: &S,
    tableau: &RkTableau<STAGES, K_ROWS, DENSE_TERMS>,
    t: f64,
    y: &SVector<f64, N>,
    h: f64,
    k: &mut [SVector<f64, N>; K_ROWS],
) {
    let stage_y = offset_combine(y, &k[..I], &tableau.a[I][..I], h);
    k[I] = sys.rhs(t + tableau.c[I] * h, &stage_y);
}

/// error_norm^exponent for the step-size factor. The factor needs about three digits, and
/// single-precision `powf` is several times cheaper than double (it was a tenth of a run).
#[inline]
pub(super) fn step_factor_power(error_norm: f64, exponent: f64) -> f64 {
    f64::from((error_norm as f32).powf(exponent as f32))
}

/// Quartic interpolant of one Dormand-Prince step (SciPy `RkDenseOutput`):
/// y(t_old + x h) = y_old + h sum_k K_k sum_j P_kj x^(j+1). The weights are evaluated per
/// output time rather than folding K into Q = K^T P per step: at the usual output rates a
/// step holds about one sample, and this costs a third of the arithmetic.
#[derive(Debug, Clone)]
pub struct Rk45Interpolant<const N: usize> {
    t_old: f64,
    h: f64,
    y_old: SVector<f64, N>,
    /// The state at the step's end (for the stepper's current buffer, its state: an accepted
    /// attempt's state is written once, where it stays).
    y_end: SVector<f64, N>,
    /// Stage derivatives of the step.
    k: [SVector<f64, N>; K_ROWS],
}

impl<const N: usize> Rk45Interpolant<N> {
    /// The interpolant of the step of size `h` from (`t_old`, `y_old`) with stages `k`.
    pub(super) fn from_parts(
        t_old: f64,
        h: f64,
        y_old: SVector<f64, N>,
        y_end: SVector<f64, N>,
        k: [SVector<f64, N>; K_ROWS],
    ) -> Self {
        Rk45Interpolant {
            t_old,
            h,
            y_old,
            y_end,
            k,
        }
    }
}

impl<const N: usize> DenseOutput<N> for Rk45Interpolant<N> {
    #[inline(always)]
    fn eval(&self, t: f64) -> SVector<f64, N> {
        let x = (t - self.t_old) / self.h;
        let mut acc = [0.0; N];
        for (kr, p) in self.k.iter().zip(DORMAND_PRINCE_54.p.iter()) {
            let w = x * (p[0] + x * (p[1] + x * (p[2] + x * p[3])));
            if w != 0.0 {
                for (a, v) in acc.iter_mut().zip(kr.iter()) {
                    *a += w * v;
                }
            }
        }
        self.y_old + SVector::from(acc) * self.h
    }

    #[inline]
    fn eval_leading(&self, t: f64, n: usize) -> SVector<f64, N> {
        if n >= N {
            return self.eval(t);
        }
        let x = (t - self.t_old) / self.h;
        let mut out = SVector::<f64, N>::zeros();
        let head = &mut out.as_mut_slice()[..n];
        head.copy_from_slice(&self.y_old.as_slice()[..n]);
        for (kr, p) in self.k.iter().zip(DORMAND_PRINCE_54.p.iter()) {
            let w = self.h * x * (p[0] + x * (p[1] + x * (p[2] + x * p[3])));
            if w != 0.0 {
                for (a, v) in head.iter_mut().zip(&kr.as_slice()[..n]) {
                    *a += w * v;
                }
            }
        }
        out
    }
}

/// Dormand-Prince 5(4) with local extrapolation and SciPy's step control.
///
/// Two interpolant buffers alternate: attempts write their stages into the spare one, and an
/// accepted step makes it current, so the last step's dense output survives a rejected
/// attempt and no stage data is copied.
pub struct Rk45<'a, S, const N: usize> {
    sys: &'a S,
    opts: StepperOptions,
    t: f64,
    /// f(t, y), carried over from the last stage (first same as last).
    f: SVector<f64, N>,
    /// Proposed size of the next step.
    h_abs: f64,
    buffers: [Rk45Interpolant<N>; 2],
    current: usize,
    stats: SolverStats,
}

impl<'a, S: OdeSystem<N>, const N: usize> Rk45<'a, S, N> {
    pub const TABLEAU: RkTableau<STAGES, K_ROWS, DENSE_TERMS> = DORMAND_PRINCE_54;

    pub fn new(sys: &'a S, t0: f64, y0: SVector<f64, N>, opts: StepperOptions) -> Self {
        assert_eq!(
            opts.error_norm,
            ErrorNorm::Rms,
            "the interleaved error norm is DOP853's only"
        );
        let f = sys.rhs(t0, &y0);
        let mut stats = SolverStats {
            rhs_evals: 1,
            ..SolverStats::default()
        };
        let h_abs = opts.first_step.unwrap_or_else(|| {
            stats.rhs_evals += 1;
            let order = Self::TABLEAU.error_estimator_order;
            let rhs = |t, y: &SVector<f64, N>| sys.rhs(t, y);
            select_initial_step(rhs, t0, &y0, &f, order, opts.rtol, opts.atol)
        });
        let empty = Rk45Interpolant {
            t_old: t0,
            h: 1.0,
            y_old: y0,
            y_end: y0,
            k: [SVector::zeros(); K_ROWS],
        };
        Rk45 {
            sys,
            opts,
            t: t0,
            f,
            h_abs: h_abs.min(opts.max_step),
            buffers: [empty.clone(), empty],
            current: 0,
            stats,
        }
    }
}

impl<S: OdeSystem<N>, const N: usize> Rk45<'_, S, N> {
    /// f(t0, y0), the first step's size and the evaluations they took: what a lane of
    /// `lanes::integrate_lanes` starts from, so that it starts as this stepper does.
    pub(super) fn start_state(&self) -> (SVector<f64, N>, f64, SolverStats) {
        (self.f, self.h_abs, self.stats)
    }
}

impl<S: OdeSystem<N>, const N: usize> super::Restart<N> for Rk45<'_, S, N> {
    /// The step size carries over: a switch changes the field, not its time scale.
    fn restart(&mut self, t: f64, y: SVector<f64, N>) {
        self.t = t;
        self.buffers[self.current].y_end = y;
        self.f = self.sys.rhs(t, &y);
        self.stats.rhs_evals += 1;
    }
}

impl<S: OdeSystem<N>, const N: usize> Attempt for Rk45<'_, S, N> {
    /// One attempt into the spare interpolant buffer and `y_trial`: the error norm.
    #[inline(always)]
    fn attempt(&mut self, h: f64) -> f64 {
        let [a, b] = &mut self.buffers;
        let (now, spare) = if self.current == 0 { (a, b) } else { (b, a) };
        let (y, k) = (&now.y_end, &mut spare.k);
        k[0] = self.f;
        let y_new = rk_solution(self.sys, &Self::TABLEAU, self.t, y, h, k);
        // Only the components the norm reads (the variational equations' sensitivities are
        // carried, not controlled: nine tenths of their error sums would be wasted).
        let error = combine_leading(&k[..], &Self::TABLEAU.e, h, self.opts.error_components);
        self.stats.rhs_evals += STAGES as u64;
        let (rtol, atol) = (self.opts.rtol, self.opts.atol);
        let norm = scaled_rms(&error, y, &y_new, rtol, atol, self.opts.error_components);
        spare.y_end = y_new;
        norm
    }
}

impl<S: OdeSystem<N>, const N: usize> Stepper<N> for Rk45<'_, S, N> {
    type Interpolant = Rk45Interpolant<N>;

    fn t(&self) -> f64 {
        self.t
    }
    fn y(&self) -> &SVector<f64, N> {
        &self.buffers[self.current].y_end
    }
    fn t_prev(&self) -> f64 {
        self.buffers[self.current].t_old
    }
    fn dense_output(&mut self) -> &Rk45Interpolant<N> {
        &self.buffers[self.current]
    }
    fn stats(&self) -> SolverStats {
        self.stats
    }

    #[inline(always)]
    fn step(&mut self, t_bound: f64) -> Result<(), StepError> {
        let t = self.t;
        let exponent = -1.0 / f64::from(Self::TABLEAU.error_estimator_order + 1);
        let spare = 1 - self.current;
        let (h_abs, max_step) = (self.h_abs, self.opts.max_step);
        let (found, rejected) = step_until_accepted(
            t,
            t_bound,
            h_abs,
            max_step,
            |e| step_factor_power(e, exponent),
            self,
        );
        self.stats.rejected_steps += rejected;
        let step = found?;
        let y_old = self.buffers[self.current].y_end;
        let dense = &mut self.buffers[spare];
        dense.t_old = t;
        dense.h = step.h;
        dense.y_old = y_old;
        self.f = dense.k[STAGES];
        self.current = spare;
        self.t = step.t_new;
        self.h_abs = step.h_abs_next;
        self.stats.steps += 1;
        Ok(())
    }
}
