//! Every steady state a gearbox with backlash settles in at one speed: the period-1 orbits of
//! the three classic starts ([`contact_orbits`]), then a stated set of starts (those three
//! and a low-discrepancy set spread over the state space around the static state), each
//! integrated until its Poincaré points x(kT) settle. A start whose points repeat every n
//! periods (n = 1..`max_period`) is shot as a period-n orbit; one whose points repeat with
//! no n is motion that is not periodic (quasi-periodic or chaotic), its dynamic factor read
//! from the integration. Distinct attractors are counted by what they do (period, force
//! extremes, harmonics), which no shift by whole periods changes.

use std::ops::ControlFlow;

use serde::Serialize;

use super::orbits::{
    contact_orbits, same_motion, sample_orbit, starts as classic_starts, ContactOrbit, OrbitStart,
    PeriodicOrbits, StartAttempt, VARIATIONAL,
};
use crate::floquet::FloquetError;
use crate::model::{ContactSystem, Gearbox, State, N_DOF, N_STATE};
use crate::orbit::{
    flow, scaled_rms, settle, shoot_period, PeriodicSystem, Settled, ShootingOptions,
    ShootingStatus,
};
use crate::simulation::{ForceExtremes, Signal};
use crate::solver::{integrate_switched_observing_steps, Rk45, SampleGrid, StepperOptions};
use crate::util::sampling::sobol;

/// Seed of the scattered starts' Sobol sequence (fixed: the search is reproducible).
const SCATTER_SEED: u64 = 0x5EA6_C4A7;
/// Periods a motion that repeats with no period up to `max_period` is integrated for its
/// dynamic factor.
const NON_PERIODIC_PERIODS: usize = 100;
/// Two non-periodic motions are one when their dynamic factors agree to this share.
const SAME_NON_PERIODIC: f64 = 0.02;

/// Longest period searched by default, in periods of the field.
pub const DEFAULT_MAX_PERIOD: usize = 4;

/// What to search.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AttractorOptions {
    /// Longest period searched, in periods of the field (default 4).
    pub max_period: usize,
    /// Low-discrepancy starts besides the three classic ones (default 16).
    pub scattered_starts: usize,
    /// Half-width of the scattered starts' box around the static state, in units of the
    /// system's scale (the static deflection for angles, that times the mesh frequency for
    /// speeds) or of the backlash over the static mesh deflection, whichever is larger, so
    /// the teeth start anywhere from pressed to across their gap (default 2).
    pub scatter_width: f64,
    /// Periods each start is integrated before its motion is classified (default 150; the
    /// seed's slowest transient decays by about 0.9 per period).
    pub settle_periods: usize,
    /// Samples per period of the field of each orbit's harmonics (its forces come from the
    /// dense output).
    pub samples_per_period: usize,
    pub shooting: ShootingOptions,
}

/// The classic starts every search begins from: the linear orbit, the static state and the
/// separated one ([`OrbitStart`]).
pub const CLASSIC_STARTS: usize = 3;

impl AttractorOptions {
    /// Starts in all: the classic ones and the scattered ones.
    pub fn start_count(&self) -> usize {
        CLASSIC_STARTS + self.scattered_starts
    }
}

impl Default for AttractorOptions {
    fn default() -> Self {
        AttractorOptions {
            max_period: DEFAULT_MAX_PERIOD,
            scattered_starts: 16,
            scatter_width: 2.0,
            settle_periods: 150,
            samples_per_period: 256,
            shooting: ShootingOptions::default(),
        }
    }
}

/// Settled motion that repeats with no period up to the longest searched.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NonPeriodicMotion {
    pub start: OrbitStart,
    /// Which start of its kind (the scattered ones are numbered from 0).
    pub start_number: usize,
    /// Largest tooth force over the static one, over [`NON_PERIODIC_PERIODS`] periods after
    /// settling [mesh 1, 2].
    pub dynamic_factor: [f64; 2],
    /// The smallest Poincaré repeat distance found (scaled RMS), for n = 1..max_period.
    pub repeat_distance: f64,
}

/// Every attractor found at one speed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Attractors {
    /// The periodic orbits, stable and unstable, period 1 first.
    pub periodic: PeriodicOrbits,
    /// Motions that settle in no periodic orbit up to the longest period searched.
    pub not_periodic: Vec<NonPeriodicMotion>,
    pub options: AttractorOptions,
}

impl Attractors {
    /// Stable attractors: stable orbits and non-periodic motions.
    pub fn count(&self) -> usize {
        self.stable_orbits().count() + self.not_periodic.len()
    }

    pub fn stable_orbits(&self) -> impl Iterator<Item = &ContactOrbit> {
        self.periodic.orbits.iter().filter(|o| o.multipliers.stable)
    }

    /// The worst dynamic factor over every stable attractor, either mesh (NaN for none).
    pub fn worst_dynamic_factor(&self) -> f64 {
        let orbits = self.stable_orbits().map(|o| o.steady.dynamic_factor);
        let motions = self.not_periodic.iter().map(|m| m.dynamic_factor);
        orbits
            .chain(motions)
            .flat_map(|df| df.into_iter())
            .fold(f64::NAN, f64::max)
    }
}

/// Searches every attractor of `gearbox` (periodic form, with backlash).
pub fn attractors(
    gearbox: &Gearbox,
    signal: Signal,
    opts: &AttractorOptions,
) -> Result<Attractors, FloquetError> {
    let mut periodic = contact_orbits(gearbox, opts.samples_per_period, signal, &opts.shooting)?;
    let sys = ContactSystem::new(gearbox, 0.0, &gearbox.initial_state());
    let mut not_periodic = Vec::new();
    let mut starts: Vec<(OrbitStart, usize, State)> = classic_starts(gearbox, &opts.shooting)
        .into_iter()
        .filter_map(|(start, x)| x.ok().map(|x| (start, 0, x)))
        .collect();
    starts.extend((0..opts.scattered_starts).map(|k| {
        (
            OrbitStart::Scattered,
            k,
            scattered(gearbox, &sys, k, opts.scatter_width),
        )
    }));
    let loose = opts.shooting.for_monodromy();
    // Poincaré points of the stable orbits found so far, each with its orbit's index: a start
    // that reaches one has joined that orbit.
    let mut known: Vec<(State, usize)> = Vec::new();
    for (start, number, x0) in starts {
        refresh_known(&sys, &periodic, &mut known, &loose);
        let points: Vec<State> = known.iter().map(|(p, _)| *p).collect();
        let settled = settle(
            &sys,
            &x0,
            opts.settle_periods,
            opts.max_period,
            &loose,
            &points,
        );
        if let Ok(s) = &settled {
            periodic.rhs_evals += s.stats.rhs_evals;
        }
        match settled {
            Err(why) => periodic.attempts.push(attempt(
                start,
                number,
                ShootingStatus::Failed,
                why.to_string(),
            )),
            Ok(Settled {
                joined: Some(k), ..
            }) => {
                let o = &periodic.orbits[known[k].1];
                let note = format!(
                    "joined the period-{} orbit found from the {} start",
                    o.period_multiple, o.start
                );
                periodic
                    .attempts
                    .push(attempt(start, number, ShootingStatus::Converged, note));
            }
            Ok(Settled {
                x, period: Some(n), ..
            }) => add_periodic(
                gearbox,
                &sys,
                signal,
                opts,
                &mut periodic,
                start,
                number,
                x,
                n,
            )?,
            Ok(Settled { x, .. }) => {
                let motion = non_periodic(
                    gearbox,
                    &sys,
                    &x,
                    start,
                    number,
                    opts,
                    &mut periodic.rhs_evals,
                )?;
                let known = not_periodic.iter().any(|m: &NonPeriodicMotion| {
                    (0..2).all(|i| {
                        (m.dynamic_factor[i] - motion.dynamic_factor[i]).abs()
                            <= SAME_NON_PERIODIC * m.dynamic_factor[i]
                    })
                });
                if !known {
                    not_periodic.push(motion);
                }
            }
        }
    }
    periodic.orbits.sort_by_key(|o| o.period_multiple);
    Ok(Attractors {
        periodic,
        not_periodic,
        options: *opts,
    })
}

/// Adds the Poincaré points of every stable orbit not yet in `known` (x0 and its first n - 1
/// images for a period-n orbit).
fn refresh_known(
    sys: &ContactSystem,
    found: &PeriodicOrbits,
    known: &mut Vec<(State, usize)>,
    opts: &ShootingOptions,
) {
    let done = known.last().map_or(0, |(_, i)| i + 1);
    for (i, o) in found.orbits.iter().enumerate().skip(done) {
        if !o.multipliers.stable {
            continue;
        }
        let mut x = State::from_column_slice(&o.steady.initial_state);
        known.push((x, i));
        for _ in 1..o.period_multiple {
            let Ok((next, _)) = flow(sys, &x, opts) else {
                break;
            };
            x = next;
            known.push((x, i));
        }
    }
}

fn attempt(start: OrbitStart, number: usize, status: ShootingStatus, note: String) -> StartAttempt {
    StartAttempt {
        start,
        status,
        residuals: Vec::new(),
        note: if start == OrbitStart::Scattered {
            format!("scattered start {number}: {note}")
        } else {
            note
        },
    }
}

/// Scattered start `k`: the static state plus a Sobol point of the box of half-width
/// [`SCATTER_WIDTH`] scales, with no rigid-body momentum (which would turn the whole train
/// and never repeat).
fn scattered(gearbox: &Gearbox, sys: &ContactSystem, k: usize, width: f64) -> State {
    let scale = sys.scale();
    let rest = gearbox.initial_state();
    let gap = gearbox
        .meshes()
        .iter()
        .enumerate()
        .map(|(i, m)| {
            m.backlash
                / gearbox
                    .stretch(i, 0.0, &rest.as_slice()[..N_DOF])
                    .abs()
                    .max(f64::MIN_POSITIVE)
        })
        .fold(1.0f64, f64::max);
    let mut x = State::from_fn(|i, _| {
        let u = sobol(k as u64 + 1, i, SCATTER_SEED);
        rest[i] + (2.0 * u - 1.0) * width * gap * scale[i]
    });
    let rigid = gearbox.rigid_body_mode();
    let mu = gearbox.mass_matrix() * rigid;
    let v = x.fixed_rows::<N_DOF>(N_DOF).into_owned();
    let v = v - rigid * (mu.dot(&v) / mu.dot(&rigid));
    x.fixed_rows_mut::<N_DOF>(N_DOF).copy_from(&v);
    x
}

/// Shoots a period-`n` orbit from the settled state `x` and keeps it when it is new.
#[allow(clippy::too_many_arguments)]
fn add_periodic(
    gearbox: &Gearbox,
    sys: &ContactSystem,
    signal: Signal,
    opts: &AttractorOptions,
    found: &mut PeriodicOrbits,
    start: OrbitStart,
    number: usize,
    x: State,
    n: usize,
) -> Result<(), FloquetError> {
    let (orbit, n) = match shoot_period::<_, N_STATE, VARIATIONAL>(sys, &x, n, &opts.shooting) {
        Ok(found) => found,
        Err(e) => {
            found.rhs_evals += e.stats.rhs_evals;
            found
                .attempts
                .push(attempt(start, number, e.status, e.to_string()));
            return Ok(());
        }
    };
    found.rhs_evals += orbit.stats.rhs_evals;
    let samples = opts.samples_per_period * n;
    let (steady, contact) = sample_orbit(gearbox, &orbit.x0, orbit.period, samples, signal)?;
    found.rhs_evals += steady.rhs_evals;
    if let Some(i) = found
        .orbits
        .iter()
        .position(|o| same_motion(&o.steady, &steady))
    {
        let note = format!(
            "settled in the period-{} orbit found from the {} start",
            found.orbits[i].period_multiple, found.orbits[i].start
        );
        found
            .attempts
            .push(attempt(start, number, ShootingStatus::Converged, note));
        return Ok(());
    }
    found.orbits.push(ContactOrbit {
        start,
        period_multiple: n,
        steady,
        contact,
        multipliers: orbit.multipliers,
        residuals: orbit.residuals,
        events_per_period: orbit.events_per_period,
    });
    Ok(())
}

/// A motion that repeats with no period searched: its dynamic factor over
/// [`NON_PERIODIC_PERIODS`] periods from `x`, from the dense output.
fn non_periodic(
    gearbox: &Gearbox,
    sys: &ContactSystem,
    x: &State,
    start: OrbitStart,
    number: usize,
    opts: &AttractorOptions,
    rhs_evals: &mut u64,
) -> Result<NonPeriodicMotion, FloquetError> {
    let scale = sys.scale();
    let loose = opts.shooting.for_monodromy();
    let repeat_distance = {
        let mut points = vec![*x];
        let mut y = *x;
        for _ in 0..opts.max_period {
            y = flow(sys, &y, &loose)
                .map_err(|e| FloquetError::Solve(e.0))?
                .0;
            points.push(y);
        }
        (1..=opts.max_period)
            .map(|n| scaled_rms(&(points[n] - points[0]), &scale))
            .fold(f64::INFINITY, f64::min)
    };
    sys.enter(0.0, x);
    let stepper = StepperOptions {
        rtol: loose.rtol,
        atol: loose.atol,
        ..StepperOptions::default()
    };
    let mut st = Rk45::new(sys, 0.0, *x, stepper);
    let mut forces = ForceExtremes::new(gearbox);
    let t_end = NON_PERIODIC_PERIODS as f64 * sys.period();
    let none = SampleGrid::new(0.0, 1.0, 0);
    let out = integrate_switched_observing_steps(
        sys,
        &mut st,
        t_end,
        &none,
        u64::MAX,
        |_, _, _| ControlFlow::Continue(()),
        &mut forces,
    );
    *rhs_evals += out.stats.rhs_evals;
    if !out.termination.is_completed() {
        return Err(FloquetError::Solve(out.termination));
    }
    let stat = gearbox.static_loads().mesh_force;
    Ok(NonPeriodicMotion {
        start,
        start_number: number,
        dynamic_factor: [forces.max[0] / stat[0], forces.max[1] / stat[1]],
        repeat_distance,
    })
}
