//! Periodic orbits of a gearbox with backlash: Newton shooting ([`crate::orbit::shoot`]) from
//! several starts, so that coexisting orbits are found: the linear model's orbit, the static
//! state, and a start with the teeth in the middle of their gaps. Each orbit is sampled over
//! one period for exact harmonics, the dynamic factors and the contact pattern.

use std::ops::ControlFlow;

use serde::Serialize;

use crate::floquet::{self, FloquetError, PeriodicSteadyState};
use crate::model::{ContactShare, ContactSystem, ContactTally, Dof, Gearbox, State, N_STATE};
use crate::orbit::{flow, shoot, Multipliers, PeriodicSystem, ShootingOptions, ShootingStatus};
use crate::simulation::{ForceExtremes, Signal, SignalProbe};
use crate::solver::{integrate_switched_observing_steps, Dop853, SampleGrid, StepperOptions};

/// Packed size of the state and its sensitivity matrix, 12 (10 + 1): the rigid-body
/// rotation's and spin's columns are known (`ContactSystem::known_sensitivities`), 10 are
/// integrated.
pub const VARIATIONAL: usize = N_STATE * (N_STATE - 1);
/// Two orbits are one when their starts differ by less than this scaled RMS.
const SAME_ORBIT: f64 = 1e-4;

crate::named_enum! {
/// Where a shooting started.
pub enum OrbitStart ("orbit start") {
    /// The linear model's periodic orbit (both flanks held in contact).
    LinearOrbit = "linear_orbit",
    /// The static deflection at rest, the state every time integration starts from,
    /// integrated over a few periods first as such a run would be.
    Static = "static",
    /// The static shape scaled so that mesh 1 sits in the middle of its gap, at rest.
    Separated = "separated",
    /// One of the low-discrepancy starts spread over the state space around the static state,
    /// settled by integration before shooting.
    Scattered = "scattered",
}
}

/// One periodic orbit of the gearbox with backlash.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ContactOrbit {
    /// The first start that converged to it.
    pub start: OrbitStart,
    /// Its period in periods of the field: 1 for the mesh-periodic orbit, n for a period-n
    /// (subharmonic) one.
    pub period_multiple: usize,
    /// Its harmonics, mesh forces and dynamic factors, as for the linear orbit.
    pub steady: PeriodicSteadyState,
    /// Share of the period each mesh spends apart and on its back flank, and its impact class.
    pub contact: ContactShare,
    /// Floquet multipliers of the orbit (the rigid-body pair left out of the verdict).
    pub multipliers: Multipliers,
    /// Newton's scaled residuals, one per iteration.
    pub residuals: Vec<f64>,
    /// Contact changes per period.
    pub events_per_period: u64,
}

/// A start that did not give a new orbit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StartAttempt {
    pub start: OrbitStart,
    pub status: ShootingStatus,
    pub residuals: Vec<f64>,
    /// Why it failed, or the orbit it found again.
    pub note: String,
}

/// Every orbit found, and what the other starts did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PeriodicOrbits {
    pub orbits: Vec<ContactOrbit>,
    pub attempts: Vec<StartAttempt>,
    /// RHS evaluations of all shootings and samplings.
    pub rhs_evals: u64,
}

impl PeriodicOrbits {
    /// More than one orbit at the same operating point.
    pub fn coexisting(&self) -> bool {
        self.orbits.len() > 1
    }

    /// The orbit a run from rest settles on, as far as shooting can tell: the stable one
    /// found from the static start, else the first stable one, else none.
    pub fn preferred(&self) -> Option<&ContactOrbit> {
        let stable = || self.orbits.iter().filter(|o| o.multipliers.stable);
        stable()
            .find(|o| o.start == OrbitStart::Static)
            .or_else(|| stable().next())
    }
}

/// Periods integrated from rest before the static start is shot: what a run from rest does
/// first, and with multipliers near 0.9 per period (the seed) it leaves a few per cent of
/// the transient, well inside Newton's basin.
const WARM_UP_PERIODS: usize = 40;

/// The start states, in order.
pub(super) fn starts(
    gearbox: &Gearbox,
    opts: &ShootingOptions,
) -> Vec<(OrbitStart, Result<State, FloquetError>)> {
    let linear =
        floquet::periodic_steady_state(&gearbox.linear_mesh(), 64, Signal::Speed(Dof::Load))
            .map(|p| State::from_column_slice(&p.initial_state));
    let rest = gearbox.initial_state();
    let sys = ContactSystem::new(gearbox, 0.0, &rest);
    // The warm-up only has to reach Newton's basin: at the monodromy's looser tolerances
    // (the attractor search settles its starts at them too), half the cost of the orbit's.
    let loose = opts.for_monodromy();
    let mut warm = Ok(rest);
    for _ in 0..WARM_UP_PERIODS {
        warm = warm.and_then(|x| {
            flow(&sys, &x, &loose)
                .map(|(x, _)| x)
                .map_err(|e| FloquetError::Solve(e.0))
        });
    }
    let stretch = gearbox.stretch(0, 0.0, &rest.as_slice()[..6]);
    let b = gearbox.meshes()[0].backlash;
    let separated = if stretch != 0.0 {
        rest * (-0.5 * b / stretch)
    } else {
        rest
    };
    // The run from rest's own start first: one motion found from several starts is kept as
    // the first one's, and the row and the speed response start from the static one.
    vec![
        (OrbitStart::Static, warm),
        (OrbitStart::LinearOrbit, linear),
        (OrbitStart::Separated, Ok(separated)),
    ]
}

/// The periodic orbits of `gearbox` (periodic form, with backlash) from the three starts,
/// each sampled `samples_per_period` times for the harmonics of `signal`.
pub fn contact_orbits(
    gearbox: &Gearbox,
    samples_per_period: usize,
    signal: Signal,
    opts: &ShootingOptions,
) -> Result<PeriodicOrbits, FloquetError> {
    if !gearbox.is_periodic() {
        return Err(FloquetError::NotPeriodic);
    }
    let sys = ContactSystem::new(gearbox, 0.0, &gearbox.initial_state());
    let scale = sys.scale();
    let mut found = PeriodicOrbits {
        orbits: Vec::new(),
        attempts: Vec::new(),
        rhs_evals: 0,
    };
    for (start, x0) in starts(gearbox, opts) {
        let x0 = match x0 {
            Ok(x) => x,
            Err(e) => {
                found.attempts.push(StartAttempt {
                    start,
                    status: ShootingStatus::Failed,
                    residuals: Vec::new(),
                    note: e.to_string(),
                });
                continue;
            }
        };
        let orbit = match shoot::<_, N_STATE, VARIATIONAL>(&sys, &x0, opts) {
            Ok(o) => o,
            Err(e) => {
                found.rhs_evals += e.stats.rhs_evals;
                found.attempts.push(StartAttempt {
                    start,
                    status: e.status,
                    residuals: e.residuals.clone(),
                    note: e.to_string(),
                });
                continue;
            }
        };
        found.rhs_evals += orbit.stats.rhs_evals;
        let near = |o: &ContactOrbit| {
            let x = State::from_column_slice(&o.steady.initial_state);
            crate::orbit::scaled_rms(&(x - orbit.x0), &scale) < SAME_ORBIT
        };
        let merged = |found: &mut PeriodicOrbits, i: usize, residuals| {
            let note = format!("the orbit found from the {} start", found.orbits[i].start);
            found.attempts.push(StartAttempt {
                start,
                status: ShootingStatus::Converged,
                residuals,
                note,
            });
        };
        if let Some(i) = found.orbits.iter().position(near) {
            merged(&mut found, i, orbit.residuals);
            continue;
        }
        let (steady, contact) =
            sample_orbit(gearbox, &orbit.x0, orbit.period, samples_per_period, signal)?;
        // Starts apart in state can still be one motion (a rigid rotation of the whole train
        // moves every angle and changes no force): the orbits are compared by what they do.
        if let Some(i) = found
            .orbits
            .iter()
            .position(|o| same_motion(&o.steady, &steady))
        {
            found.rhs_evals += steady.rhs_evals;
            merged(&mut found, i, orbit.residuals);
            continue;
        }
        found.rhs_evals += steady.rhs_evals;
        found.orbits.push(ContactOrbit {
            start,
            period_multiple: 1,
            steady,
            contact,
            multipliers: orbit.multipliers,
            residuals: orbit.residuals,
            events_per_period: orbit.events_per_period,
        });
    }
    Ok(found)
}

/// Whether two sampled orbits are one motion: their mesh-force extremes and the harmonics of
/// their signal agree to [`SAME_ORBIT`] of each quantity's size.
pub(super) fn same_motion(a: &PeriodicSteadyState, b: &PeriodicSteadyState) -> bool {
    let close = |x: &[f64], y: &[f64]| {
        let size = x.iter().chain(y).fold(0.0f64, |m, v| m.max(v.abs()));
        x.len() == y.len()
            && x.iter()
                .zip(y)
                .all(|(p, q)| (p - q).abs() <= SAME_ORBIT * size.max(f64::MIN_POSITIVE))
    };
    (a.period_s - b.period_s).abs() <= SAME_ORBIT * a.period_s
        && close(&a.mesh_force_max, &b.mesh_force_max)
        && close(&a.mesh_force_min, &b.mesh_force_min)
        && close(&a.signal_harmonics, &b.signal_harmonics)
}

/// One period from `x0` sampled evenly `samples` times: harmonics of `signal`, mesh forces,
/// dynamic factors and the contact shares.
pub fn sample_orbit(
    gearbox: &Gearbox,
    x0: &State,
    period: f64,
    samples: usize,
    signal: Signal,
) -> Result<(PeriodicSteadyState, ContactShare), FloquetError> {
    let sys = ContactSystem::new(gearbox, 0.0, x0);
    let opts = StepperOptions {
        rtol: 1e-9,
        atol: 1e-12,
        ..StepperOptions::default()
    };
    let mut st = Dop853::new(&sys, 0.0, *x0, opts);
    let grid = SampleGrid::new(0.0, samples as f64 / period, samples);
    let probe = SignalProbe::new(signal, gearbox);
    let mut values = Vec::with_capacity(samples);
    let mut forces = ForceExtremes::new(gearbox);
    let mut tally = ContactTally::default();
    let out = integrate_switched_observing_steps(
        &sys,
        &mut st,
        period,
        &grid,
        u64::MAX,
        |_, t, x| {
            values.push(probe.value(gearbox, t, x));
            tally.add(gearbox.contact_at(t, x));
            ControlFlow::Continue(())
        },
        &mut forces,
    );
    if !out.termination.is_completed() || values.len() != samples {
        return Err(FloquetError::Solve(out.termination));
    }
    let forces = [forces.max, forces.min];
    let steady = PeriodicSteadyState::from_samples(
        gearbox,
        x0,
        period,
        signal,
        &values,
        forces,
        out.stats.rhs_evals,
    );
    Ok((steady, tally.share()))
}
