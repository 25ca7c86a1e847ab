//! A run by exact propagation (`method = "transition"`): the one-period solution of the
//! linear time-periodic model (every column's interpolants kept) carries the state from
//! period start to period start through the run, and every sample of the steady window is
//! read from it: x(pT + tau) = Phi(tau) v_p + xi(tau). Nothing is integrated but the one
//! period, at the map's tolerance (the run's x [`RUN_TOLERANCE_FACTOR`]).

use std::ops::ControlFlow;

use super::settings::MIN_RTOL;
use crate::model::{Gearbox, State};
use crate::solver::{SampleGrid, SolveOutcome, StepperOptions, Termination};
use crate::transition::{PeriodFlow, TransitionError, RUN_TOLERANCE_FACTOR};

/// Runs `gearbox` over `grid` to `t_end`, handing `observe` the window's samples (indices from
/// `window_start`) and, with index 0, the state at every period start before the window (for
/// the divergence checks: a growing solution is caught within one period of where a full
/// run would catch it). Returns the outcome and the one-period solution it used.
pub(super) fn propagate<F>(
    gearbox: &Gearbox,
    grid: &SampleGrid,
    window_start: usize,
    options: StepperOptions,
    mut observe: F,
) -> Result<(SolveOutcome, PeriodFlow), TransitionError>
where
    F: FnMut(usize, f64, &State) -> ControlFlow<String>,
{
    let rtol = (options.rtol * RUN_TOLERANCE_FACTOR).max(MIN_RTOL);
    let atol = options.atol * RUN_TOLERANCE_FACTOR;
    let flow = PeriodFlow::compute(gearbox, (rtol, atol))?;
    let period = flow.map.period_s;
    let stats = flow.map.stats;
    let stopped = |t: f64, reason: String, samples: usize| SolveOutcome {
        termination: Termination::Stopped { t, reason },
        stats,
        t_reached: t,
        samples,
    };
    let count = grid.count.saturating_sub(window_start);
    let period_of = |t: f64| (t / period).floor().max(0.0) as usize;
    let first = period_of(grid.time(window_start));
    let last = period_of(grid.time(window_start + count.max(1) - 1));
    let mut x = gearbox.initial_state();
    let mut starts = Vec::with_capacity(last + 1 - first);
    for p in 0..=last {
        let t = p as f64 * period;
        if p < first {
            if let ControlFlow::Break(reason) = observe(0, t, &x) {
                return Ok((stopped(t, reason, 0), flow));
            }
        } else {
            starts.push(x);
        }
        x = flow.map.advance(&x);
    }
    let times: Vec<f64> = (0..count).map(|k| grid.time(window_start + k)).collect();
    let queries: Vec<(f64, usize)> = times
        .iter()
        .map(|&t| {
            let p = period_of(t).clamp(first, last);
            (t - p as f64 * period, p - first)
        })
        .collect();
    let mut states = vec![State::zeros(); count];
    flow.states_at(&starts, &queries, &mut states);
    for (k, (t, x)) in times.iter().zip(&states).enumerate() {
        if let ControlFlow::Break(reason) = observe(window_start + k, *t, x) {
            return Ok((stopped(*t, reason, window_start + k), flow));
        }
    }
    let t_reached = times.last().copied().unwrap_or(0.0);
    let outcome = SolveOutcome {
        termination: Termination::Completed,
        stats,
        t_reached,
        samples: window_start + count,
    };
    Ok((outcome, flow))
}
