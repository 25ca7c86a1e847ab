//! RK45 for several systems at once, one per SIMD lane: the state of every system is held
//! component by component across the lanes (`[[f64; L]; N]`), so a stage sum or a
//! right-hand side written as a loop over the lanes becomes vector instructions (4-wide
//! with AVX2, [`super::cpu`]).
//!
//! Each lane keeps its own step-size control, its own accept or reject, its own output grid
//! and observer: a lane takes exactly the steps [`Rk45`] and [`integrate_observing_steps`]
//! would take for it alone, with the same arithmetic in the same order, so its results are
//! bit for bit the single run's, whatever its neighbours are (tested). A sweep's variants
//! thereby run several at a time (Nagy, Plavecz and Hegedus, "Solving large numbers of
//! non-stiff, low-dimensional ordinary differential equation systems on GPUs and CPUs",
//! 2022, hand-vectorised CPU ensembles) without their results depending on how they were
//! grouped. A lane that has finished idles until the slowest one ends.
//!
//! [`integrate_observing_steps`]: super::integrate_observing_steps

use nalgebra::SVector;

use super::control::{accepted_factor, rejected_factor, Rejection};
use super::integration::{termination_of, GridCursor, SampleGrid, SolveOutcome};
use super::rk45::{step_factor_power, Rk45, Rk45Interpolant, K_ROWS, STAGES};
use super::tableau::DORMAND_PRINCE_54 as TABLEAU;
use super::{cpu, min_step, OdeSystem, OnSample, OnStep, SolverStats, StepperOptions};
use crate::solver::Termination;

/// Lanes per group: one AVX2 register of f64.
pub const LANES: usize = 4;

/// A state per lane, component-major: `x[i][l]` is component i of lane l.
pub type Lanes<const N: usize, const L: usize> = [[f64; L]; N];

/// L systems whose right-hand sides are evaluated together; lane l's must be the same
/// arithmetic as its own system's [`OdeSystem::rhs`], for the lanes to give the single
/// runs' bits.
pub trait LaneSystem<const N: usize, const L: usize> {
    /// f(t_l, y_l) for every lane.
    fn rhs_lanes(&self, t: &[f64; L], y: &Lanes<N, L>) -> Lanes<N, L>;
}

/// What one lane carries between attempts.
struct Lane<const N: usize> {
    t: f64,
    y: SVector<f64, N>,
    f: SVector<f64, N>,
    h_abs: f64,
    stats: SolverStats,
    cursor: GridCursor,
    /// Within a step: the size to try next and why the last attempt was rejected.
    attempt: Option<(f64, Rejection)>,
    /// The running attempt: its end time and |h|.
    t_new: f64,
    h_abs_now: f64,
    dense: Rk45Interpolant<N>,
    end: Option<Termination>,
}

/// Integrates lane l's system from `y0[l]` to `t_end` as [`integrate_observing_steps`] with
/// an [`Rk45`] would, handing its grid points to `observe[l]` and its steps to `on_step[l]`.
/// `systems[l]` is lane l's own system (its start: f(t0, y0) and the first step).
///
/// [`integrate_observing_steps`]: super::integrate_observing_steps
#[allow(clippy::too_many_arguments)]
pub fn integrate_lanes<const N: usize, const L: usize, S, Sys, F, O>(
    lanes: &S,
    systems: [&Sys; L],
    y0: [SVector<f64, N>; L],
    opts: StepperOptions,
    t_end: f64,
    grid: &SampleGrid,
    max_steps: u64,
    observe: &mut [F; L],
    on_step: &mut [O; L],
) -> [SolveOutcome; L]
where
    S: LaneSystem<N, L>,
    Sys: OdeSystem<N>,
    F: OnSample<N>,
    O: OnStep<N>,
{
    assert!(
        opts.error_components >= N && opts.error_norm == super::ErrorNorm::Rms,
        "lanes control the error of every component, by its RMS"
    );
    cpu::run_loop(
        #[inline(always)]
        || {
            lanes_loop(
                lanes, systems, y0, opts, t_end, grid, max_steps, observe, on_step,
            )
        },
    )
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn lanes_loop<const N: usize, const L: usize, S, Sys, F, O>(
    lanes: &S,
    systems: [&Sys; L],
    y0: [SVector<f64, N>; L],
    opts: StepperOptions,
    t_end: f64,
    grid: &SampleGrid,
    max_steps: u64,
    observe: &mut [F; L],
    on_step: &mut [O; L],
) -> [SolveOutcome; L]
where
    S: LaneSystem<N, L>,
    Sys: OdeSystem<N>,
    F: OnSample<N>,
    O: OnStep<N>,
{
    let mut lane: [Lane<N>; L] = std::array::from_fn(|l| {
        // The single run's own start: f(t0, y0), the first step and their evaluations.
        let start = Rk45::new(systems[l], 0.0, y0[l], opts);
        let (f, h_abs, stats) = start.start_state();
        Lane {
            t: 0.0,
            y: y0[l],
            f,
            h_abs,
            stats,
            cursor: GridCursor::start(grid, 0.0, &y0[l], &mut observe[l]),
            attempt: None,
            t_new: 0.0,
            h_abs_now: 0.0,
            dense: Rk45Interpolant::from_parts(0.0, 1.0, y0[l], y0[l], [SVector::zeros(); K_ROWS]),
            end: None,
        }
    });
    let exponent = -1.0 / f64::from(TABLEAU.error_estimator_order + 1);
    let mut k = [[[0.0; L]; N]; K_ROWS];
    loop {
        // Each lane starts its next step (or ends), as the driving loop does before a step.
        let mut h = [0.0; L];
        let mut live = false;
        for (l, ln) in lane.iter_mut().enumerate() {
            if ln.end.is_none() {
                begin_attempt(ln, t_end, max_steps, opts);
            }
            if ln.end.is_none() {
                h[l] = ln.t_new - ln.t;
                live = true;
            }
        }
        if !live {
            break;
        }
        // Plain loops here and below: std::array::from_fn's closures were left out of line,
        // so compiled for the baseline and called per element.
        let mut t = [0.0; L];
        let mut y: Lanes<N, L> = [[0.0; L]; N];
        for (l, ln) in lane.iter().enumerate() {
            t[l] = ln.t;
            for i in 0..N {
                y[i][l] = ln.y[i];
                k[0][i][l] = ln.f[i];
            }
        }
        // The stages and norms, the vector work, as a kernel of their own (see run_kernel).
        let (y_new, norms) = cpu::run_kernel(
            #[inline(always)]
            || {
                let y_new = stages(lanes, &t, &y, &h, &mut k);
                let error = combine(&k, &TABLEAU.e, &h);
                (y_new, error_norms(&error, &y, &y_new, opts.rtol, opts.atol))
            },
        );
        for (l, ln) in lane.iter_mut().enumerate() {
            if ln.end.is_some() {
                continue;
            }
            ln.stats.rhs_evals += STAGES as u64;
            let outcome = judge(ln, norms[l], exponent);
            match outcome {
                Judged::Rejected => {}
                Judged::Accepted => {
                    let (t_prev, y_prev) = (ln.t, ln.y);
                    ln.f = column(&k[STAGES], l);
                    ln.t = ln.t_new;
                    ln.y = column(&y_new, l);
                    let step = AcceptedStep {
                        t_prev,
                        y_prev,
                        h: h[l],
                        k: &k,
                        lane: l,
                    };
                    deliver(ln, step, grid, &mut observe[l], &mut on_step[l]);
                }
            }
        }
    }
    std::array::from_fn(|l| SolveOutcome {
        termination: lane[l].end.clone().expect("every lane ended"),
        stats: lane[l].stats,
        t_reached: lane[l].t,
        samples: lane[l].cursor.k,
    })
}

/// Before an attempt: a new step begins (or the lane ends, as the driving loop would end
/// it), else the step's next attempt, which may underflow.
#[inline(always)]
fn begin_attempt<const N: usize>(
    ln: &mut Lane<N>,
    t_end: f64,
    max_steps: u64,
    opts: StepperOptions,
) {
    let floor = min_step(ln.t);
    let (h_abs, rejection) = match ln.attempt {
        Some(a) => a,
        None => {
            if let Some(end) = ln
                .cursor
                .termination_at(ln.t, ln.stats.steps, t_end, max_steps)
            {
                ln.end = Some(end);
                return;
            }
            (
                ln.h_abs.clamp(floor, opts.max_step.max(floor)),
                Rejection::None,
            )
        }
    };
    if h_abs < floor {
        ln.end = Some(termination_of(rejection.below_floor(ln.t, h_abs)));
        return;
    }
    ln.attempt = Some((h_abs, rejection));
    ln.t_new = (ln.t + h_abs).min(t_end);
    ln.h_abs_now = (ln.t_new - ln.t).abs();
}

enum Judged {
    /// The step to the attempt's end, `Lane::t_new`, is taken.
    Accepted,
    Rejected,
}

/// Rk45::step's verdict on the running attempt, whose error norm is `norm`.
#[inline(always)]
fn judge<const N: usize>(ln: &mut Lane<N>, norm: f64, exponent: f64) -> Judged {
    let (_, rejection) = ln.attempt.expect("an attempt is running");
    let power = |e| step_factor_power(e, exponent);
    let h_abs = ln.h_abs_now;
    if norm < 1.0 {
        let factor = accepted_factor(norm, rejection.any(), power);
        ln.h_abs = h_abs * factor;
        ln.stats.steps += 1;
        ln.attempt = None;
        return Judged::Accepted;
    }
    ln.attempt = Some((h_abs * rejected_factor(norm, power), Rejection::of(norm)));
    ln.stats.rejected_steps += 1;
    Judged::Rejected
}

/// A lane's accepted step, its stages still in the lanes' layout.
struct AcceptedStep<'k, const N: usize, const L: usize> {
    t_prev: f64,
    y_prev: SVector<f64, N>,
    h: f64,
    k: &'k [Lanes<N, L>; K_ROWS],
    lane: usize,
}

/// An accepted step handed on as the driving loop does: its end state to `on_step`, then
/// the step to `on_step` if it wants it, then its grid points. The lane's interpolant is
/// gathered out of the lanes' layout only for a step that is wanted or has grid points.
#[inline(always)]
fn deliver<const N: usize, const L: usize, F, O>(
    ln: &mut Lane<N>,
    step: AcceptedStep<'_, N, L>,
    grid: &SampleGrid,
    observe: &mut F,
    on_step: &mut O,
) where
    F: OnSample<N>,
    O: OnStep<N>,
{
    let t_new = ln.t;
    if ln.cursor.stop_at_end(on_step, t_new, &ln.y) {
        return;
    }
    let wanted = on_step.wants(step.t_prev, t_new);
    if !wanted && !ln.cursor.due(grid, t_new) {
        return;
    }
    let mut lane_k = [SVector::zeros(); K_ROWS];
    for (kr, lanes_r) in lane_k.iter_mut().zip(step.k) {
        *kr = column(lanes_r, step.lane);
    }
    ln.dense = Rk45Interpolant::from_parts(step.t_prev, step.h, step.y_prev, ln.y, lane_k);
    if wanted {
        on_step.step(step.t_prev, t_new, &ln.dense);
    }
    let y_end = ln.y;
    ln.cursor.emit(grid, &ln.dense, t_new, &y_end, observe);
}

/// The six stages and the 5th-order solution of every lane, as `rk45::rk_solution` computes
/// them for one: k[0] must hold f(t, y); on return k[6] holds f(t + h, y_new).
#[inline(always)]
fn stages<const N: usize, const L: usize, S: LaneSystem<N, L>>(
    sys: &S,
    t: &[f64; L],
    y: &Lanes<N, L>,
    h: &[f64; L],
    k: &mut [Lanes<N, L>; K_ROWS],
) -> Lanes<N, L> {
    for i in 1..STAGES {
        let stage_y = add(y, &combine(&k[..i], &TABLEAU.a[i][..i], h));
        let mut ts = [0.0; L];
        for l in 0..L {
            ts[l] = t[l] + TABLEAU.c[i] * h[l];
        }
        k[i] = sys.rhs_lanes(&ts, &stage_y);
    }
    let y_new = add(y, &combine(&k[..STAGES], &TABLEAU.b, h));
    let mut ts = [0.0; L];
    for l in 0..L {
        ts[l] = t[l] + h[l];
    }
    k[STAGES] = sys.rhs_lanes(&ts, &y_new);
    y_new
}

/// h_l * sum_j w_j k_j per lane, zero weights skipped: `control::combine`'s arithmetic.
#[inline(always)]
fn combine<const N: usize, const L: usize>(
    k: &[Lanes<N, L>],
    w: &[f64],
    h: &[f64; L],
) -> Lanes<N, L> {
    let mut acc = [[0.0; L]; N];
    for (kj, &wj) in k.iter().zip(w) {
        if wj != 0.0 {
            let mut c = [0.0; L];
            for l in 0..L {
                c[l] = h[l] * wj;
            }
            for (a, x) in acc.iter_mut().zip(kj) {
                for l in 0..L {
                    a[l] += c[l] * x[l];
                }
            }
        }
    }
    acc
}

#[inline(always)]
fn add<const N: usize, const L: usize>(a: &Lanes<N, L>, b: &Lanes<N, L>) -> Lanes<N, L> {
    let mut sum = [[0.0; L]; N];
    for i in 0..N {
        for l in 0..L {
            sum[i][l] = a[i][l] + b[i][l];
        }
    }
    sum
}

/// Lane `l` of a component-major state.
#[inline(always)]
fn column<const N: usize, const L: usize>(x: &Lanes<N, L>, l: usize) -> SVector<f64, N> {
    let mut v = SVector::zeros();
    for i in 0..N {
        v[i] = x[i][l];
    }
    v
}

/// Every lane's `norm::scaled_rms` over all components.
#[inline(always)]
fn error_norms<const N: usize, const L: usize>(
    e: &Lanes<N, L>,
    a: &Lanes<N, L>,
    b: &Lanes<N, L>,
    rtol: f64,
    atol: f64,
) -> [f64; L] {
    let mut sum = [0.0; L];
    for i in 0..N {
        for l in 0..L {
            let (x, y) = (a[i][l].abs(), b[i][l].abs());
            let m = if x > y { x } else { y };
            let r = e[i][l] / (atol + rtol * m);
            sum[l] += r * r;
        }
    }
    let mut norms = [0.0; L];
    for l in 0..L {
        norms[l] = (sum[l] / N as f64).sqrt();
    }
    norms
}
