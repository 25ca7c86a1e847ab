//! Period-n orbits (subharmonics: x(nT) = x0 with x(T) != x0). [`Repeated`] sees a periodic
//! system over n of its periods, so shooting finds them with the same Newton iteration,
//! switches and saltation, and the multipliers are the n-period map's. [`settle`] integrates
//! a start until its Poincaré points x(kT) repeat and says after how many periods;
//! [`shoot_period`] shoots the orbit and finds its true (shortest) period.

use nalgebra::{SMatrix, SVector};

use super::shooting::{flow, scaled_rms, shoot, FlowError, Orbit, ShootingError, ShootingOptions};
use super::PeriodicSystem;
use crate::solver::{OdeSystem, SolverStats, Switched};

/// Poincaré points of a settled motion that repeat to this scaled RMS count as periodic; the
/// Newton iteration then refines the orbit.
pub const REPEATS: f64 = 1e-3;

/// A start integrated for a number of periods: where it ended, its Poincaré points' repeat
/// distance for each n = 1..max_period, and the smallest n under [`REPEATS`]; or the known
/// point it came within [`REPEATS`] of, when it did.
#[derive(Debug, Clone, PartialEq)]
pub struct Settled<const N: usize> {
    pub x: SVector<f64, N>,
    /// Scaled RMS of x(KT) - x((K - n)T), n = 1..max_period (empty when it joined).
    pub repeat: Vec<f64>,
    pub period: Option<usize>,
    /// Index into `known` of the point the motion reached.
    pub joined: Option<usize>,
    pub stats: SolverStats,
}

/// Integrates `x0` over `periods` periods (at `opts`' tolerances) and classifies the motion.
/// A Poincaré point within [`REPEATS`] of one of `known` (points of stable orbits already
/// found) ends the integration early: the motion has joined that orbit.
pub fn settle<S: PeriodicSystem<N>, const N: usize>(
    sys: &S,
    x0: &SVector<f64, N>,
    periods: usize,
    max_period: usize,
    opts: &ShootingOptions,
    known: &[SVector<f64, N>],
) -> Result<Settled<N>, FlowError> {
    let scale = sys.scale();
    let mut points = vec![*x0];
    let mut stats = SolverStats::default();
    // A start turned by a rigid-body angle reaches the orbit turned by it: compared turned
    // back, it joins as soon as it is near (it ran every period and shot again before).
    let known: Vec<SVector<f64, N>> = known.iter().map(|p| sys.canonical(p)).collect();
    for _ in 0..periods.max(2 * max_period) {
        let (next, s) = flow(sys, points.last().expect("a start"), opts)?;
        stats += s;
        let turned_back = sys.canonical(&next);
        if let Some(i) = known
            .iter()
            .position(|p| scaled_rms(&(turned_back - p), &scale) < REPEATS)
        {
            return Ok(Settled {
                x: next,
                repeat: Vec::new(),
                period: None,
                joined: Some(i),
                stats,
            });
        }
        points.push(next);
    }
    let last = points.len() - 1;
    let repeat: Vec<f64> = (1..=max_period)
        .map(|n| scaled_rms(&(points[last] - points[last - n]), &scale))
        .collect();
    let period = repeat.iter().position(|&d| d < REPEATS).map(|i| i + 1);
    Ok(Settled {
        x: points[last],
        repeat,
        period,
        joined: None,
        stats,
    })
}

/// Shoots the period-`n` orbit near `x`; when it returns sooner (a transient with a negative
/// multiplier repeats every second period first), the orbit of its shortest period. The
/// orbit and that period.
pub fn shoot_period<S: PeriodicSystem<N> + Clone, const N: usize, const M: usize>(
    sys: &S,
    x: &SVector<f64, N>,
    n: usize,
    opts: &ShootingOptions,
) -> Result<(Orbit<N>, usize), ShootingError> {
    let shot = |x: &SVector<f64, N>, n: usize| {
        shoot::<_, N, M>(
            &Repeated {
                inner: sys.clone(),
                times: n,
            },
            x,
            opts,
        )
    };
    let orbit = shot(x, n)?;
    let scale = sys.scale();
    let mut y = orbit.x0;
    for d in 1..n {
        let Ok((next, _)) = flow(sys, &y, opts) else {
            break;
        };
        y = next;
        if n.is_multiple_of(d) && scaled_rms(&(y - orbit.x0), &scale) < 10.0 * opts.tolerance {
            if let Ok(mut shorter) = shot(&orbit.x0, d) {
                shorter.stats += orbit.stats;
                return Ok((shorter, d));
            }
        }
    }
    Ok((orbit, n))
}

/// `inner` with period `times` x its own.
#[derive(Clone)]
pub struct Repeated<S> {
    pub inner: S,
    /// How many of the inner system's periods make one period here (1 or more).
    pub times: usize,
}

impl<S: OdeSystem<N>, const N: usize> OdeSystem<N> for Repeated<S> {
    fn rhs(&self, t: f64, y: &SVector<f64, N>) -> SVector<f64, N> {
        self.inner.rhs(t, y)
    }

    fn jacobian(&self, t: f64, y: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        self.inner.jacobian(t, y)
    }
}

impl<S: Switched<N>, const N: usize> Switched<N> for Repeated<S> {
    fn guard_count(&self) -> usize {
        self.inner.guard_count()
    }

    fn guard(&self, index: usize, t: f64, y: &SVector<f64, N>) -> f64 {
        self.inner.guard(index, t, y)
    }

    fn switch(&self, index: usize, rising: bool, t: f64, y: &mut SVector<f64, N>) {
        self.inner.switch(index, rising, t, y)
    }

    fn guard_components(&self) -> usize {
        self.inner.guard_components()
    }
}

impl<S: PeriodicSystem<N>, const N: usize> PeriodicSystem<N> for Repeated<S> {
    fn period(&self) -> f64 {
        self.times.max(1) as f64 * self.inner.period()
    }

    fn enter(&self, t: f64, y: &SVector<f64, N>) {
        self.inner.enter(t, y)
    }

    fn guard_gradient(&self, index: usize, t: f64, y: &SVector<f64, N>) -> (SVector<f64, N>, f64) {
        self.inner.guard_gradient(index, t, y)
    }

    fn gauges(&self) -> Vec<SVector<f64, N>> {
        self.inner.gauges()
    }

    fn neutral_multipliers(&self) -> usize {
        self.inner.neutral_multipliers()
    }

    fn canonical(&self, x: &SVector<f64, N>) -> SVector<f64, N> {
        self.inner.canonical(x)
    }

    fn scale(&self) -> SVector<f64, N> {
        self.inner.scale()
    }

    fn jacobian_product(&self, t: f64, y: &SVector<f64, N>, columns: &[f64], out: &mut [f64]) {
        self.inner.jacobian_product(t, y, columns, out)
    }

    fn known_sensitivities(&self, duration: f64) -> Vec<(SVector<f64, N>, SVector<f64, N>)> {
        self.inner.known_sensitivities(duration)
    }
}
