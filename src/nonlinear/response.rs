//! The speed response of a gearbox with backlash: its periodic orbit continued in the driver
//! speed by pseudo-arclength ([`crate::orbit::continue_orbit`]), so that folds are passed
//! and the unstable branch between them is traced, with Floquet stability at every point;
//! every other branch (period-doubled, isolated: [`super::branches`]) traced the same way; and
//! a run-up and a run-down in time ([`super::speed_sweep`]) whose jumps show the hysteresis
//! a test rig would. The torque is held at its operating value while the speed varies (the
//! power scales with the speed), as in a frequency response at constant mean load (Kahraman
//! and Singh, J. Sound Vib. 142, 1990).

use crate::util::option_style::spelled;
use crate::util::shown::Shown;
use rayon::prelude::*;
use serde::Serialize;

use super::branches::{
    at_speed, doubled_branches, isolated_branches, search_all, BranchOrigin, BranchSource, Traced,
};
use super::orbits::{contact_orbits, sample_orbit, VARIATIONAL};
use super::ramp::{speed_sweep, SpeedSweep, SweepDirection};
use crate::campbell::{campbell, Crossing, SpeedRange};
use crate::floquet::FloquetError;
use crate::modal::{self, ModalError};
use crate::model::{ContactSystem, Dof, Gearbox, GearboxParams, ParamError, State, N_STATE};
use crate::orbit::{
    continue_orbit, scaled_rms, shoot, Bifurcation, BifurcationKind, BranchEnd,
    ContinuationOptions, Multipliers, Orbit, PeriodicSystem, Repeated, ShootingOptions,
};
use crate::simulation::Signal;
use crate::solver::SolverStats;

/// Most search speeds of a response (each search is about a second).
pub const MAX_SEARCH_POINTS: usize = 100;
/// Fewest and most points of a speed response (each point is a few shooting solves): the one
/// bound of `response --points`, Python's `points=` and a study's `response_points`.
pub const RESPONSE_POINTS: [usize; 2] = [4, 2000];
/// A sweep's bin follows a branch when its dynamic factor is within this share of the
/// branch's stable orbit at the bin's speed.
const FOLLOWS: f64 = 0.05;

/// Settings of a speed response.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ResponseOptions {
    /// Driver speeds covered, rpm.
    pub range: SpeedRange,
    /// At least this many points across the range (the continuation's largest step is
    /// 1 / points of it) and the sweeps' speed bins (default 60).
    pub points: usize,
    /// Duration of each run-up and run-down, s (0: no sweeps; default 20).
    pub sweep_time_s: f64,
    /// Samples per period for each orbit's metrics (default 128).
    pub samples_per_period: usize,
    /// Mesh harmonics of the Campbell crossings marked (default 2).
    pub harmonics: u32,
    /// Longest period of the branches traced, in mesh periods: period doublings are
    /// followed up to it, and the attractor search looks for orbits up to it (default 4).
    pub max_period: usize,
    /// Speeds, evenly spaced inside the range, where the attractor search looks for orbits
    /// on no traced branch (each about a second; 0: none; default 5 in `gearsweep response`).
    pub search_points: usize,
    pub shooting: ShootingOptions,
}

/// Lowest speed of a response, a share of the gearbox's nominal speed. A period-1 orbit's
/// shooting integrates one mesh period, so its cost grows as 1/speed: 4 s at 2 rpm for the
/// seed (0.25 %), a search that never ends at 0.01 rpm; 1 % keeps each orbit near a second.
pub const MIN_SPEED_FRACTION: f64 = 0.01;

/// Why a speed response cannot be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ResponseError {
    #[error("the gearbox at {} rpm is not valid: {source}", Shown(*rpm))]
    Invalid { rpm: f64, source: ParamError },
    #[error("{0}; the speed response needs a periodic system (time-phased meshes, constant torques, torque driver and load, no gear errors)")]
    NotPeriodic(FloquetError),
    #[error("no periodic orbit at the start speed {rpm} rpm from any start; the motion there is not periodic (try another {})", spelled("--speed-range"))]
    NoStartOrbit { rpm: f64 },
    #[error("the speed range starts at {} rpm, below {} rpm ({} % of the gearbox's {} rpm), where shooting a mesh period costs too long (the cost grows as 1/speed); give {} from {} rpm up", Shown(*rpm), Shown(*floor_rpm), 100.0 * MIN_SPEED_FRACTION, Shown(*nominal_rpm), spelled("--speed-range"), Shown(*floor_rpm))]
    TooSlow {
        rpm: f64,
        floor_rpm: f64,
        nominal_rpm: f64,
    },
    #[error(transparent)]
    Modal(#[from] ModalError),
    #[error("sampling an orbit failed: {0}")]
    Sample(FloquetError),
}

impl ResponseError {
    /// An invalid gearbox or a system that is not periodic is the request's; no orbit to
    /// start from found no answer; a failed modal analysis or sampling is the numerics'.
    pub fn kind(&self) -> crate::util::error_kind::ErrorKind {
        use crate::util::error_kind::ErrorKind;
        match self {
            ResponseError::Invalid { .. }
            | ResponseError::NotPeriodic(_)
            | ResponseError::TooSlow { .. } => ErrorKind::BadInput,
            ResponseError::NoStartOrbit { .. } => ErrorKind::NoAnswer,
            ResponseError::Modal(_) | ResponseError::Sample(_) => ErrorKind::Internal,
        }
    }
}

/// One orbit of the branch.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResponsePoint {
    pub speed_rpm: f64,
    /// Peak tooth force over the static one [mesh 1, 2].
    pub dynamic_factor: [f64; 2],
    /// RMS of the load speed's fluctuation over the orbit, rad/s.
    pub load_speed_rms: f64,
    /// Share of the period with the teeth apart [mesh 1, 2].
    pub contact_loss: [f64; 2],
    /// Share of the period on the back flank [mesh 1, 2].
    pub back_contact: [f64; 2],
    pub stable: bool,
    /// Largest multiplier modulus (rigid-body pair left out).
    pub max_modulus: f64,
}

/// One branch of the speed response.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResponseBranch {
    /// Its index in [`SpeedResponse::branches`] (0: the primary).
    pub id: usize,
    pub origin: BranchOrigin,
    /// Its orbits' period, in mesh periods (the field's period).
    pub period_multiple: usize,
    /// The orbits in order of arclength (the speed turns back at folds).
    pub points: Vec<ResponsePoint>,
    /// Folds, period doublings and tori on the branch (parameter in rpm).
    pub bifurcations: Vec<Bifurcation>,
    pub end: BranchEnd,
}

/// The speed response.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpeedResponse {
    pub range: SpeedRange,
    /// Backlash of the meshes, m.
    pub backlash_m: [f64; 2],
    /// Every branch traced: the primary (the period-1 orbit from the lowest speed) first.
    pub branches: Vec<ResponseBranch>,
    /// The largest dynamic factor of a stable orbit over every branch, its speed and its
    /// branch (NaN and None when no orbit is stable).
    pub dynamic_factor_peak: f64,
    pub speed_at_peak_rpm: f64,
    pub branch_at_peak: Option<usize>,
    /// Width of the speed intervals where orbits of the primary branch coexist (between
    /// paired folds), rpm; 0 without folds.
    pub hysteresis_rpm: f64,
    /// Length of the primary branch (in rpm, summed over its segments) where the orbit is
    /// unstable: there the motion is on another branch or not periodic.
    pub unstable_rpm: f64,
    /// Speeds where the attractor search looked for orbits on no branch, rpm.
    pub search_speeds_rpm: Vec<f64>,
    pub run_up: Option<SpeedSweep>,
    pub run_down: Option<SpeedSweep>,
    /// Width between the run-up's and the run-down's jumps, rpm (when both swept).
    pub sweep_hysteresis_rpm: Option<f64>,
    /// Campbell crossings of the linear model inside the range.
    pub crossings: Vec<Crossing>,
    /// Natural frequencies of the linear (mean-stiffness) model, Hz.
    pub natural_hz: Vec<f64>,
    pub stats: SolverStats,
}

impl SpeedResponse {
    /// The primary branch: the period-1 orbit continued from the lowest speed.
    pub fn primary(&self) -> &ResponseBranch {
        &self.branches[0]
    }
}

/// The speed response of `gearbox` over `opts.range`.
pub fn speed_response(
    gearbox: &Gearbox,
    opts: &ResponseOptions,
) -> Result<SpeedResponse, ResponseError> {
    let base = gearbox.params().clone();
    let (lo, hi) = (opts.range.min_rpm, opts.range.max_rpm);
    let floor_rpm = MIN_SPEED_FRACTION * base.speed_rpm;
    if lo < floor_rpm {
        return Err(ResponseError::TooSlow {
            rpm: lo,
            floor_rpm,
            nominal_rpm: base.speed_rpm,
        });
    }
    let build =
        |rpm: f64| at_speed(&base, rpm).map_err(|source| ResponseError::Invalid { rpm, source });
    let start_box = build(lo)?;
    build(hi)?;
    let natural_hz = modal::analyse(&gearbox.linear_mesh())?.natural_frequencies_hz();
    let start = start_orbit(&start_box, opts)?;
    // A corrector may wander outside the range (or to a negative speed): that gearbox is
    // refused and the step halved.
    let family = |rpm: f64| {
        at_speed(&base, rpm)
            .map(ContactSystem::owned)
            .map_err(|e| e.to_string())
    };
    let points = opts.points.max(2) as f64;
    let copts = ContinuationOptions {
        range: (lo, hi),
        max_step: 1.0 / points,
        initial_step: 0.5 / points,
        max_points: 50 * opts.points.max(2),
        shooting: opts.shooting,
        ..ContinuationOptions::default()
    };
    let search_speeds_rpm = if gearbox.has_backlash() {
        search_speeds(opts)
    } else {
        Vec::new()
    };
    // The primary branch and the branches born at its period doublings on one thread; the
    // attractor searches and the sweeps, which need no branch, beside it. Then the searched
    // orbits on no branch yet.
    let with_backlash = gearbox.has_backlash();
    let (traced, (searched, (run_up, run_down))) = rayon::join(
        || {
            let primary = continue_orbit::<_, _, N_STATE, VARIATIONAL>(&family, &start, lo, &copts);
            let mut tree = Tree {
                stats: primary.stats,
                traced: vec![Traced {
                    origin: BranchOrigin {
                        source: BranchSource::Primary,
                        parent: None,
                        speed_rpm: lo,
                    },
                    period_multiple: 1,
                    branch: primary,
                }],
                next: 0,
            };
            // Without backlash the orbit is unique and a period doubling is a parametric
            // instability (no doubled orbit): there is nothing else to trace.
            if with_backlash {
                let Tree {
                    traced,
                    next,
                    stats,
                } = &mut tree;
                doubled_branches(&base, traced, next, &copts, opts.max_period, stats);
            }
            tree
        },
        || {
            rayon::join(
                || search_all(&base, &search_speeds_rpm, &copts, opts.max_period),
                || sweeps(&base, opts),
            )
        },
    );
    let Tree {
        mut traced,
        mut next,
        mut stats,
    } = traced;
    for s in &searched {
        stats += s.stats;
    }
    isolated_branches(
        &base,
        &mut traced,
        &mut next,
        &copts,
        opts.max_period,
        &searched,
        &mut stats,
    );
    // Every point's orbit sampled in parallel (each is independent of the others).
    let sampled = traced
        .par_iter()
        .enumerate()
        .map(|(id, t)| {
            let mut work = SolverStats::default();
            sample_branch(&base, id, t, opts, &mut work).map(|b| (b, work))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut branches = Vec::with_capacity(sampled.len());
    for (branch, work) in sampled {
        stats += work;
        branches.push(branch);
    }
    let (dynamic_factor_peak, speed_at_peak_rpm, branch_at_peak) = peak(&branches);
    let run_up = run_up.map(|s| follow(s, &branches));
    let run_down = run_down.map(|s| follow(s, &branches));
    let sweep_hysteresis_rpm = match (&run_up, &run_down) {
        (Some(u), Some(d)) if u.jump_size != 0.0 && d.jump_size != 0.0 => {
            Some((u.jump_rpm - d.jump_rpm).abs())
        }
        _ => None,
    };
    let diagram = campbell(
        gearbox,
        &natural_hz,
        opts.range,
        crate::campbell::ExcitationOrders::mesh(opts.harmonics),
    );
    Ok(SpeedResponse {
        range: opts.range,
        backlash_m: [gearbox.meshes()[0].backlash, gearbox.meshes()[1].backlash],
        hysteresis_rpm: coexistence_width(&branches[0].bifurcations),
        unstable_rpm: unstable_length(&branches[0].points),
        branches,
        dynamic_factor_peak,
        speed_at_peak_rpm,
        branch_at_peak,
        search_speeds_rpm,
        run_up,
        run_down,
        sweep_hysteresis_rpm,
        crossings: diagram.crossings,
        natural_hz,
        stats,
    })
}

/// The branches traced so far, how many of them have had their period doublings followed,
/// and the work of it all.
struct Tree {
    traced: Vec<Traced>,
    next: usize,
    stats: SolverStats,
}

/// The orbit the continuation starts from: the preferred one at the lowest speed.
fn start_orbit(
    start_box: &Gearbox,
    opts: &ResponseOptions,
) -> Result<Orbit<N_STATE>, ResponseError> {
    let signal = Signal::Speed(Dof::Load);
    let orbits = contact_orbits(start_box, opts.samples_per_period, signal, &opts.shooting)
        .map_err(ResponseError::NotPeriodic)?;
    let start =
        orbits
            .preferred()
            .or(orbits.orbits.first())
            .ok_or(ResponseError::NoStartOrbit {
                rpm: opts.range.min_rpm,
            })?;
    Ok(Orbit {
        x0: State::from_column_slice(&start.steady.initial_state),
        period: start.steady.period_s,
        monodromy: Default::default(),
        multipliers: start.multipliers.clone(),
        residuals: start.residuals.clone(),
        events_per_period: start.events_per_period,
        stats: SolverStats::default(),
    })
}

/// Speeds of the attractor search: `opts.search_points` bin centres across the range.
fn search_speeds(opts: &ResponseOptions) -> Vec<f64> {
    let (lo, hi) = (opts.range.min_rpm, opts.range.max_rpm);
    let n = opts.search_points;
    (0..n)
        .map(|k| lo + (k as f64 + 0.5) * (hi - lo) / n as f64)
        .collect()
}

/// Each orbit of a traced branch sampled over its period for its metrics.
fn sample_branch(
    base: &GearboxParams,
    id: usize,
    t: &Traced,
    opts: &ResponseOptions,
    stats: &mut SolverStats,
) -> Result<ResponseBranch, ResponseError> {
    let times = t.period_multiple;
    let sampled = t
        .branch
        .points
        .par_iter()
        .map(|p| {
            let g = at_speed(base, p.parameter).expect("speeds inside the validated range");
            let mut work = SolverStats::default();
            response_point(&g, &p.x0, times, &p.multipliers, opts, &mut work).map(|r| (r, work))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut points = Vec::with_capacity(sampled.len());
    for (point, work) in sampled {
        *stats += work;
        points.push(point);
    }
    let mut branch = ResponseBranch {
        id,
        origin: t.origin,
        period_multiple: times,
        points,
        bifurcations: t.branch.bifurcations.clone(),
        end: t.branch.end.clone(),
    };
    refine_peak(base, t, &mut branch, opts, stats)?;
    Ok(branch)
}

/// The metrics of the period-`times` orbit through `x0` of `g`, sampled over its period.
fn response_point(
    g: &Gearbox,
    x0: &State,
    times: usize,
    multipliers: &Multipliers,
    opts: &ResponseOptions,
    stats: &mut SolverStats,
) -> Result<ResponsePoint, ResponseError> {
    let period = times as f64 * g.mesh_period();
    let signal = Signal::Speed(Dof::Load);
    let samples = times * opts.samples_per_period;
    let (steady, contact) =
        sample_orbit(g, x0, period, samples, signal).map_err(ResponseError::Sample)?;
    stats.rhs_evals += steady.rhs_evals;
    Ok(ResponsePoint {
        speed_rpm: g.params().speed_rpm,
        dynamic_factor: steady.dynamic_factor,
        load_speed_rms: steady.signal_rms,
        contact_loss: contact.apart_fraction,
        back_contact: contact.back_fraction,
        stable: multipliers.stable,
        max_modulus: multipliers.max_modulus,
    })
}

/// The speed of the vertex of the parabola through three (speed, value) points, when it is a
/// maximum strictly between the outer two and the speeds run one way.
fn parabola_peak([(s0, f0), (s1, f1), (s2, f2)]: [(f64, f64); 3]) -> Option<f64> {
    if (s1 - s0) * (s2 - s1) <= 0.0 {
        return None;
    }
    let denominator = (s0 - s1) * (s0 - s2) * (s1 - s2);
    let a = (s2 * (f1 - f0) + s1 * (f0 - f2) + s0 * (f2 - f1)) / denominator;
    let b = (s2 * s2 * (f0 - f1) + s1 * s1 * (f2 - f0) + s0 * s0 * (f1 - f2)) / denominator;
    let vertex = -b / (2.0 * a);
    (a < 0.0 && vertex > s0.min(s2) && vertex < s0.max(s2) && vertex != s1).then_some(vertex)
}

/// Adds to the branch the orbit at its peak: where the largest stable dynamic factor is at
/// an inner point between two stable ones, the orbit at the vertex of the parabola through
/// the three (speed, dynamic factor) is shot with the speed held, from the peak point's
/// state. It joins the branch when it is stable, near the branch (within the neighbours'
/// distance in state) and higher: the peak then does not depend on where the continuation's
/// steps fell (long ones on a sharp resonance read it up to 0.1 % low).
fn refine_peak(
    base: &GearboxParams,
    t: &Traced,
    branch: &mut ResponseBranch,
    opts: &ResponseOptions,
    stats: &mut SolverStats,
) -> Result<(), ResponseError> {
    let pts = &branch.points;
    let Some(i) = (0..pts.len())
        .filter(|&i| pts[i].stable)
        .max_by(|&a, &b| worst(&pts[a]).total_cmp(&worst(&pts[b])))
    else {
        return Ok(());
    };
    if i == 0 || i + 1 >= pts.len() || !pts[i - 1].stable || !pts[i + 1].stable {
        return Ok(());
    }
    let around = [i - 1, i, i + 1].map(|k| (pts[k].speed_rpm, worst(&pts[k])));
    let Some(rpm) = parabola_peak(around) else {
        return Ok(());
    };
    let Ok(g) = at_speed(base, rpm) else {
        return Ok(());
    };
    let traced = &t.branch.points;
    let times = t.period_multiple;
    let sys = Repeated {
        inner: ContactSystem::owned(g.clone()),
        times,
    };
    let orbit = match shoot::<_, N_STATE, VARIATIONAL>(&sys, &traced[i].x0, &opts.shooting) {
        Ok(o) => o,
        Err(e) => {
            *stats += e.stats;
            return Ok(());
        }
    };
    *stats += orbit.stats;
    let scale = sys.scale();
    let reach = scaled_rms(&(traced[i + 1].x0 - traced[i - 1].x0), &scale);
    if !orbit.multipliers.stable || scaled_rms(&(orbit.x0 - traced[i].x0), &scale) > reach {
        return Ok(());
    }
    let point = response_point(&g, &orbit.x0, times, &orbit.multipliers, opts, stats)?;
    if worst(&point) <= worst(&branch.points[i]) {
        return Ok(());
    }
    let (s0, s1) = (around[0].0, around[1].0);
    let at = if (rpm - s0) * (s1 - rpm) > 0.0 {
        i
    } else {
        i + 1
    };
    branch.points.insert(at, point);
    for b in &mut branch.bifurcations {
        if b.point >= at {
            b.point += 1;
        }
    }
    Ok(())
}

/// The larger of a point's two dynamic factors.
fn worst(p: &ResponsePoint) -> f64 {
    p.dynamic_factor[0].max(p.dynamic_factor[1])
}

/// The largest dynamic factor of a stable orbit, its speed and its branch (NaN and None
/// when none is stable).
fn peak(branches: &[ResponseBranch]) -> (f64, f64, Option<usize>) {
    branches
        .iter()
        .flat_map(|b| b.points.iter().map(move |p| (b.id, p)))
        .filter(|(_, p)| p.stable)
        .fold((f64::NAN, f64::NAN, None), |best, (id, p)| {
            if best.0.is_nan() || worst(p) > best.0 {
                (worst(p), p.speed_rpm, Some(id))
            } else {
                best
            }
        })
}

/// The dynamic factor of each branch's stable orbits at `rpm`, interpolated between the two
/// stable points around it, with the branch's id.
fn stable_at(branches: &[ResponseBranch], rpm: f64) -> impl Iterator<Item = (usize, f64)> + '_ {
    branches.iter().flat_map(move |b| {
        b.points.windows(2).filter_map(move |w| {
            let (a, c) = (w[0].speed_rpm, w[1].speed_rpm);
            let inside = a.min(c) <= rpm && rpm <= a.max(c);
            (inside && w[0].stable && w[1].stable).then(|| {
                let s = if c != a { (rpm - a) / (c - a) } else { 0.0 };
                (b.id, worst(&w[0]) + s * (worst(&w[1]) - worst(&w[0])))
            })
        })
    })
}

/// The sweep with each bin's branch: the one whose stable orbit's dynamic factor at the bin's
/// speed is nearest the bin's, within [`FOLLOWS`]; none where the motion is on no traced
/// stable orbit (a transient after a jump, or motion that is not periodic).
fn follow(mut sweep: SpeedSweep, branches: &[ResponseBranch]) -> SpeedSweep {
    for p in &mut sweep.points {
        let df = p.dynamic_factor[0].max(p.dynamic_factor[1]);
        p.branch = stable_at(branches, p.speed_rpm)
            .map(|(id, d)| (id, (d - df).abs() / df))
            .filter(|(_, e)| *e <= FOLLOWS)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(id, _)| id);
    }
    sweep
}

/// Width of the speed intervals between paired folds, rpm.
fn coexistence_width(bifurcations: &[Bifurcation]) -> f64 {
    let folds: Vec<f64> = bifurcations
        .iter()
        .filter(|b| b.kind == BifurcationKind::Fold)
        .map(|b| b.parameter)
        .collect();
    folds
        .chunks(2)
        .filter(|c| c.len() == 2)
        .fold(0.0, |sum, c| sum + (c[1] - c[0]).abs())
}

/// Length of branch (rpm) on which the orbit is unstable: each segment between two unstable
/// points, and of a segment whose ends differ the unstable part, up to where the largest
/// multiplier's modulus reaches 1 (linearly between the ends), so that the width does not
/// depend on where the continuation's steps fell.
fn unstable_length(points: &[ResponsePoint]) -> f64 {
    points
        .windows(2)
        .map(|w| {
            let span = (w[1].speed_rpm - w[0].speed_rpm).abs();
            let (a, b) = (w[0].max_modulus, w[1].max_modulus);
            let crossing = ((a - 1.0) / (a - b)).clamp(0.0, 1.0);
            match (w[0].stable, w[1].stable) {
                (false, false) => span,
                (true, true) => 0.0,
                (true, false) => span * (1.0 - crossing),
                (false, true) => span * crossing,
            }
        })
        .sum()
}

/// The run-up and the run-down, side by side (none when the sweep time is 0).
fn sweeps(
    base: &GearboxParams,
    opts: &ResponseOptions,
) -> (Option<SpeedSweep>, Option<SpeedSweep>) {
    if opts.sweep_time_s <= 0.0 {
        return (None, None);
    }
    let (up, down) = rayon::join(
        || sweep(base, opts, SweepDirection::Up),
        || sweep(base, opts, SweepDirection::Down),
    );
    (Some(up), Some(down))
}

/// A run-up or run-down over the range, after a quarter of its time at the start speed.
fn sweep(base: &GearboxParams, opts: &ResponseOptions, direction: SweepDirection) -> SpeedSweep {
    let (lo, hi) = (opts.range.min_rpm, opts.range.max_rpm);
    let (from, to) = match direction {
        SweepDirection::Up => (lo, hi),
        SweepDirection::Down => (hi, lo),
    };
    let g = at_speed(base, from).expect("the range's ends were validated");
    let settle = 0.25 * opts.sweep_time_s;
    speed_sweep(
        &g,
        (from, to),
        opts.sweep_time_s,
        settle,
        opts.points,
        direction,
    )
}

#[cfg(test)]
mod tests {
    use super::parabola_peak;

    #[test]
    fn the_parabola_peak_is_its_vertex_between_the_outer_points() {
        // f = 5 - (s - 2.5)^2 through s = 1, 2, 4: vertex at 2.5.
        let f = |s: f64| 5.0 - (s - 2.5) * (s - 2.5);
        let v = parabola_peak([(1.0, f(1.0)), (2.0, f(2.0)), (4.0, f(4.0))]).unwrap();
        assert!((v - 2.5).abs() < 1e-12, "{v}");
        // A minimum, and speeds that turn back (a fold), have none.
        assert_eq!(
            parabola_peak([(1.0, -f(1.0)), (2.0, -f(2.0)), (4.0, -f(4.0))]),
            None
        );
        assert_eq!(
            parabola_peak([(1.0, f(1.0)), (4.0, f(4.0)), (2.0, f(2.0))]),
            None
        );
    }
}
