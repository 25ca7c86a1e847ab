//! Pseudo-arclength continuation of a periodic orbit in a parameter p (Keller, 1977; Seydel,
//! "Practical bifurcation and stability analysis", 2010, section 4.5): the unknowns are
//! z = (x0, p), scaled to comparable sizes; each step predicts along the branch's tangent and
//! corrects ([`super::corrector`]) on [x(T; x0, p) - x0; gauges; tangent . (z - z_pred)] = 0, so that
//! folds are passed and the unstable branch between them is traced. Stability comes from the
//! multipliers at every point; a fold shows as the tangent's p-component changing sign, a
//! period doubling as a real multiplier leaving the unit circle through -1, a torus
//! (Neimark-Sacker) bifurcation as a complex pair leaving it.

use nalgebra::{DVector, SVector};
use serde::Serialize;

use super::corrector::{at_bound, correct, tangent, Problem};
use super::multipliers::{crossing_share, Crossing, Multipliers};
use super::shooting::{Orbit, ShootingOptions};
use super::PeriodicSystem;
use crate::solver::SolverStats;

/// A branch is closed when, after going at least this many steps away from its start, it
/// comes back within one step of it.
const CLOSED_LOOP_AWAY: f64 = 4.0;
/// Step growth after a corrector that converged in at most `EASY_ITERATIONS` on the Jacobian
/// it started with.
const STEP_GROWTH: f64 = 1.5;
const EASY_ITERATIONS: usize = 4;
/// Consecutive tangents must agree to this cosine (about 25 degrees), else the step is
/// retried at half the length: a guard against jumping between nearby branches.
const MIN_TANGENT_COSINE: f64 = 0.9;
/// The smallest share of the tangent taken as the parameter's when capping a step (see
/// [`ContinuationOptions::max_step`]). At 0.5 the seed's resonance at 888 rpm took 1,000
/// of 2,029 points over 700-950 rpm; at 0.03 the branch takes 412 in all, the peak dynamic
/// factor within 2e-5, and smaller values gain little.
pub const MIN_PARAMETER_SHARE: f64 = 0.03;

/// Settings of a continuation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ContinuationOptions {
    /// The parameter interval [min, max] to cover, in the parameter's unit.
    pub range: (f64, f64),
    /// First step along the branch, in scaled arclength (the range counts 1) (default 0.01).
    pub initial_step: f64,
    /// Smallest step before the continuation gives up (default 1e-5).
    pub min_step: f64,
    /// Largest step in the parameter, as a share of the range (default 0.02). Where the
    /// branch runs steeply in x0 (a resonance peak) the arclength step may be up to
    /// 1 / [`MIN_PARAMETER_SHARE`] times longer, so that a sharp peak costs tens of points,
    /// not a thousand (the corrector's effort and the tangent's turn still shorten it).
    pub max_step: f64,
    /// Points allowed (default 500).
    pub max_points: usize,
    /// Newton iterations per corrector (default 8).
    pub corrector_iterations: usize,
    /// +1 to start towards larger p, -1 towards smaller.
    pub direction: f64,
    /// Integration and convergence tolerances (those of shooting).
    pub shooting: ShootingOptions,
}

impl Default for ContinuationOptions {
    fn default() -> Self {
        ContinuationOptions {
            range: (0.0, 1.0),
            initial_step: 0.01,
            min_step: 1e-5,
            max_step: 0.02,
            max_points: 500,
            corrector_iterations: 8,
            direction: 1.0,
            shooting: ShootingOptions::default(),
        }
    }
}

/// One orbit on the branch.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BranchPoint<const N: usize> {
    /// The parameter, in its unit.
    pub parameter: f64,
    #[serde(skip)]
    pub x0: SVector<f64, N>,
    pub multipliers: Multipliers,
    /// Newton iterations the corrector took.
    pub corrector_iterations: usize,
}

crate::named_enum! {
/// What changes at a bifurcation of the branch.
pub enum BifurcationKind ("bifurcation") {
    /// The branch turns back in the parameter (saddle-node): the response jumps here.
    Fold = "fold",
    /// A real multiplier passes -1: a subharmonic orbit of twice the period is born.
    PeriodDoubling = "period_doubling",
    /// A complex pair leaves the unit circle: a quasi-periodic (torus) motion is born.
    Torus = "torus",
}
}

/// A bifurcation located between two branch points.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Bifurcation {
    pub kind: BifurcationKind,
    /// Estimated parameter, in its unit (a fold's interpolated from the tangents).
    pub parameter: f64,
    /// The branch point after it.
    pub point: usize,
}

/// Why the continuation ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum BranchEnd {
    /// The branch left the parameter range.
    Completed,
    /// The corrector failed down to the smallest step at this parameter.
    StepTooSmall { parameter: f64 },
    /// The point limit was reached.
    MaxPoints,
    /// The branch came back to its start: a closed curve (an isola) inside the range.
    Closed,
    /// The orbit's period shortened here: the branch (of a period-doubled or subharmonic
    /// orbit) rejoined a branch of shorter period.
    Collapsed { parameter: f64 },
}

impl BranchEnd {
    /// 0 for leaving the range, 1 for a collapse (both natural ends), 2 for a failure.
    fn severity(&self) -> u8 {
        match self {
            BranchEnd::Completed | BranchEnd::Closed => 0,
            BranchEnd::Collapsed { .. } => 1,
            BranchEnd::StepTooSmall { .. } | BranchEnd::MaxPoints => 2,
        }
    }
}

impl std::fmt::Display for BranchEnd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BranchEnd::Completed => write!(f, "the branch left the range"),
            BranchEnd::StepTooSmall { parameter } => write!(
                f,
                "the corrector failed down to the smallest step at {parameter:.2}"
            ),
            BranchEnd::MaxPoints => write!(f, "the point limit was reached"),
            BranchEnd::Closed => write!(f, "the branch closed on itself (an isola)"),
            BranchEnd::Collapsed { parameter } => write!(
                f,
                "the orbit's period shortened at {parameter:.2} (the branch rejoined one of a shorter period)"
            ),
        }
    }
}

/// A traced branch of periodic orbits.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Branch<const N: usize> {
    pub points: Vec<BranchPoint<N>>,
    pub bifurcations: Vec<Bifurcation>,
    pub end: BranchEnd,
    pub stats: SolverStats,
}

/// Traces the branch through `start` (an orbit of `family(p0)`) across `opts.range`.
/// `family` builds the system at a parameter value, or says why it cannot (a corrector that
/// wanders out of the family's domain then fails and the step is halved). M = N (N + 1).
pub fn continue_orbit<F, S, const N: usize, const M: usize>(
    family: &F,
    start: &Orbit<N>,
    p0: f64,
    opts: &ContinuationOptions,
) -> Branch<N>
where
    F: Fn(f64) -> Result<S, String> + Sync,
    S: PeriodicSystem<N>,
{
    continue_orbit_until::<F, S, N, M>(family, start, p0, opts, &|_, _| false)
}

/// [`continue_orbit`], ending with [`BranchEnd::Collapsed`] before the first point (x0, p)
/// at which `collapsed` holds (the orbit became one of a shorter period).
pub(crate) fn continue_orbit_until<F, S, const N: usize, const M: usize>(
    family: &F,
    start: &Orbit<N>,
    p0: f64,
    opts: &ContinuationOptions,
    collapsed: &dyn Fn(&SVector<f64, N>, f64) -> bool,
) -> Branch<N>
where
    F: Fn(f64) -> Result<S, String> + Sync,
    S: PeriodicSystem<N>,
{
    let (lo, hi) = opts.range;
    let scale = match family(p0) {
        Ok(sys) => sys.scale(),
        Err(_) => {
            return Branch {
                points: Vec::new(),
                bifurcations: Vec::new(),
                end: BranchEnd::StepTooSmall { parameter: p0 },
                stats: start.stats,
            }
        }
    };
    let mut problem = Problem {
        family,
        residual_scale: scale,
        scale,
        p_scale: (hi - lo).abs().max(f64::MIN_POSITIVE),
        opts: opts.shooting,
        stats: start.stats,
    };
    let mut z = problem.z_of(&start.x0, p0);
    let mut points = vec![BranchPoint {
        parameter: p0,
        x0: start.x0,
        multipliers: start.multipliers.clone(),
        corrector_iterations: 0,
    }];
    let mut bifurcations = Vec::new();
    let mut seed_direction = DVector::<f64>::zeros(N + 1);
    seed_direction[N] = opts.direction.signum();
    let first = problem.linearise_at::<M>(&z).and_then(|l| {
        let t = tangent(&l.jacobian, &seed_direction);
        let (tx, tp) = (t.rows(0, N).norm(), t[N].abs());
        if !(tx > tp && tp > 0.0) {
            return Ok((t, l.jacobian));
        }
        // Rescale x0 so that the tangent's parts balance, and linearise again there.
        let widen = tx / tp;
        problem.scale *= widen;
        z = problem.z_of(&start.x0, p0);
        let mut t = t;
        for i in 0..N {
            t[i] /= widen;
        }
        Ok((t.normalize(), problem.linearise_at::<M>(&z)?.jacobian))
    });
    let Ok((mut tau, mut held)) = first else {
        return Branch {
            points,
            bifurcations,
            end: BranchEnd::StepTooSmall { parameter: p0 },
            stats: problem.stats,
        };
    };
    let mut ds = opts.initial_step;
    let z_start = z.clone();
    let mut farthest = 0.0f64;
    let end = loop {
        if points.len() >= opts.max_points {
            break BranchEnd::MaxPoints;
        }
        let predicted = &z + &tau * ds;
        match correct::<F, S, N, M>(
            &mut problem,
            &predicted,
            &tau,
            &held,
            opts.corrector_iterations,
        ) {
            Some(c) => {
                let tau_new = tangent(&c.lin.jacobian, &tau);
                if tau_new.dot(&tau) < MIN_TANGENT_COSINE && ds > opts.min_step {
                    // The branch turned sharply within the step: the corrector may have
                    // landed on another branch. Retry shorter.
                    ds *= 0.5;
                    continue;
                }
                let (x0, p) = problem.split(&c.z);
                if p < lo.min(hi) || p > hi.max(lo) {
                    // The last point on the range's end itself, so that the branch (and a
                    // peak at the end of the range) does not depend on where the steps fell.
                    let bound = if p > hi.max(lo) {
                        hi.max(lo)
                    } else {
                        lo.min(hi)
                    };
                    let previous = points.last().expect("the start");
                    if let Some(end) = at_bound::<F, S, N, M>(
                        &mut problem,
                        (&z, previous.parameter),
                        &c.z,
                        bound,
                        &held,
                        opts.corrector_iterations,
                    ) {
                        let (x0, p) = problem.split(&end.z);
                        if let Some(multipliers) = end.lin.multipliers {
                            let tau_end = tangent(&end.lin.jacobian, &tau);
                            let point = BranchPoint {
                                parameter: p,
                                x0,
                                multipliers,
                                corrector_iterations: end.iterations,
                            };
                            record(&mut points, &mut bifurcations, point, (&tau, &tau_end));
                        }
                    }
                    break BranchEnd::Completed;
                }
                if collapsed(&x0, p) {
                    break BranchEnd::Collapsed { parameter: p };
                }
                let Some(multipliers) = c.lin.multipliers else {
                    break BranchEnd::StepTooSmall { parameter: p };
                };
                let point = BranchPoint {
                    parameter: p,
                    x0,
                    multipliers,
                    corrector_iterations: c.iterations,
                };
                record(&mut points, &mut bifurcations, point, (&tau, &tau_new));
                let from_start = (&c.z - &z_start).norm();
                farthest = farthest.max(from_start);
                z = c.z;
                if farthest > CLOSED_LOOP_AWAY * ds && from_start < ds {
                    // Back where it began: an isola, traced once round.
                    break BranchEnd::Closed;
                }
                tau = tau_new;
                held = c.lin.jacobian;
                if c.iterations <= EASY_ITERATIONS && c.relinearised == 0 {
                    let share = tau[N].abs().max(MIN_PARAMETER_SHARE);
                    ds = (ds * STEP_GROWTH).min(opts.max_step / share);
                }
            }
            None => {
                ds *= 0.5;
                if ds < opts.min_step {
                    break BranchEnd::StepTooSmall {
                        parameter: problem.split(&z).1,
                    };
                }
            }
        }
    };
    Branch {
        points,
        bifurcations,
        end,
        stats: problem.stats,
    }
}

/// Traces the branch through `start` (an orbit of `family(p0)` inside the range) both ways:
/// towards smaller p, reversed, then towards larger p, so that the points run in one
/// direction of arclength. Its end is the more serious of the two halves' (a failure before a
/// collapse before leaving the range). Each half ends where `collapsed` holds (see
/// [`continue_orbit_until`]).
pub(crate) fn continue_both_ways<F, S, const N: usize, const M: usize>(
    family: &F,
    start: &Orbit<N>,
    p0: f64,
    opts: &ContinuationOptions,
    collapsed: &(dyn Fn(&SVector<f64, N>, f64) -> bool + Sync),
) -> Branch<N>
where
    F: Fn(f64) -> Result<S, String> + Sync,
    S: PeriodicSystem<N>,
{
    let half = |direction: f64, start: &Orbit<N>| {
        let o = ContinuationOptions { direction, ..*opts };
        continue_orbit_until::<F, S, N, M>(family, start, p0, &o, collapsed)
    };
    // The start's own cost is counted once.
    let unpriced = Orbit {
        stats: SolverStats::default(),
        ..start.clone()
    };
    // The halves are independent: both at once on the rayon pool.
    let (down, up) = rayon::join(|| half(-1.0, start), || half(1.0, &unpriced));
    if down.end == BranchEnd::Closed {
        // The other way round is the same loop.
        return down;
    }
    let n_down = down.points.len();
    let mut bifurcations: Vec<Bifurcation> = down
        .bifurcations
        .into_iter()
        .map(|b| Bifurcation {
            point: n_down - b.point,
            ..b
        })
        .chain(up.bifurcations.into_iter().map(|b| Bifurcation {
            point: n_down - 1 + b.point,
            ..b
        }))
        .collect();
    bifurcations.sort_by_key(|b| b.point);
    let mut points = down.points;
    points.reverse();
    points.extend(up.points.into_iter().skip(1));
    Branch {
        points,
        bifurcations,
        end: if down.end.severity() >= up.end.severity() {
            down.end
        } else {
            up.end
        },
        stats: {
            let mut stats = down.stats;
            stats += up.stats;
            stats
        },
    }
}

/// Appends `point` to the branch with the bifurcations between the last point and it
/// (`tangents`: the branch's tangent there and at `point`).
fn record<const N: usize>(
    points: &mut Vec<BranchPoint<N>>,
    bifurcations: &mut Vec<Bifurcation>,
    point: BranchPoint<N>,
    (before, after): (&DVector<f64>, &DVector<f64>),
) {
    let previous = points.last().expect("the start");
    let (p, index) = (point.parameter, points.len());
    detect(
        previous,
        &point.multipliers,
        p,
        before,
        after,
        index,
        bifurcations,
    );
    points.push(point);
}

/// Records the bifurcations between the last point and the new one.
fn detect<const N: usize>(
    previous: &BranchPoint<N>,
    multipliers: &Multipliers,
    p: f64,
    tau_old: &DVector<f64>,
    tau_new: &DVector<f64>,
    point: usize,
    out: &mut Vec<Bifurcation>,
) {
    let (a, b) = (tau_old[N], tau_new[N]);
    if a * b < 0.0 {
        // Where the tangent's p-component vanishes, linearly between the two points.
        let w = a / (a - b);
        let parameter = previous.parameter + w * (p - previous.parameter);
        out.push(Bifurcation {
            kind: BifurcationKind::Fold,
            parameter,
            point,
        });
    }
    let (_, neg_before, complex_before) = previous.multipliers.outside();
    let (_, neg_after, complex_after) = multipliers.outside();
    // Where the crossing multiplier's modulus reaches 1, linearly between the points.
    let at = |kind| {
        let w = crossing_share(&previous.multipliers, multipliers, kind);
        previous.parameter + w * (p - previous.parameter)
    };
    if neg_before != neg_after {
        out.push(Bifurcation {
            kind: BifurcationKind::PeriodDoubling,
            parameter: at(Crossing::MinusOne),
            point,
        });
    }
    if complex_before != complex_after {
        out.push(Bifurcation {
            kind: BifurcationKind::Torus,
            parameter: at(Crossing::Complex),
            point,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::BranchEnd;

    #[test]
    fn a_branch_end_reads_as_words() {
        let end = BranchEnd::StepTooSmall { parameter: 820.0 }.to_string();
        assert_eq!(
            end,
            "the corrector failed down to the smallest step at 820.00"
        );
        assert_eq!(
            BranchEnd::MaxPoints.to_string(),
            "the point limit was reached"
        );
    }
}
