//! A run by exact propagation (`method = "transition"`): the one-period solution of the
//! linear time-periodic model (every column's interpolants kept) carries the state from
//! period start to period start through the run, and every sample of the steady window is
//! read from it: x(pT + tau) = Phi(tau) v_p + xi(tau). Nothing is integrated but the one
//! period, at the map's tolerance (the run's x [`RUN_TOLERANCE_FACTOR`]). The window's peak
//! tooth forces come from the same solution between the samples ([`window_extremes`]), as an
//! integrated run reads them from its steps.

use std::ops::ControlFlow;

use super::settings::MIN_RTOL;
use crate::model::{Gearbox, State, N_STATE};
use crate::solver::extremes::{probe_times, refine_max, PROBES, REFINE_SHARE};
use crate::solver::{OnSample, SampleGrid, SolveOutcome, StepperOptions, Termination};
use crate::transition::{PeriodFlow, TransitionError, RUN_TOLERANCE_FACTOR};

/// Probe intervals per cycle of the faster mesh when the window's peak forces are read
/// between its samples: the force is smooth (no switches in the linear model), so on each
/// interval [`PROBES`] probes (18 per cycle) and a refinement of the best one by Brent's
/// method find the peak.
const FORCE_INTERVALS_PER_MESH_CYCLE: f64 = 2.0;

/// What a propagated run gives: its outcome, the one-period solution it used, and the
/// window's tooth-force extremes between the samples [mesh 1, 2], N.
pub(super) struct Propagated {
    pub outcome: SolveOutcome,
    pub flow: PeriodFlow,
    pub force_max: [f64; 2],
    pub force_min: [f64; 2],
}

/// Runs `gearbox` over `grid` to `t_end`, handing `observe` the window's samples (indices from
/// `window_start`) and, with index 0, the state at every period start before the window (for
/// the divergence checks: a growing solution is caught within one period of where a full
/// run would catch it).
pub(super) fn propagate<F>(
    gearbox: &Gearbox,
    grid: &SampleGrid,
    window_start: usize,
    options: StepperOptions,
    mut observe: F,
) -> Result<Propagated, TransitionError>
where
    F: OnSample<N_STATE>,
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
    let done = |outcome: SolveOutcome, flow: PeriodFlow, extremes: ([f64; 2], [f64; 2])| {
        Ok(Propagated {
            outcome,
            flow,
            force_max: extremes.0,
            force_min: extremes.1,
        })
    };
    let none = ([f64::NEG_INFINITY; 2], [f64::INFINITY; 2]);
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
                return done(stopped(t, reason, 0), flow, none);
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
            return done(stopped(*t, reason, window_start + k), flow, none);
        }
    }
    let t_reached = times.last().copied().unwrap_or(0.0);
    let outcome = SolveOutcome {
        termination: Termination::Completed,
        stats,
        t_reached,
        samples: window_start + count,
    };
    let window = (times.first().copied().unwrap_or(0.0), t_reached);
    let extremes = window_extremes(gearbox, &flow, &starts, first, window);
    done(outcome, flow, extremes)
}

/// The tooth forces' largest and smallest values over `window` (s) of the propagated run whose
/// periods from `first` on start at `starts`: each period's part of the window cut into
/// [`FORCE_INTERVALS_PER_MESH_CYCLE`] intervals per mesh cycle, all probed in one pass over
/// the solution, and the bracket of each mesh's best probe refined on the solution itself.
fn window_extremes(
    gearbox: &Gearbox,
    flow: &PeriodFlow,
    starts: &[State],
    first: usize,
    (from, to): (f64, f64),
) -> ([f64; 2], [f64; 2]) {
    let period = flow.map.period_s;
    let fastest = gearbox
        .meshes()
        .iter()
        .map(|m| m.frequency_hz)
        .fold(0.0, f64::max);
    let intervals = (FORCE_INTERVALS_PER_MESH_CYCLE * fastest * period)
        .ceil()
        .max(1.0) as usize;
    let h = period / intervals as f64;
    // Each interval inside the window: its period and probe times.
    let mut brackets: Vec<(usize, [f64; PROBES])> = Vec::new();
    for p in 0..starts.len() {
        let t_start = (first + p) as f64 * period;
        for k in 0..intervals {
            let a = (t_start + k as f64 * h).max(from);
            let b = (t_start + (k + 1) as f64 * h).min(to);
            if b > a {
                brackets.push((p, probe_times(a, b)));
            }
        }
    }
    let phase = |p: usize, t: f64| t - (first + p) as f64 * period;
    let queries: Vec<(f64, usize)> = brackets
        .iter()
        .flat_map(|(p, times)| times.iter().map(move |t| (phase(*p, *t), *p)))
        .collect();
    let mut states = vec![State::zeros(); queries.len()];
    flow.states_at(starts, &queries, &mut states);
    let mut max = [f64::NEG_INFINITY; 2];
    let mut min = [f64::INFINITY; 2];
    for i in 0..2 {
        let probed = |b: usize| -> [f64; PROBES] {
            let times = &brackets[b].1;
            std::array::from_fn(|j| gearbox.tooth_force(i, times[j], &states[b * PROBES + j]))
        };
        let force = |b: usize, sign: f64| {
            let (p, v) = (brackets[b].0, starts[brackets[b].0]);
            move |t: f64| sign * gearbox.tooth_force(i, t, &flow.state_at(phase(p, t), &v))
        };
        // The largest of sign x force: the brackets in order of their best probe, each
        // refined while its probe is within REFINE_SHARE of the best refined value (the
        // rule an integrated run's steps follow, in an order that lets the rest be skipped).
        let extreme = |sign: f64| {
            let values: Vec<[f64; PROBES]> = (0..brackets.len())
                .map(|b| probed(b).map(|f| sign * f))
                .collect();
            let top = |b: usize| values[b].iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let scale = values.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
            let mut order: Vec<usize> = (0..brackets.len()).collect();
            order.sort_by(|&a, &b| top(b).total_cmp(&top(a)));
            let mut best = f64::NEG_INFINITY;
            for b in order {
                if top(b) < best - REFINE_SHARE * best.abs().max(scale) {
                    break;
                }
                let refined = refine_max(force(b, sign), &brackets[b].1, &values[b], best, scale);
                best = best.max(refined);
            }
            sign * best
        };
        max[i] = extreme(1.0);
        min[i] = extreme(-1.0);
    }
    (max, min)
}
