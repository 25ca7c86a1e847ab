//! Newton shooting for a periodic orbit: find x0 with x(T; x0) = x0. Each iteration
//! integrates the state over one period for the residual r = x(T) - x0, and the state with
//! its variational equations (at a looser tolerance) for the monodromy matrix
//! Phi = dx(T)/dx0, every switch located, and solves (Phi - 1) dx = -r together with the
//! gauge rows in the least-squares sense. Newton
//! converges quadratically near an orbit whose multipliers avoid 1 (Keller, 1968; Seydel,
//! "Practical bifurcation and stability analysis", 2010, section 7.3).

use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use serde::Serialize;

use super::multipliers::{floquet_multipliers, Multipliers};
use super::variational::Variational;
use super::PeriodicSystem;
use crate::solver::{
    integrate_switched, Rk45, SampleGrid, SolverStats, Stepper, StepperOptions, Termination,
};

/// Singular values of the Newton matrix below this fraction of the largest are dropped (the
/// directions the gauges leave undetermined to rounding).
const SINGULAR_TOLERANCE: f64 = 1e-12;
/// Steps allowed per period before a solve is declared failed.
const MAX_STEPS_PER_PERIOD: u64 = 2_000_000;

/// Tolerances of the shooting.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ShootingOptions {
    /// Relative tolerance of the one-period integrations (default 1e-8: the residual's floor
    /// then sits near 1e-9, below the convergence tolerance).
    pub rtol: f64,
    /// Their absolute tolerance, in the state's units (default 1e-11).
    pub atol: f64,
    /// Converged when the residual's RMS, scaled by the system's scale, is below this
    /// (default 1e-7).
    pub tolerance: f64,
    /// Newton iterations allowed (default 12).
    pub max_iterations: usize,
    /// Relative and absolute tolerance of the monodromy matrix's integration (defaults
    /// 1e-6 and 1e-9). Newton's residual is integrated at `rtol`; its Jacobian needs less: an
    /// error e in the Jacobian adds only e times the residual to each step, so the iteration
    /// stays quadratic down to residuals of about e, and the multipliers are good to ~e.
    pub monodromy_rtol: f64,
    pub monodromy_atol: f64,
}

impl Default for ShootingOptions {
    fn default() -> Self {
        ShootingOptions {
            rtol: 1e-8,
            atol: 1e-11,
            tolerance: 1e-7,
            max_iterations: 12,
            monodromy_rtol: 1e-6,
            monodromy_atol: 1e-9,
        }
    }
}

impl ShootingOptions {
    /// The options of the monodromy matrix's integration.
    pub fn for_monodromy(&self) -> ShootingOptions {
        ShootingOptions {
            rtol: self.monodromy_rtol,
            atol: self.monodromy_atol,
            ..*self
        }
    }

    fn stepper(&self) -> StepperOptions {
        StepperOptions {
            rtol: self.rtol,
            atol: self.atol,
            ..StepperOptions::default()
        }
    }
}

crate::named_enum! {
/// How a shooting ended.
pub enum ShootingStatus ("shooting status") {
    /// The residual fell below the tolerance.
    Converged = "converged",
    /// The iteration limit came first: no periodic orbit near the start (the motion may be
    /// subharmonic, quasi-periodic or chaotic).
    NotConverged = "not_converged",
    /// A period's integration failed or Newton's update was not finite.
    Failed = "failed",
}
}

/// A periodic orbit found by shooting.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Orbit<const N: usize> {
    /// The state at t = 0 on the orbit.
    #[serde(serialize_with = "serialize_vector")]
    pub x0: SVector<f64, N>,
    /// The period, s.
    pub period: f64,
    /// The monodromy matrix at x0.
    #[serde(skip)]
    pub monodromy: SMatrix<f64, N, N>,
    /// Floquet multipliers of the orbit and its stability.
    pub multipliers: Multipliers,
    /// Scaled residual RMS before each Newton update, then at the orbit.
    pub residuals: Vec<f64>,
    /// Switches per period on the orbit.
    pub events_per_period: u64,
    /// Work of every integration.
    pub stats: SolverStats,
}

fn serialize_vector<S: serde::Serializer, const N: usize>(
    v: &SVector<f64, N>,
    s: S,
) -> Result<S::Ok, S::Error> {
    s.collect_seq(v.iter())
}

/// Why no orbit was returned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("shooting {}: {reason} (scaled residuals {})", status.name(), residuals.iter().map(|r| format!("{r:.1e}")).collect::<Vec<_>>().join(", "))]
pub struct ShootingError {
    pub status: ShootingStatus,
    pub residuals: Vec<f64>,
    pub reason: String,
    pub stats: SolverStats,
}

fn one_point() -> SampleGrid {
    SampleGrid::new(0.0, 1.0, 1)
}

/// Why a flow over one period failed: its integration ended before the period did (the
/// solver's own typed termination, with the time it stopped at).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct FlowError(pub Termination);

/// The corrector chain (families, linearisations) carries its reasons as text.
impl From<FlowError> for String {
    fn from(e: FlowError) -> String {
        e.to_string()
    }
}

/// x(T) from x0 with every switch located, starting on the piece x0 lies in.
pub fn flow<S: PeriodicSystem<N>, const N: usize>(
    sys: &S,
    x0: &SVector<f64, N>,
    opts: &ShootingOptions,
) -> Result<(SVector<f64, N>, SolverStats), FlowError> {
    sys.enter(0.0, x0);
    let mut st = Rk45::new(sys, 0.0, *x0, opts.stepper());
    let out = integrate_switched(
        sys,
        &mut st,
        sys.period(),
        &one_point(),
        MAX_STEPS_PER_PERIOD,
        |_, _, _| std::ops::ControlFlow::Continue(()),
    );
    if !out.termination.is_completed() {
        return Err(FlowError(out.termination));
    }
    Ok((*st.y(), out.stats))
}

/// x(T) and the monodromy matrix from x0 (M = N (C + 1) for C columns carried, the rest
/// known to the system: see [`Variational`]).
pub fn flow_with_monodromy<S: PeriodicSystem<N>, const N: usize, const M: usize>(
    sys: &S,
    x0: &SVector<f64, N>,
    opts: &ShootingOptions,
) -> Result<(SVector<f64, N>, SMatrix<f64, N, N>, SolverStats), FlowError> {
    sys.enter(0.0, x0);
    let var = Variational::<S, N, M>::new(sys, sys.period());
    let y0 = var.start(x0);
    let stepper = StepperOptions {
        error_components: N,
        ..opts.stepper()
    };
    let mut st = Rk45::new(&var, 0.0, y0, stepper);
    let out = integrate_switched(
        &var,
        &mut st,
        sys.period(),
        &one_point(),
        MAX_STEPS_PER_PERIOD,
        |_, _, _| std::ops::ControlFlow::Continue(()),
    );
    if !out.termination.is_completed() {
        return Err(FlowError(out.termination));
    }
    let (x, phi) = var.unpack(st.y());
    Ok((x, phi, out.stats))
}

/// RMS of v ./ scale.
pub fn scaled_rms<const N: usize>(v: &SVector<f64, N>, scale: &SVector<f64, N>) -> f64 {
    (v.component_div(scale).norm_squared() / N as f64).sqrt()
}

/// Least-squares solution of `a` z = `b`, small singular values dropped.
pub(super) fn least_squares(a: DMatrix<f64>, b: &DVector<f64>) -> Option<DVector<f64>> {
    let svd = a.svd(true, true);
    let smax = svd.singular_values.max();
    svd.solve(b, SINGULAR_TOLERANCE * smax).ok()
}

/// The largest gauge row's value at x0, in the scaled units of the Newton rows.
fn gauge_violation<S: PeriodicSystem<N>, const N: usize>(sys: &S, x0: &SVector<f64, N>) -> f64 {
    let scale = sys.scale();
    sys.gauges()
        .iter()
        .map(|c| (c.dot(x0) / c.component_mul(&scale).norm()).abs())
        .fold(0.0, f64::max)
}

/// The Newton update dx of x0 for residual r and monodromy phi, with the gauge rows.
fn newton_update<S: PeriodicSystem<N>, const N: usize>(
    sys: &S,
    x0: &SVector<f64, N>,
    r: &SVector<f64, N>,
    phi: &SMatrix<f64, N, N>,
) -> Option<SVector<f64, N>> {
    let gauges = sys.gauges();
    let rows = N + gauges.len();
    let mut a = DMatrix::<f64>::zeros(rows, N);
    let mut b = DVector::<f64>::zeros(rows);
    let scale = sys.scale();
    // Rows in scaled units, so that no component dominates the least squares.
    for i in 0..N {
        for j in 0..N {
            let m = phi[(i, j)] - if i == j { 1.0 } else { 0.0 };
            a[(i, j)] = m * scale[j] / scale[i];
        }
        b[i] = -r[i] / scale[i];
    }
    for (g, c) in gauges.iter().enumerate() {
        let cs = c.component_mul(&scale);
        let norm = cs.norm();
        for j in 0..N {
            a[(N + g, j)] = cs[j] / norm;
        }
        b[N + g] = -c.dot(x0) / norm;
    }
    let z = least_squares(a, &b)?;
    let dx = SVector::<f64, N>::from_fn(|i, _| z[i] * scale[i]);
    dx.iter().all(|v| v.is_finite()).then_some(dx)
}

/// The Newton step's length factor, and x(T) at the accepted trial: 1 when the full step lowers the residual enough
/// (Armijo's test), else halved until it does, down to [`MIN_DAMPING`] (taken anyway). Far
/// from an orbit of a nonsmooth system the full step often overshoots into another contact
/// pattern; the damped step keeps Newton in the orbit's basin (Deuflhard, "Newton methods
/// for nonlinear problems", 2004, section 3.1).
fn damped<S: PeriodicSystem<N>, const N: usize>(
    sys: &S,
    x0: &SVector<f64, N>,
    dx: &SVector<f64, N>,
    norm: f64,
    opts: &ShootingOptions,
    stats: &mut SolverStats,
) -> (f64, Option<(SVector<f64, N>, u64)>) {
    let scale = sys.scale();
    let mut lambda = 1.0;
    while lambda > MIN_DAMPING {
        let trial = x0 + dx * lambda;
        // A trial whose period fails to integrate counts as no decrease.
        if let Ok((xt, s)) = flow(sys, &trial, opts) {
            *stats += s;
            if scaled_rms(&(xt - trial), &scale) < (1.0 - 0.25 * lambda) * norm {
                return (lambda, Some((xt, s.events)));
            }
        }
        lambda *= 0.5;
    }
    (lambda, None)
}

/// Smallest Newton step factor tried.
const MIN_DAMPING: f64 = 1.0 / 32.0;

/// Newton shooting from `start`: the orbit, or why none was found.
pub fn shoot<S: PeriodicSystem<N>, const N: usize, const M: usize>(
    sys: &S,
    start: &SVector<f64, N>,
    opts: &ShootingOptions,
) -> Result<Orbit<N>, ShootingError> {
    let scale = sys.scale();
    let mut x0 = *start;
    let mut residuals = Vec::new();
    let mut stats = SolverStats::default();
    let fail = |status, residuals: Vec<f64>, reason: String, stats| ShootingError {
        status,
        residuals,
        reason,
        stats,
    };
    // x(T) of the current x0 and its switch count, when the line search already has them.
    let mut known: Option<(SVector<f64, N>, u64)> = None;
    loop {
        let (xt, events) = match known.take() {
            Some(v) => v,
            None => match flow(sys, &x0, opts) {
                Ok((xt, s)) => {
                    stats += s;
                    (xt, s.events)
                }
                Err(e) => {
                    return Err(fail(
                        ShootingStatus::Failed,
                        residuals,
                        e.to_string(),
                        stats,
                    ))
                }
            },
        };
        let r = xt - x0;
        let norm = scaled_rms(&r, &scale);
        residuals.push(norm);
        if !norm.is_finite() {
            let reason = "the residual is not finite".to_string();
            return Err(fail(ShootingStatus::Failed, residuals, reason, stats));
        }
        // Converged only on the gauges too: a start already periodic (the linear orbit where
        // the teeth never part) would otherwise keep its rigid-body offset, and one orbit
        // would then have two states.
        let converged = norm < opts.tolerance && gauge_violation(sys, &x0) < opts.tolerance;
        if !converged && residuals.len() > opts.max_iterations {
            let reason = format!(
                "no periodic orbit within {} iterations",
                opts.max_iterations
            );
            return Err(fail(ShootingStatus::NotConverged, residuals, reason, stats));
        }
        let phi = match flow_with_monodromy::<S, N, M>(sys, &x0, &opts.for_monodromy()) {
            Ok((_, phi, s)) => {
                stats += s;
                phi
            }
            Err(e) => {
                return Err(fail(
                    ShootingStatus::Failed,
                    residuals,
                    e.to_string(),
                    stats,
                ))
            }
        };
        if converged {
            let multipliers =
                floquet_multipliers(&phi, sys.neutral_multipliers()).ok_or_else(|| {
                    let reason = "the Schur decomposition of the monodromy matrix did not converge";
                    fail(
                        ShootingStatus::Failed,
                        residuals.clone(),
                        reason.to_string(),
                        stats,
                    )
                })?;
            return Ok(Orbit {
                x0,
                period: sys.period(),
                monodromy: phi,
                multipliers,
                residuals,
                events_per_period: events,
                stats,
            });
        }
        let Some(dx) = newton_update(sys, &x0, &r, &phi) else {
            let reason = "the Newton system could not be solved".to_string();
            return Err(fail(ShootingStatus::Failed, residuals, reason, stats));
        };
        let (lambda, trial) = damped(sys, &x0, &dx, norm, opts, &mut stats);
        x0 += lambda * dx;
        known = trial;
    }
}
