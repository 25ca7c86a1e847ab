//! Explicit Runge-Kutta 8(5,3), Dormand-Prince (Hairer's DOP853), with SciPy's step control,
//! error norm and seventh-order dense output (`_ivp/rk.py`, class `DOP853`).
//!
//! At the tight tolerances of one-period solves it needs fewer right-hand sides than RK45
//! (an eighth-order step grows as tol^(1/8), a fifth-order one as tol^(1/5)); the dense
//! output costs three more evaluations, made only for steps that are sampled.

use nalgebra::SVector;

use super::control::{combine, offset_combine, step_until_accepted, Attempt};
use super::dop853_tableau::{A, B, C, D, E3, E5, INTERPOLATOR_POWER, STAGES, STAGES_EXTENDED};
use super::norm::select_initial_step;
use super::{DenseOutput, ErrorNorm, OdeSystem, SolverStats, StepError, Stepper, StepperOptions};

/// Order of the error estimator (SciPy's `error_estimator_order`).
const ERROR_ESTIMATOR_ORDER: u32 = 7;
/// Weight of the third-order estimate in the error norm (Hairer's 0.01).
const E3_WEIGHT: f64 = 0.01;

type Stages<const N: usize> = [SVector<f64, N>; STAGES_EXTENDED];

/// The seventh-order interpolant of one step: y(t_old + x h) from the rows F (SciPy's
/// `Dop853DenseOutput`).
#[derive(Debug, Clone)]
pub struct Dop853Interpolant<const N: usize> {
    t_old: f64,
    h: f64,
    y_old: SVector<f64, N>,
    f: [SVector<f64, N>; INTERPOLATOR_POWER],
}

impl<const N: usize> Dop853Interpolant<N> {
    /// End of the step the interpolant covers.
    pub fn t_end(&self) -> f64 {
        self.t_old + self.h
    }
}

impl<const N: usize> DenseOutput<N> for Dop853Interpolant<N> {
    #[inline(always)]
    fn eval(&self, t: f64) -> SVector<f64, N> {
        let x = (t - self.t_old) / self.h;
        let mut y = [0.0; N];
        for (i, row) in self.f.iter().rev().enumerate() {
            let w = if i % 2 == 0 { x } else { 1.0 - x };
            for (a, v) in y.iter_mut().zip(row.as_slice()) {
                *a = (*a + v) * w;
            }
        }
        self.y_old + SVector::from(y)
    }
}

/// The Dormand-Prince 8(5,3) stepper.
pub struct Dop853<'a, S, const N: usize> {
    sys: &'a S,
    opts: StepperOptions,
    t: f64,
    y: SVector<f64, N>,
    /// The last attempt's new state.
    y_trial: SVector<f64, N>,
    /// f(t, y) (first same as last).
    f: SVector<f64, N>,
    h_abs: f64,
    /// Stages of the last accepted step (0..=12), the extra three filled on demand.
    k: Box<Stages<N>>,
    /// Stages of the attempt in progress.
    trial: Box<Stages<N>>,
    t_old: f64,
    y_old: SVector<f64, N>,
    /// End of the last accepted step and f there (kept apart from t, y and f, which a
    /// restart after a switch moves).
    step_end: (f64, SVector<f64, N>, SVector<f64, N>),
    /// The interpolant of the last accepted step, once built.
    dense: Option<Dop853Interpolant<N>>,
    stats: SolverStats,
}

impl<'a, S: OdeSystem<N>, const N: usize> Dop853<'a, S, N> {
    pub fn new(sys: &'a S, t0: f64, y0: SVector<f64, N>, opts: StepperOptions) -> Self {
        let f = sys.rhs(t0, &y0);
        let mut stats = SolverStats {
            rhs_evals: 1,
            ..SolverStats::default()
        };
        let h_abs = opts.first_step.unwrap_or_else(|| {
            stats.rhs_evals += 1;
            let rhs = |t, y: &SVector<f64, N>| sys.rhs(t, y);
            select_initial_step(
                rhs,
                t0,
                &y0,
                &f,
                ERROR_ESTIMATOR_ORDER,
                opts.rtol,
                opts.atol,
            )
        });
        Dop853 {
            sys,
            opts,
            t: t0,
            y: y0,
            y_trial: y0,
            f,
            h_abs: h_abs.min(opts.max_step),
            k: Box::new([SVector::zeros(); STAGES_EXTENDED]),
            trial: Box::new([SVector::zeros(); STAGES_EXTENDED]),
            t_old: t0,
            y_old: y0,
            step_end: (t0, y0, f),
            dense: Some(Dop853Interpolant {
                t_old: t0,
                h: 1.0,
                y_old: y0,
                f: [SVector::zeros(); INTERPOLATOR_POWER],
            }),
            stats,
        }
    }
}

impl<S: OdeSystem<N>, const N: usize> Attempt for Dop853<'_, S, N> {
    /// One attempt of size h from (t, y) into `trial`: the new state and the error norm.
    /// The stages are spelled out one by one so that each stage sum has a constant length
    /// and constant weights: the compiler unrolls it and drops the tableau's zeros. Inlined
    /// into the caller's loop, so that the loop's CPU path ([`super::cpu`]) compiles it.
    #[inline(always)]
    fn attempt(&mut self, h: f64) -> f64 {
        let (t, y) = (self.t, self.y);
        let k = &mut *self.trial;
        k[0] = self.f;
        let sys = self.sys;
        stage::<N, S, 1>(sys, k, t, &y, h);
        stage::<N, S, 2>(sys, k, t, &y, h);
        stage::<N, S, 3>(sys, k, t, &y, h);
        stage::<N, S, 4>(sys, k, t, &y, h);
        stage::<N, S, 5>(sys, k, t, &y, h);
        stage::<N, S, 6>(sys, k, t, &y, h);
        stage::<N, S, 7>(sys, k, t, &y, h);
        stage::<N, S, 8>(sys, k, t, &y, h);
        stage::<N, S, 9>(sys, k, t, &y, h);
        stage::<N, S, 10>(sys, k, t, &y, h);
        stage::<N, S, 11>(sys, k, t, &y, h);
        let y_new = offset_combine(&y, &k[..STAGES], &B, h);
        k[STAGES] = sys.rhs(t + h, &y_new);
        self.stats.rhs_evals += STAGES as u64;
        self.y_trial = y_new;
        self.error_norm(h, &y_new)
    }
}

impl<S: OdeSystem<N>, const N: usize> Dop853<'_, S, N> {
    /// SciPy's DOP853 error norm: the fifth-order estimate, damped by the third-order one;
    /// under [`ErrorNorm::Interleaved`] the largest of the solutions' norms (NaN if any is).
    #[inline(always)]
    fn error_norm(&self, h: f64, y_new: &SVector<f64, N>) -> f64 {
        let k = &self.trial[..=STAGES];
        let err5 = combine(k, &E5, 1.0);
        let err3 = combine(k, &E3, 1.0);
        // The scaled squares first, elementwise (vector divisions), then each solution's sums
        // in component order.
        let (rtol, atol) = (self.opts.rtol, self.opts.atol);
        // The plain norm is one solution over the controlled components.
        let (solutions, controlled) = match self.opts.error_norm {
            ErrorNorm::Rms => (1, N.min(self.opts.error_components)),
            ErrorNorm::Interleaved { solutions } => (solutions, N),
        };
        let (mut q5, mut q3) = ([0.0; N], [0.0; N]);
        for i in 0..controlled {
            let (a, b) = (self.y[i].abs(), y_new[i].abs());
            let scale = atol + rtol * if a > b { a } else { b };
            q5[i] = (err5[i] / scale).powi(2);
            q3[i] = (err3[i] / scale).powi(2);
        }
        // One solution's norm from its sums over n components (0 when there is no error).
        let norm = |e5: f64, e3: f64, n: usize| {
            if e5 == 0.0 && e3 == 0.0 {
                0.0
            } else {
                h.abs() * e5 / ((e5 + E3_WEIGHT * e3) * n as f64).sqrt()
            }
        };
        if solutions == 1 {
            let (e5, e3) = q5[..controlled]
                .iter()
                .zip(&q3[..controlled])
                .fold((0.0, 0.0), |(e5, e3), (a, b)| (e5 + a, e3 + b));
            return norm(e5, e3, controlled);
        }
        let mut worst = 0.0;
        for group in (0..solutions).step_by(SOLUTION_GROUP) {
            let (e5, e3) = solution_sums(&q5, &q3, solutions, controlled, group);
            let width = SOLUTION_GROUP.min(solutions - group);
            for (g, (&e5, &e3)) in e5.iter().zip(&e3).take(width).enumerate() {
                let e = norm(e5, e3, (controlled - group - g).div_ceil(solutions));
                if e.is_nan() {
                    return e;
                }
                worst = if e > worst { e } else { worst };
            }
        }
        worst
    }

    /// The three extra stages and the interpolant rows of the last step.
    fn build_dense(&mut self) -> Dop853Interpolant<N> {
        let (t_end, y_end, f_end) = self.step_end;
        let h = t_end - self.t_old;
        let k = &mut *self.k;
        let (t_old, y_old) = (self.t_old, self.y_old);
        stage::<N, S, 13>(self.sys, k, t_old, &y_old, h);
        stage::<N, S, 14>(self.sys, k, t_old, &y_old, h);
        stage::<N, S, 15>(self.sys, k, t_old, &y_old, h);
        self.stats.rhs_evals += (STAGES_EXTENDED - STAGES - 1) as u64;
        let delta = y_end - self.y_old;
        let f_old = k[0];
        let mut f = [SVector::zeros(); INTERPOLATOR_POWER];
        f[0] = delta;
        f[1] = f_old * h - delta;
        f[2] = delta * 2.0 - (f_end + f_old) * h;
        // Constant row indices, so that each sum's zero weights are dropped at compile time.
        f[3] = combine(&k[..], &D[0], h);
        f[4] = combine(&k[..], &D[1], h);
        f[5] = combine(&k[..], &D[2], h);
        f[6] = combine(&k[..], &D[3], h);
        Dop853Interpolant {
            t_old: self.t_old,
            h,
            y_old: self.y_old,
            f,
        }
    }
}

/// Solutions whose error sums [`solution_sums`] forms together.
const SOLUTION_GROUP: usize = 16;

/// The sums of q5 and q3 over components s, s + solutions, s + 2 solutions, ... below
/// `controlled`, for the solutions s = group.. group + SOLUTION_GROUP (0 past the last),
/// each in component order. Row by row, so that interleaved solutions sum as vectors.
#[inline(always)]
fn solution_sums<const N: usize>(
    q5: &[f64; N],
    q3: &[f64; N],
    solutions: usize,
    controlled: usize,
    group: usize,
) -> ([f64; SOLUTION_GROUP], [f64; SOLUTION_GROUP]) {
    let (mut e5, mut e3) = ([0.0; SOLUTION_GROUP], [0.0; SOLUTION_GROUP]);
    let width = SOLUTION_GROUP.min(solutions - group);
    for row in (group..controlled).step_by(solutions) {
        let n = width.min(controlled - row);
        for s in 0..n {
            e5[s] += q5[row + s];
            e3[s] += q3[row + s];
        }
    }
    (e5, e3)
}

/// Stage `S` of a step from (t, y): k[S] = f(t + c_S h, y + h sum_{j<S} a_Sj k_j).
#[inline(always)]
fn stage<const N: usize, F: OdeSystem<N>, const S: usize>(
    sys: &F,
    k: &mut Stages<N>,
    t: f64,
    y: &SVector<f64, N>,
    h: f64,
) {
    let stage_y = offset_combine(y, &k[..S], &A[S][..S], h);
    k[S] = sys.rhs(t + C[S] * h, &stage_y);
}

impl<S: OdeSystem<N>, const N: usize> super::Restart<N> for Dop853<'_, S, N> {
    /// The step size carries over: a switch changes the field, not its time scale.
    fn restart(&mut self, t: f64, y: SVector<f64, N>) {
        self.t = t;
        self.y = y;
        self.f = self.sys.rhs(t, &y);
        self.stats.rhs_evals += 1;
    }
}

impl<S: OdeSystem<N>, const N: usize> Stepper<N> for Dop853<'_, S, N> {
    type Interpolant = Dop853Interpolant<N>;

    fn t(&self) -> f64 {
        self.t
    }
    fn y(&self) -> &SVector<f64, N> {
        &self.y
    }
    fn t_prev(&self) -> f64 {
        self.t_old
    }
    fn dense_output(&mut self) -> &Dop853Interpolant<N> {
        if self.dense.is_none() {
            self.dense = Some(self.build_dense());
        }
        self.dense.as_ref().expect("built above")
    }
    fn stats(&self) -> SolverStats {
        self.stats
    }

    #[inline(always)]
    fn step(&mut self, t_bound: f64) -> Result<(), StepError> {
        let t = self.t;
        let exponent = -1.0 / f64::from(ERROR_ESTIMATOR_ORDER + 1);
        let (h_abs, max_step) = (self.h_abs, self.opts.max_step);
        let (found, rejected) =
            step_until_accepted(t, t_bound, h_abs, max_step, |e: f64| e.powf(exponent), self);
        self.stats.rejected_steps += rejected;
        let step = found?;
        std::mem::swap(&mut self.k, &mut self.trial);
        self.f = self.k[STAGES];
        self.t_old = t;
        self.y_old = self.y;
        self.t = step.t_new;
        self.y = self.y_trial;
        self.step_end = (step.t_new, self.y_trial, self.f);
        self.dense = None;
        self.h_abs = step.h_abs_next;
        self.stats.steps += 1;
        Ok(())
    }
}
