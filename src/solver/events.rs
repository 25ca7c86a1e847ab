//! Piecewise-smooth systems: the driving loop that locates every switch of the active piece on
//! the step's dense output and restarts the step there, so that no step straddles a switch
//! (the approach of SciPy's `solve_ivp(events=...)` with a terminal event and a restart, done
//! in one loop).
//!
//! Between switches the system integrates one smooth piece, held fixed (the field is the
//! piece's formula continued past its boundary); an accepted step whose end has a guard on
//! the other side is cut back to the guard's root on the interpolant, the system switches
//! piece there, and the stepper restarts. The method keeps its order across switches, as each
//! step integrates a smooth field.

use nalgebra::SVector;

use super::cpu;
use super::integration::{termination_of, GridCursor, SampleGrid, SolveOutcome};
use super::{DenseOutput, OdeSystem, OnSample, OnStep, Stepper};

/// Root-finding tolerance on t, in units of the time's spacing (SciPy's brentq `xtol = 4 eps`).
const ROOT_ULPS: f64 = 4.0;
/// Root-finding iteration cap (Illinois regula falsi converges superlinearly; bisection-like
/// worst case halves the bracket, 2^-200 is below any step).
const ROOT_MAX_ITER: usize = 200;
/// Largest number of guards a system may have.
pub const MAX_GUARDS: usize = 8;

/// A system that integrates one smooth piece at a time and switches piece where a guard
/// function changes sign. The active piece lives in the system behind interior mutability
/// (a `Cell`), because the stepper borrows the system for the whole run.
pub trait Switched<const N: usize>: OdeSystem<N> {
    /// How many guards there are (at most [`MAX_GUARDS`]).
    fn guard_count(&self) -> usize;
    /// Guard `index` at (t, y): a switch happens where it changes sign.
    fn guard(&self, index: usize, t: f64, y: &SVector<f64, N>) -> f64;
    /// Guard `index` crossed zero at (t, y), upward when `rising`: switch the active piece and
    /// apply the switch's jump to `y` (none for the state itself; a variational system
    /// applies its saltation matrix here).
    fn switch(&self, index: usize, rising: bool, t: f64, y: &mut SVector<f64, N>);
    /// How many leading components of y the guards read (all by default); the root finder
    /// interpolates only those.
    fn guard_components(&self) -> usize {
        N
    }
}

/// A located switch.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Crossing {
    guard: usize,
    rising: bool,
    /// The root's bracket end on the new side, s.
    t: f64,
}

/// The first guard root in the last step, on its interpolant, or `None`.
fn first_crossing<const N: usize, S: Switched<N>, D: DenseOutput<N>>(
    sys: &S,
    dense: &D,
    t0: f64,
    t1: f64,
    signs: &[f64; MAX_GUARDS],
    y1: &SVector<f64, N>,
) -> Option<Crossing> {
    let mut first: Option<Crossing> = None;
    for (guard, &sign) in signs.iter().enumerate().take(sys.guard_count()) {
        let g1 = sys.guard(guard, t1, y1);
        if g1 == 0.0 || g1.signum() == sign {
            continue;
        }
        let upper = first.map_or(t1, |c| c.t);
        let g = |t: f64| {
            if t == t1 {
                g1
            } else {
                sys.guard(guard, t, &dense.eval_leading(t, sys.guard_components()))
            }
        };
        // The earliest root lies before any root already found; a guard whose sign at the
        // earlier bound has already changed brackets there instead.
        let (hi, g_hi) = if upper < t1 {
            let v = g(upper);
            if v == 0.0 || v.signum() == sign {
                continue;
            }
            (upper, v)
        } else {
            (t1, g1)
        };
        let t = bracketed_root(g, t0, hi, sign, g_hi);
        first = Some(Crossing {
            guard,
            rising: sign < 0.0,
            t,
        });
    }
    first
}

/// Illinois regula falsi on [a, b] with g(a) of sign `sign_a` and g(b) = `g_b` of the other:
/// returns the bracket's end on b's side once the bracket is a few ulps wide, so the state
/// there is already past the switch.
fn bracketed_root(g: impl Fn(f64) -> f64, mut a: f64, mut b: f64, sign_a: f64, g_b: f64) -> f64 {
    let mut fa = g(a);
    if fa == 0.0 || fa.signum() != sign_a {
        // The guard left its side within the previous switch's tolerance: treat a as the
        // last point on the old side.
        fa = sign_a * f64::MIN_POSITIVE;
    }
    let mut fb = g_b;
    let mut side = 0i8;
    for _ in 0..ROOT_MAX_ITER {
        let tol = ROOT_ULPS * (b.abs().max(a.abs()).next_up() - b.abs().max(a.abs()));
        if (b - a).abs() <= tol {
            break;
        }
        let mut c = (a * fb - b * fa) / (fb - fa);
        if !(c > a && c < b) {
            c = 0.5 * (a + b);
        }
        let fc = g(c);
        if fc == 0.0 {
            return c;
        }
        if fc.signum() == fb.signum() {
            b = c;
            fb = fc;
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        } else {
            a = c;
            fa = fc;
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        }
    }
    b
}

/// A stepper that can start afresh from a given point (after a switch of the field).
pub trait Restart<const N: usize>: Stepper<N> {
    /// Restarts at (t, y): the last step's history is dropped, the field re-evaluated.
    fn restart(&mut self, t: f64, y: SVector<f64, N>);
}

/// Like [`super::integrate`], for a [`Switched`] system: steps to `t_end`, cutting every step
/// at the first guard root in it, switching the system there and restarting the stepper. The
/// switches are counted in the outcome's `stats.events`.
pub fn integrate_switched<const N: usize, Sys, St, F>(
    sys: &Sys,
    stepper: &mut St,
    t_end: f64,
    grid: &SampleGrid,
    max_steps: u64,
    observe: F,
) -> SolveOutcome
where
    Sys: Switched<N>,
    St: Restart<N>,
    F: OnSample<N>,
{
    integrate_switched_observing_steps(sys, stepper, t_end, grid, max_steps, observe, &mut ())
}

/// [`integrate_switched`], with every accepted step (cut at its switch, so on one piece)
/// also handed to `on_step` with its interpolant.
pub fn integrate_switched_observing_steps<const N: usize, Sys, St, F, O>(
    sys: &Sys,
    stepper: &mut St,
    t_end: f64,
    grid: &SampleGrid,
    max_steps: u64,
    observe: F,
    on_step: &mut O,
) -> SolveOutcome
where
    Sys: Switched<N>,
    St: Restart<N>,
    F: OnSample<N>,
    O: OnStep<N>,
{
    cpu::run_loop(
        #[inline(always)]
        || switched_loop(sys, stepper, t_end, grid, max_steps, observe, on_step),
    )
}

/// The switched loop itself, inlined into each [`cpu`] path's copy.
#[inline(always)]
fn switched_loop<const N: usize, Sys, St, F, O>(
    sys: &Sys,
    stepper: &mut St,
    t_end: f64,
    grid: &SampleGrid,
    max_steps: u64,
    mut observe: F,
    on_step: &mut O,
) -> SolveOutcome
where
    Sys: Switched<N>,
    St: Restart<N>,
    F: OnSample<N>,
    O: OnStep<N>,
{
    assert!(
        sys.guard_count() <= MAX_GUARDS,
        "at most {MAX_GUARDS} guards are supported"
    );
    let mut signs = [0.0; MAX_GUARDS];
    let refresh = |signs: &mut [f64; MAX_GUARDS], t: f64, y: &SVector<f64, N>| {
        for (i, s) in signs.iter_mut().enumerate().take(sys.guard_count()) {
            let g = sys.guard(i, t, y);
            if g != 0.0 {
                *s = g.signum();
            }
        }
    };
    refresh(&mut signs, stepper.t(), stepper.y());
    let mut events = 0u64;
    let mut cursor = GridCursor::start(grid, stepper.t(), stepper.y(), &mut observe);
    let termination = loop {
        if let Some(end) = cursor.termination(stepper, t_end, max_steps) {
            break end;
        }
        if let Err(e) = stepper.step(t_end) {
            break termination_of(e);
        }
        let (t_prev, t_new, y_new) = (stepper.t_prev(), stepper.t(), *stepper.y());
        let dense = stepper.dense_output();
        let crossing = first_crossing(sys, dense, t_prev, t_new, &signs, &y_new);
        let (t_last, y_last) = match crossing {
            Some(c) if c.t < t_new => (c.t, dense.eval(c.t)),
            _ => (t_new, y_new),
        };
        if cursor.stop_at_end(on_step, t_last, &y_last) {
            if t_last < t_new {
                // The run ends where the state that stopped it is: at the switch.
                stepper.restart(t_last, y_last);
            }
            continue;
        }
        if on_step.wants(t_prev, t_last) {
            on_step.step(t_prev, t_last, dense);
        }
        cursor.emit(grid, dense, t_last, &y_last, &mut observe);
        match crossing {
            Some(c) => {
                let mut y = y_last;
                sys.switch(c.guard, c.rising, c.t, &mut y);
                events += 1;
                stepper.restart(c.t, y);
                refresh(&mut signs, c.t, &y);
                signs[c.guard] = if c.rising { 1.0 } else { -1.0 };
            }
            None => refresh(&mut signs, t_new, &y_new),
        }
    };
    let mut stats = stepper.stats();
    stats.events = events;
    SolveOutcome {
        termination,
        stats,
        t_reached: stepper.t(),
        samples: cursor.k,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_root_is_bracketed_to_a_few_ulps_on_the_new_side() {
        let root = std::f64::consts::FRAC_PI_4;
        let g = |t: f64| (t - root).sin();
        let t = bracketed_root(g, 0.0, 2.0, -1.0, g(2.0));
        assert!(t >= root, "{t} is on the new side");
        assert!(t - root < 1e-15, "{}", t - root);
    }
}
