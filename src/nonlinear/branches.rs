//! Every branch of the speed response: the period-1 branch continued from the lowest speed,
//! the period-2n branches born where a period-n branch doubles its period (found by shooting
//! 2n periods from the orbit pushed along the eigenvector of its multiplier near -1: the
//! direction the doubled orbit grows in; Seydel, "Practical bifurcation and stability
//! analysis", 2010, section 7.6), and the orbits the attractor search finds at grid speeds on
//! no branch yet (isolated branches, which no continuation from the lowest speed reaches).
//! Each new branch is continued both ways across the range.

use nalgebra::DMatrix;
use rayon::prelude::*;
use serde::Serialize;

use super::attractors::{attractors, AttractorOptions};
use super::orbits::VARIATIONAL;
use crate::model::{ContactSystem, Dof, Gearbox, GearboxParams, ParamError, State, N_STATE};
use crate::orbit::{
    continue_both_ways, flow, flow_with_monodromy, scaled_rms, shoot, shoot_period,
    BifurcationKind, Branch, ContinuationOptions, Orbit, PeriodicSystem, Repeated, ShootingOptions,
};
use crate::simulation::Signal;
use crate::solver::SolverStats;

/// Sizes of the push along the flip eigenvector, in scaled units (tried in turn): the
/// doubled orbit's amplitude grows from 0 at its birth, and the nearest branch point may
/// sit a little way past it.
const FLIP_PUSHES: [f64; 3] = [0.02, 0.1, 0.5];
/// An orbit is on a branch when its state (at any of its n phases) is within this scaled
/// RMS of the branch's state interpolated to its speed.
const ON_BRANCH: f64 = 0.05;
/// A period-n branch ends where its state comes within this scaled RMS of repeating after
/// d < n periods (or within half its start's distance, when that is smaller): the doubled
/// orbit's amplitude shrinks as the square root of the distance to the period doubling, and
/// the corrector fails at the doubling itself, where the branches cross.
const COLLAPSED: f64 = 0.02;
/// An orbit within this many times [`COLLAPSED`] of repeating sooner is near its doubling.
const NEARLY_COLLAPSED: f64 = 5.0;
/// A new branch's first step, as a share of its start's distance from the shorter period.
const FIRST_STEP_SHARE: f64 = 0.1;
/// Two shot orbits are one when their states agree to this scaled RMS (at some phase).
const SAME_ORBIT: f64 = 1e-4;
/// A secondary branch may take this share of the primary's points each way (its orbits cost
/// n times as much, and a wandering subharmonic branch should not hold up the response).
const SECONDARY_POINTS_SHARE: usize = 5;
/// Branches traced at most (the primary counted): a bound on the work where a cascade of
/// period doublings or many isolated orbits would otherwise grow without end.
pub const MAX_BRANCHES: usize = 12;

crate::named_enum! {
/// Where a branch of the speed response comes from.
pub enum BranchSource ("branch source") {
    /// The period-1 orbit continued from the lowest speed.
    Primary = "primary",
    /// Born at a period doubling of its parent branch.
    PeriodDoubling = "period_doubling",
    /// Found by the attractor search at a grid speed, on no other branch.
    Isolated = "isolated",
}
}

/// How a branch was found.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BranchOrigin {
    pub source: BranchSource,
    /// The branch it was born on (period doubling only).
    pub parent: Option<usize>,
    /// Speed of the orbit it was started from, rpm.
    pub speed_rpm: f64,
}

/// One traced branch, before sampling.
pub(super) struct Traced {
    pub origin: BranchOrigin,
    /// Period in periods of the field.
    pub period_multiple: usize,
    pub branch: Branch<N_STATE>,
}

/// The gearbox at driver speed `rpm` with the torque of `base` (power scaled).
pub(super) fn at_speed(base: &GearboxParams, rpm: f64) -> Result<Gearbox, ParamError> {
    let mut p = base.clone();
    p.power_w = base.power_w * rpm / base.speed_rpm;
    p.speed_rpm = rpm;
    p.validate()
}

/// The system of period `times` periods at each speed.
fn family(
    base: &GearboxParams,
    times: usize,
) -> impl Fn(f64) -> Result<Repeated<ContactSystem<'static>>, String> + '_ {
    move |rpm| {
        at_speed(base, rpm)
            .map(|g| Repeated {
                inner: ContactSystem::owned(g),
                times,
            })
            .map_err(|e| e.to_string())
    }
}

/// The period doublings of `traced[*next..]`, each born branch continued with `copts`
/// and its own doublings followed in turn (up to `max_period` and [`MAX_BRANCHES`]);
/// `*next` counts the branches whose doublings are done. Their cost goes to `stats`.
pub(super) fn doubled_branches(
    base: &GearboxParams,
    traced: &mut Vec<Traced>,
    next: &mut usize,
    copts: &ContinuationOptions,
    max_period: usize,
    stats: &mut SolverStats,
) {
    while *next < traced.len() && traced.len() < MAX_BRANCHES {
        let starts = doubled_starts(base, &traced[*next], copts, max_period, stats);
        for (orbit, rpm) in starts {
            let origin = BranchOrigin {
                source: BranchSource::PeriodDoubling,
                parent: Some(*next),
                speed_rpm: rpm,
            };
            let times = 2 * traced[*next].period_multiple;
            add(base, traced, origin, times, &orbit, copts, stats);
        }
        *next += 1;
    }
}

/// The orbits the attractor search found on no traced branch, each continued both ways as
/// an isolated branch, in the search's order, and the doublings of each followed before the
/// next speed's (see [`doubled_branches`]).
pub(super) fn isolated_branches(
    base: &GearboxParams,
    traced: &mut Vec<Traced>,
    next: &mut usize,
    copts: &ContinuationOptions,
    max_period: usize,
    searched: &[Searched],
    stats: &mut SolverStats,
) {
    for Searched { rpm, orbits, .. } in searched {
        if traced.len() >= MAX_BRANCHES {
            break;
        }
        for (orbit, times) in orbits {
            let origin = BranchOrigin {
                source: BranchSource::Isolated,
                parent: None,
                speed_rpm: *rpm,
            };
            add(base, traced, origin, *times, orbit, copts, stats);
        }
        doubled_branches(base, traced, next, copts, max_period, stats);
    }
}

/// Continues `orbit` (period `times`, at `origin.speed_rpm`) both ways as a new branch,
/// unless it lies on a traced one.
fn add(
    base: &GearboxParams,
    traced: &mut Vec<Traced>,
    origin: BranchOrigin,
    times: usize,
    orbit: &Orbit<N_STATE>,
    copts: &ContinuationOptions,
    stats: &mut SolverStats,
) {
    let rpm = origin.speed_rpm;
    if traced.len() >= MAX_BRANCHES || on_traced(base, traced, &orbit.x0, times, rpm) {
        return;
    }
    let start = shorter_period_distance(base, &orbit.x0, times, rpm);
    let (lo, hi) = copts.range;
    if beside_a_collapsed_end(traced, times, rpm, start, copts.max_step * (hi - lo).abs()) {
        return;
    }
    let fam = family(base, times);
    // The start may itself lie close to where it collapses (just past a period doubling):
    // the branch ends where its distance falls to half the start's.
    let threshold = COLLAPSED.min(0.5 * start);
    let collapsed = |x: &State, rpm: f64| shorter_period_distance(base, x, times, rpm) < threshold;
    // A first step short against that distance, so that the corrector does not cross over
    // to the shorter period's branch close by.
    let copts = ContinuationOptions {
        initial_step: copts.initial_step.min(FIRST_STEP_SHARE * start),
        max_points: copts.max_points / SECONDARY_POINTS_SHARE,
        ..*copts
    };
    let branch =
        continue_both_ways::<_, _, N_STATE, VARIATIONAL>(&fam, orbit, rpm, &copts, &collapsed);
    *stats += branch.stats;
    traced.push(Traced {
        origin,
        period_multiple: times,
        branch,
    });
}

/// Whether an orbit of period `times` at `rpm`, `distance` from repeating sooner, is the
/// stretch between a traced branch's collapsed end and the doubling it collapses into: the
/// branch stops where its distance falls below [`COLLAPSED`], a little short of the
/// doubling, and an orbit there (nearly collapsed too, within `reach` rpm of that end) is the
/// same branch, not a new one. Without this, the search at a speed in that stretch, or the
/// doubling at the branch's other end, traced it again.
fn beside_a_collapsed_end(
    traced: &[Traced],
    times: usize,
    rpm: f64,
    distance: f64,
    reach: f64,
) -> bool {
    distance < NEARLY_COLLAPSED * COLLAPSED
        && traced
            .iter()
            .filter(|t| t.period_multiple == times && t.origin.source != BranchSource::Primary)
            .flat_map(|t| [t.branch.points.first(), t.branch.points.last()])
            .flatten()
            .any(|end| (end.parameter - rpm).abs() <= reach)
}

/// How far the period-`times` orbit through `x` at `rpm` is from repeating sooner: the
/// smallest scaled RMS of x(dT) - x over the proper divisors d of `times` (infinite for
/// period 1 or where a flow fails). Near 0 it is an orbit of the shorter period, which the
/// longer period's continuation would otherwise follow on as its own.
fn shorter_period_distance(base: &GearboxParams, x: &State, times: usize, rpm: f64) -> f64 {
    let Ok(g) = at_speed(base, rpm) else {
        return f64::INFINITY;
    };
    let sys = ContactSystem::owned(g);
    let scale = sys.scale();
    let opts = ShootingOptions::default();
    let mut y = *x;
    let mut nearest = f64::INFINITY;
    for d in 1..times {
        let Ok((next, _)) = flow(&sys, &y, &opts) else {
            return f64::INFINITY;
        };
        y = next;
        if times.is_multiple_of(d) {
            nearest = nearest.min(scaled_rms(&(y - x), &scale));
        }
    }
    nearest
}

/// Period-2n orbits near each period doubling of `parent` (period n), with their speeds.
fn doubled_starts(
    base: &GearboxParams,
    parent: &Traced,
    copts: &ContinuationOptions,
    max_period: usize,
    stats: &mut SolverStats,
) -> Vec<(Orbit<N_STATE>, f64)> {
    let times = parent.period_multiple;
    if 2 * times > max_period {
        return Vec::new();
    }
    let points = &parent.branch.points;
    let doublings: Vec<_> = parent
        .branch
        .bifurcations
        .iter()
        .filter(|b| b.kind == BifurcationKind::PeriodDoubling)
        .collect();
    // Each doubling's shots are independent of the others': in parallel.
    let shots: Vec<_> = doublings
        .par_iter()
        .map(|b| {
            let mut work = SolverStats::default();
            // The points on either side: the doubled orbit exists on one of them.
            let sides = [b.point, b.point.saturating_sub(1)];
            let shot = sides.iter().filter_map(|&i| points.get(i)).find_map(|p| {
                let g = at_speed(base, p.parameter).ok()?;
                let sys = Repeated {
                    inner: ContactSystem::owned(g),
                    times,
                };
                doubled_orbit(&sys, &p.x0, copts, &mut work).map(|o| (o, p.parameter))
            });
            (shot, work)
        })
        .collect();
    let mut found = Vec::new();
    for (shot, work) in shots {
        *stats += work;
        found.extend(shot);
    }
    found
}

/// The period-2n orbit grown from the period-n orbit at `x0` of `sys`, if shooting from
/// `x0` pushed along the flip eigenvector reaches one.
fn doubled_orbit(
    sys: &Repeated<ContactSystem<'static>>,
    x0: &State,
    copts: &ContinuationOptions,
    stats: &mut SolverStats,
) -> Option<Orbit<N_STATE>> {
    let loose = copts.shooting.for_monodromy();
    let (_, phi, s) = flow_with_monodromy::<_, N_STATE, VARIATIONAL>(sys, x0, &loose).ok()?;
    *stats += s;
    let scale = sys.scale();
    let v = flip_vector(&phi, &scale)?;
    let doubled = 2 * sys.times;
    for push in FLIP_PUSHES {
        for sign in [1.0, -1.0] {
            let x = x0 + (sign * push) * v.component_mul(&scale);
            let shot =
                shoot_period::<_, N_STATE, VARIATIONAL>(&sys.inner, &x, doubled, &copts.shooting);
            match shot {
                Ok((orbit, n)) => {
                    *stats += orbit.stats;
                    if n == doubled {
                        return Some(orbit);
                    }
                }
                Err(e) => *stats += e.stats,
            }
        }
    }
    None
}

/// The unit eigenvector (in scaled units) of the real multiplier of `phi` nearest -1.
fn flip_vector(phi: &nalgebra::SMatrix<f64, N_STATE, N_STATE>, scale: &State) -> Option<State> {
    let scaled = DMatrix::from_fn(N_STATE, N_STATE, |i, j| phi[(i, j)] * scale[j] / scale[i]);
    let mu = scaled
        .clone()
        .complex_eigenvalues()
        .iter()
        .filter(|m| m.im.abs() <= 1e-9 * m.norm() && m.re < 0.0)
        .map(|m| m.re)
        .min_by(|a, b| (a + 1.0).abs().total_cmp(&(b + 1.0).abs()))?;
    let shifted = scaled - DMatrix::identity(N_STATE, N_STATE) * mu;
    let svd = shifted.svd(false, true);
    let v_t = svd.v_t?;
    let row = v_t.row(svd.singular_values.imin());
    Some(State::from_fn(|i, _| row[i]))
}

/// The stable periodic orbits the attractor search found at one speed.
pub(super) struct Searched {
    pub(super) rpm: f64,
    /// Each orbit with its period, in periods of the field.
    pub(super) orbits: Vec<(Orbit<N_STATE>, usize)>,
    pub(super) stats: SolverStats,
}

/// The attractor search at every one of `speeds`, in parallel on the current rayon pool
/// (they are independent of each other and of the branches).
pub(super) fn search_all(
    base: &GearboxParams,
    speeds: &[f64],
    copts: &ContinuationOptions,
    max_period: usize,
) -> Vec<Searched> {
    speeds
        .par_iter()
        .map(|&rpm| search(base, rpm, copts, max_period))
        .collect()
}

/// The stable periodic orbits the attractor search finds at `rpm`, with their periods.
fn search(
    base: &GearboxParams,
    rpm: f64,
    copts: &ContinuationOptions,
    max_period: usize,
) -> Searched {
    let mut stats = SolverStats::default();
    let mut orbits = Vec::new();
    let opts = AttractorOptions {
        max_period,
        shooting: copts.shooting,
        ..AttractorOptions::default()
    };
    let found = at_speed(base, rpm)
        .ok()
        .and_then(|g| attractors(&g, Signal::Speed(Dof::Load), &opts).ok());
    for o in found.iter().flat_map(|f| f.stable_orbits()) {
        stats.rhs_evals += o.steady.rhs_evals;
        let orbit = Orbit {
            x0: State::from_column_slice(&o.steady.initial_state),
            period: o.steady.period_s,
            monodromy: Default::default(),
            multipliers: o.multipliers.clone(),
            residuals: o.residuals.clone(),
            events_per_period: o.events_per_period,
            stats: SolverStats::default(),
        };
        orbits.push((orbit, o.period_multiple));
    }
    Searched { rpm, orbits, stats }
}

/// Whether the period-`times` orbit through `x0` at `rpm` lies on a traced branch of its
/// period: its state at some whole period of the field within [`ON_BRANCH`] of the branch's
/// state interpolated linearly between the points around `rpm`.
fn on_traced(base: &GearboxParams, traced: &[Traced], x0: &State, times: usize, rpm: f64) -> bool {
    let Ok(g) = at_speed(base, rpm) else {
        return false;
    };
    let sys = ContactSystem::owned(g);
    let scale = sys.scale();
    let opts = ShootingOptions::default();
    let mut phases = vec![*x0];
    for _ in 1..times {
        match flow(&sys, phases.last().expect("a phase"), &opts) {
            Ok((x, _)) => phases.push(x),
            Err(_) => break,
        }
    }
    let near = |x: &State, tolerance: f64| {
        phases
            .iter()
            .any(|p| scaled_rms(&(p - x), &scale) < tolerance)
    };
    let repeated = Repeated {
        inner: sys.clone(),
        times,
    };
    traced
        .iter()
        .filter(|t| t.period_multiple == times)
        .flat_map(|t| t.branch.points.windows(2))
        .filter_map(|w| {
            let (a, b) = (w[0].parameter, w[1].parameter);
            let (lo, hi) = (a.min(b), a.max(b));
            if !(lo..=hi).contains(&rpm) {
                return None;
            }
            let s = if hi > lo { (rpm - a) / (b - a) } else { 0.0 };
            Some(w[0].x0 + (w[1].x0 - w[0].x0) * s)
        })
        .any(|x| {
            // Between widely spaced points the interpolation may miss by more than the
            // tolerance: the branch's own orbit at `rpm`, shot from it, settles the question.
            near(&x, ON_BRANCH)
                || shoot::<_, N_STATE, VARIATIONAL>(&repeated, &x, &opts)
                    .is_ok_and(|o| near(&o.x0, SAME_ORBIT))
        })
}
