//! A run by exact propagation (`method = "transition"`): the one-period map of the linear
//! time-periodic model carries the state from period start to period start up to the steady
//! window, and the window is integrated with RK45 at the run's tolerance from the propagated
//! state. Every sample the analysis sees is an RK45 sample, as in a full run, but the
//! thousands of periods before it cost one period's column integrations.

use std::ops::ControlFlow;

use super::settings::MIN_RTOL;
use crate::model::{Gearbox, State};
use crate::solver::{integrate, Rk45, SampleGrid, SolveOutcome, StepperOptions, Termination};
use crate::transition::{PeriodMap, TransitionError, RUN_TOLERANCE_FACTOR};

/// Runs `gearbox` over `grid` to `t_end`, handing `observe` the window's samples (indices from
/// `window_start`) and, with index 0, the state at every period start before the window (for
/// the divergence checks: a growing solution is caught within one period of where a full
/// run would catch it).
pub(super) fn propagate<F>(
    gearbox: &Gearbox,
    grid: &SampleGrid,
    window_start: usize,
    t_end: f64,
    options: StepperOptions,
    max_steps: u64,
    mut observe: F,
) -> Result<SolveOutcome, TransitionError>
where
    F: FnMut(usize, f64, &State) -> ControlFlow<String>,
{
    let t_window = grid.time(window_start);
    let period = gearbox.mesh_period();
    let periods = (t_window / period).floor().max(0.0);
    let phase = (t_window - periods * period).clamp(0.0, period);
    let rtol = (options.rtol * RUN_TOLERANCE_FACTOR).max(MIN_RTOL);
    let atol = options.atol * RUN_TOLERANCE_FACTOR;
    let map = PeriodMap::compute(gearbox, (rtol, atol), phase)?;
    let mut stats = map.stats;
    let mut x = gearbox.initial_state();
    for p in 0..periods as u64 {
        let t = p as f64 * period;
        if let ControlFlow::Break(reason) = observe(0, t, &x) {
            return Ok(SolveOutcome {
                termination: Termination::Stopped { t, reason },
                stats,
                t_reached: t,
                samples: 0,
            });
        }
        x = map.advance(&x);
    }
    let window = SampleGrid {
        t0: t_window,
        rate_hz: grid.rate_hz,
        count: grid.count - window_start,
    };
    let mut stepper = Rk45::new(gearbox, t_window, map.to_phase.apply(&x), options);
    let mut outcome = integrate(&mut stepper, t_end, &window, max_steps, |k, t, x| {
        observe(window_start + k, t, x)
    });
    stats += outcome.stats;
    outcome.stats = stats;
    outcome.samples += window_start;
    Ok(outcome)
}
