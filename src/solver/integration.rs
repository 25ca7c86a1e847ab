//! The driving loop: steps a [`Stepper`] to the end time and hands the solution at every point
//! of a fixed output grid to an observer, taken from the step interpolants (the output rate
//! never forces the step size).

use std::ops::ControlFlow;

use nalgebra::SVector;
use serde::Serialize;

use crate::util::interrupt;

use super::{cpu, DenseOutput, OnSample, OnStep, SolverStats, StepError, Stepper};

/// Output times t0 + k / rate, k = 0..count, of which those from `first` on are delivered.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleGrid {
    pub t0: f64,
    /// Samples per second, Hz.
    pub rate_hz: f64,
    pub count: usize,
    /// The first sample handed to the observer (0: all). The samples before it are never
    /// interpolated, so a run that keeps only its window pays nothing for the transient's.
    pub first: usize,
}

impl SampleGrid {
    /// `count` samples at `rate_hz` per second from `t0`, all delivered.
    pub fn new(t0: f64, rate_hz: f64, count: usize) -> SampleGrid {
        SampleGrid {
            t0,
            rate_hz,
            count,
            first: 0,
        }
    }

    /// Samples at `rate` per second covering [t0, t_end] (both ends when they fall on the grid).
    pub fn covering(t0: f64, t_end: f64, rate_hz: f64) -> SampleGrid {
        // The small allowance keeps t_end itself when (t_end - t0) * rate is whole.
        let count = ((t_end - t0) * rate_hz * (1.0 + 1e-12)).floor() as usize + 1;
        SampleGrid::new(t0, rate_hz, count)
    }

    /// The same grid, delivering only the samples from index `first` on.
    pub(crate) fn delivering_from(self, first: usize) -> SampleGrid {
        SampleGrid { first, ..self }
    }

    #[inline]
    pub fn time(&self, k: usize) -> f64 {
        // Division rather than k * dt: 1/rate is inexact, k / rate lands on whole seconds.
        self.t0 + k as f64 / self.rate_hz
    }
}

/// How an integration ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Termination {
    /// Reached the end time.
    Completed,
    /// The step size underflowed at time t (s); the problem is too stiff or singular there.
    StepSizeUnderflow { t: f64, h: f64 },
    /// The solution became NaN or infinite at time t (s).
    NonFinite { t: f64 },
    /// The implicit iteration matrix was singular at time t (s).
    SingularMatrix { t: f64 },
    /// The step limit was reached at time t (s).
    MaxSteps { t: f64, limit: u64 },
    /// The observer stopped the run at time t (s), for the reason given.
    Stopped { t: f64, reason: String },
    /// The user asked the computations to stop (`util::interrupt`), at time t (s).
    Interrupted { t: f64 },
}

impl Termination {
    pub fn is_completed(&self) -> bool {
        matches!(self, Termination::Completed)
    }
}

/// Why an integration ended, in words (a message shows this, never the enum's Debug text).
impl std::fmt::Display for Termination {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Termination::Completed => write!(f, "the integration completed"),
            Termination::StepSizeUnderflow { t, h } => write!(
                f,
                "the step size fell to {h:.3e} s at t = {t} s (the problem is too stiff or singular there; try method bdf)"
            ),
            Termination::NonFinite { t } => {
                write!(f, "the solution became NaN or infinite at t = {t} s")
            }
            Termination::SingularMatrix { t } => {
                write!(f, "the implicit iteration matrix was singular at t = {t} s")
            }
            Termination::MaxSteps { t, limit } => write!(
                f,
                "the integration took its {limit} steps by t = {t} s without reaching its end (a speed this low makes the mesh period long; raise the speed or shorten the span)"
            ),
            Termination::Stopped { t, reason } => write!(f, "stopped at t = {t} s: {reason}"),
            Termination::Interrupted { t } => write!(f, "interrupted at t = {t} s"),
        }
    }
}

/// The outcome of [`integrate`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SolveOutcome {
    pub termination: Termination,
    pub stats: SolverStats,
    /// Time of the last accepted step, s.
    pub t_reached: f64,
    /// The grid index reached: every sample from the grid's `first` up to it was delivered
    /// (exact propagation stopped before its window gives 0).
    pub samples: usize,
}

/// Steps `stepper` to `t_end`, calling `observe(k, t_k, y(t_k))` for every grid point in
/// order. The observer may stop the run with `ControlFlow::Break(reason)`.
pub fn integrate<const N: usize, St, F>(
    stepper: &mut St,
    t_end: f64,
    grid: &SampleGrid,
    max_steps: u64,
    observe: F,
) -> SolveOutcome
where
    St: Stepper<N>,
    F: OnSample<N>,
{
    integrate_observing_steps(stepper, t_end, grid, max_steps, observe, &mut ())
}

/// [`integrate`], with every accepted step also handed to `on_step` with its interpolant.
pub(crate) fn integrate_observing_steps<const N: usize, St, F, O>(
    stepper: &mut St,
    t_end: f64,
    grid: &SampleGrid,
    max_steps: u64,
    observe: F,
    on_step: &mut O,
) -> SolveOutcome
where
    St: Stepper<N>,
    F: OnSample<N>,
    O: OnStep<N>,
{
    cpu::run_loop(
        #[inline(always)]
        || loop_body(stepper, t_end, grid, max_steps, observe, on_step),
    )
}

/// The loop itself, inlined into each [`cpu`] path's copy.
#[inline(always)]
fn loop_body<const N: usize, St, F, O>(
    stepper: &mut St,
    t_end: f64,
    grid: &SampleGrid,
    max_steps: u64,
    mut observe: F,
    on_step: &mut O,
) -> SolveOutcome
where
    St: Stepper<N>,
    F: OnSample<N>,
    O: OnStep<N>,
{
    let mut cursor = GridCursor::start(grid, stepper.t(), stepper.y(), &mut observe);
    let termination = loop {
        if let Some(end) = cursor.termination(stepper, t_end, max_steps) {
            break end;
        }
        if let Err(e) = stepper.step(t_end) {
            break termination_of(e);
        }
        let (t_prev, t_new) = (stepper.t_prev(), stepper.t());
        if cursor.stop_at_end(on_step, t_new, stepper.y()) {
            continue;
        }
        if on_step.wants(t_prev, t_new) {
            on_step.step(t_prev, t_new, stepper.dense_output());
        }
        if !cursor.due(grid, t_new) {
            continue;
        }
        let y_end = *stepper.y();
        cursor.emit(grid, stepper.dense_output(), t_new, &y_end, &mut observe);
    };
    SolveOutcome {
        termination,
        stats: stepper.stats(),
        t_reached: stepper.t(),
        samples: cursor.k,
    }
}

/// The output grid's bookkeeping both driving loops share: the next grid point, and the
/// observer's reason to stop, if it gave one.
pub(super) struct GridCursor {
    pub k: usize,
    stopped: Option<String>,
}

impl GridCursor {
    /// Hands the delivered grid points at the start time to the observer, from the initial
    /// state.
    pub(super) fn start<const N: usize, F>(
        grid: &SampleGrid,
        t0: f64,
        y0: &SVector<f64, N>,
        observe: &mut F,
    ) -> GridCursor
    where
        F: OnSample<N>,
    {
        let mut c = GridCursor {
            k: grid.first,
            stopped: None,
        };
        while c.k < grid.count && grid.time(c.k) <= t0 {
            if let ControlFlow::Break(reason) = observe(c.k, grid.time(c.k), y0) {
                c.stopped = Some(reason);
            }
            c.k += 1;
        }
        c
    }

    /// Whether a grid point falls at or before `t_last` (the step to it has samples).
    #[inline]
    pub(super) fn due(&self, grid: &SampleGrid, t_last: f64) -> bool {
        self.k < grid.count && grid.time(self.k) <= t_last
    }

    /// Hands `on_step` the state that ends a step; true when it stops the run there (the
    /// step's samples are then not delivered).
    #[inline]
    pub(super) fn stop_at_end<const N: usize, O: OnStep<N>>(
        &mut self,
        on_step: &mut O,
        t: f64,
        y: &SVector<f64, N>,
    ) -> bool {
        if let ControlFlow::Break(reason) = on_step.end(t, y) {
            self.stopped = Some(reason);
            return true;
        }
        false
    }

    /// Hands the grid points up to `t_last` to the observer, from `dense` (and `y_last`
    /// exactly at `t_last`), until it asks to stop.
    pub(super) fn emit<const N: usize, D, F>(
        &mut self,
        grid: &SampleGrid,
        dense: &D,
        t_last: f64,
        y_last: &SVector<f64, N>,
        observe: &mut F,
    ) where
        D: DenseOutput<N>,
        F: OnSample<N>,
    {
        while self.k < grid.count && grid.time(self.k) <= t_last {
            let ts = grid.time(self.k);
            let y = if ts == t_last {
                *y_last
            } else {
                dense.eval(ts)
            };
            self.k += 1;
            if let ControlFlow::Break(reason) = observe(self.k - 1, ts, &y) {
                self.stopped = Some(reason);
                break;
            }
        }
    }

    /// Why the run ends before another step: the observer stopped it, the end time was
    /// reached, the step limit, or the user's request to stop.
    pub(super) fn termination<const N: usize, St: Stepper<N>>(
        &mut self,
        stepper: &St,
        t_end: f64,
        max_steps: u64,
    ) -> Option<Termination> {
        self.termination_at(stepper.t(), stepper.stats().steps, t_end, max_steps)
    }

    /// [`Self::termination`] of a run at `t` after `steps` accepted steps.
    #[inline]
    pub(super) fn termination_at(
        &mut self,
        t: f64,
        steps: u64,
        t_end: f64,
        max_steps: u64,
    ) -> Option<Termination> {
        if let Some(reason) = self.stopped.take() {
            return Some(Termination::Stopped { t, reason });
        }
        if t >= t_end {
            return Some(Termination::Completed);
        }
        if interrupt::requested() {
            return Some(Termination::Interrupted { t });
        }
        (steps >= max_steps).then_some(Termination::MaxSteps {
            t,
            limit: max_steps,
        })
    }
}

/// The termination a step error ends a run with.
pub(super) fn termination_of(e: StepError) -> Termination {
    Termination::from(e)
}

impl From<StepError> for Termination {
    fn from(e: StepError) -> Termination {
        match e {
            StepError::StepSizeUnderflow { t, h } => Termination::StepSizeUnderflow { t, h },
            StepError::NonFinite { t } => Termination::NonFinite { t },
            StepError::SingularMatrix { t } => Termination::SingularMatrix { t },
        }
    }
}
