//! Parametric stability and the periodic steady state, from the monodromy matrix.
//!
//! With both meshes time-phased and constant torques, the system x' = A(t) x + b is periodic
//! with the period T both stiffnesses share (1 / f_common; 5 stage-1 mesh cycles for the
//! seed). The monodromy matrix Phi = X(T), X' = A(t) X, X(0) = 1, decides stability through
//! its eigenvalues (the Floquet multipliers; Lin and Parker, J. Vib. Acoust. 124, 2002), and
//! the periodic orbit solves (1 - Phi) x0 = x_p(T), x_p the response from rest over one period
//! (shooting). Its harmonics at multiples of 1/T are then exact, with no transient to wait out.

use nalgebra::SVector;
use serde::Serialize;

use crate::model::{Gearbox, State, StateMatrix, N_DOF, N_STATE};
use crate::simulation::{ForceExtremes, Signal, SignalProbe};
use crate::solver::{integrate_observing_steps, Dop853, SampleGrid, StepperOptions, Termination};
use crate::transition::{PeriodMap, TransitionError};

pub use crate::orbit::SCHUR_MAX_ITERATIONS;
/// The rigid-body Jordan pair of the gearbox's free rotation: the two multipliers closest
/// to 1, left out of the stability verdict.
const RIGID_PAIR: usize = 2;
/// Tolerances of the one-period solves: with kv = 0 the largest multiplier matches the modal
/// decay exp(-sigma T) to 1e-8 (tests/suite/floquet.rs); each halving of rtol costs ~15 % more steps.
pub const PERIOD_RTOL: f64 = 1e-7;
pub const PERIOD_ATOL: f64 = 1e-10;
/// A singular value of 1 - Phi below this fraction of the largest belongs to the rigid-body
/// pair (multiplier exactly 1) and is dropped from the shooting solve.
const RIGID_SINGULAR_TOLERANCE: f64 = 1e-9;

/// Why a Floquet analysis cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FloquetError {
    #[error("the system is not periodic: Floquet analysis needs time-phased meshes and constant torques")]
    NotPeriodic,
    #[error("the monodromy matrix's Schur or singular value decomposition did not converge in {0} iterations")]
    NoConvergence(usize),
    #[error("a one-period solve failed: {0}")]
    Solve(Termination),
}

fn opts() -> StepperOptions {
    StepperOptions {
        rtol: PERIOD_RTOL,
        atol: PERIOD_ATOL,
        ..StepperOptions::default()
    }
}

/// Floquet multipliers and the stability verdict.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FloquetAnalysis {
    /// The shared period T, s.
    pub period_s: f64,
    /// All twelve multipliers as (re, im), largest modulus first.
    pub multipliers: Vec<[f64; 2]>,
    /// Largest modulus apart from the rigid-body pair (which is exactly 1).
    pub max_modulus: f64,
    /// max_modulus < 1.
    pub stable: bool,
    /// Growth (positive) or decay rate ln(max_modulus) / T, 1/s.
    pub growth_rate: f64,
    /// RHS evaluations spent (0 when a run's own map was reused).
    pub rhs_evals: u64,
}

/// The one-period map x(T) = Phi x(0) + xi (the monodromy matrix Phi and the forced
/// response xi, eleven one-period integrations at [`PERIOD_RTOL`]). A gearbox with backlash is
/// analysed with its meshes held in contact (the linear model): the multipliers of its own
/// orbits come from [`crate::nonlinear::contact_orbits`].
pub fn monodromy(gearbox: &Gearbox) -> Result<PeriodMap, FloquetError> {
    if !gearbox.is_periodic() {
        return Err(FloquetError::NotPeriodic);
    }
    let linear;
    let gearbox = if gearbox.has_backlash() {
        linear = gearbox.linear_mesh();
        &linear
    } else {
        gearbox
    };
    PeriodMap::compute(gearbox, (PERIOD_RTOL, PERIOD_ATOL)).map_err(|e| match e {
        TransitionError::NotLinearPeriodic => FloquetError::NotPeriodic,
        TransitionError::Integration(t) => FloquetError::Solve(t),
    })
}

/// Floquet multipliers of the gearbox.
pub fn analyse(gearbox: &Gearbox) -> Result<FloquetAnalysis, FloquetError> {
    analyse_with(gearbox, None)
}

/// Floquet multipliers of the gearbox from `map` (a run's own one-period map) when it was
/// integrated at least as tightly as [`PERIOD_RTOL`] and [`PERIOD_ATOL`], else from a map
/// integrated for the purpose.
pub fn analyse_with(
    gearbox: &Gearbox,
    map: Option<&PeriodMap>,
) -> Result<FloquetAnalysis, FloquetError> {
    let tight = |m: &&PeriodMap| m.tolerances.0 <= PERIOD_RTOL && m.tolerances.1 <= PERIOD_ATOL;
    match map.filter(tight) {
        Some(m) => multipliers(&m.monodromy.phi, m.period_s, 0),
        None => {
            let m = monodromy(gearbox)?;
            multipliers(&m.monodromy.phi, m.period_s, m.stats.rhs_evals)
        }
    }
}

/// Floquet multipliers from a monodromy matrix over `period`.
pub fn multipliers(
    phi: &StateMatrix,
    period: f64,
    rhs_evals: u64,
) -> Result<FloquetAnalysis, FloquetError> {
    let m = crate::orbit::floquet_multipliers(phi, RIGID_PAIR)
        .ok_or(FloquetError::NoConvergence(SCHUR_MAX_ITERATIONS))?;
    Ok(FloquetAnalysis {
        period_s: period,
        multipliers: m.values,
        max_modulus: m.max_modulus,
        stable: m.stable,
        growth_rate: m.max_modulus.ln() / period,
        rhs_evals,
    })
}

/// The periodic steady state found by shooting.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PeriodicSteadyState {
    pub period_s: f64,
    /// The signal whose harmonics are given.
    pub signal: Signal,
    /// State on the orbit at t = 0 (deviation coordinates).
    pub initial_state: [f64; N_STATE],
    /// Samples per period used for the harmonics.
    pub samples_per_period: usize,
    /// Amplitude of harmonic n (frequency n / T) of the signal, n = 0..samples/2, signal
    /// units; entry 0 is the mean.
    pub signal_harmonics: Vec<f64>,
    /// RMS of the signal's fluctuation about its mean over the orbit, signal units.
    pub signal_rms: f64,
    /// Peak and least mesh forces over the orbit [mesh 1, 2], N.
    pub mesh_force_max: [f64; 2],
    pub mesh_force_min: [f64; 2],
    /// Dynamic factors: peak / static mesh force.
    pub dynamic_factor: [f64; 2],
    pub rhs_evals: u64,
}

impl PeriodicSteadyState {
    /// Frequency of harmonic n, Hz.
    pub fn harmonic_hz(&self, n: usize) -> f64 {
        n as f64 / self.period_s
    }

    /// Amplitude at `freq_hz`: the harmonic's when `freq_hz` is a multiple of 1/T (to
    /// [`HARMONIC_MATCH`] of a harmonic), else exactly 0, as a periodic orbit holds nothing
    /// else.
    pub fn amplitude_at(&self, freq_hz: f64) -> f64 {
        let x = freq_hz * self.period_s;
        let n = x.round();
        if (x - n).abs() > HARMONIC_MATCH || n < 0.0 {
            return 0.0;
        }
        self.signal_harmonics
            .get(n as usize)
            .copied()
            .unwrap_or(0.0)
    }
}

/// How close (in harmonic numbers) a frequency must be to n / T to be that harmonic.
pub const HARMONIC_MATCH: f64 = 1e-6;

/// The periodic steady state of a constant-torque, time-phased gearbox: the orbit from the
/// monodromy matrix, then one period sampled `samples_per_period` times for exact harmonics
/// of `signal`.
pub fn periodic_steady_state(
    gearbox: &Gearbox,
    samples_per_period: usize,
    signal: Signal,
) -> Result<PeriodicSteadyState, FloquetError> {
    let map = monodromy(gearbox)?;
    let mut pss = orbit(gearbox, &map, samples_per_period, signal)?;
    pss.rhs_evals += map.stats.rhs_evals;
    Ok(pss)
}

/// The periodic orbit from the one-period map (see [`periodic_steady_state`]); `rhs_evals`
/// counts only this step's work.
pub fn orbit(
    gearbox: &Gearbox,
    map: &PeriodMap,
    samples_per_period: usize,
    signal: Signal,
) -> Result<PeriodicSteadyState, FloquetError> {
    // The linear model's orbit, as for the monodromy matrix.
    let linear;
    let gearbox = if gearbox.has_backlash() {
        linear = gearbox.linear_mesh();
        &linear
    } else {
        gearbox
    };
    let (phi, xp, period) = (&map.monodromy.phi, map.monodromy.xi, map.period_s);
    let mut rhs_evals = 0;
    // (1 - Phi) x0 = xp, singular along the rigid-body pair: solve in the least-squares
    // sense with those directions dropped (the orbit's rigid offset is immaterial).
    let m = StateMatrix::identity() - phi;
    let svd = nalgebra::SVD::try_new(m, true, true, f64::EPSILON, SCHUR_MAX_ITERATIONS)
        .ok_or(FloquetError::NoConvergence(SCHUR_MAX_ITERATIONS))?;
    let smax = svd.singular_values.max();
    let u = svd.u.as_ref().expect("u computed");
    let v_t = svd.v_t.as_ref().expect("v_t computed");
    let mut x0 = State::zeros();
    for k in 0..N_STATE {
        let s = svd.singular_values[k];
        if s > RIGID_SINGULAR_TOLERANCE * smax {
            let coef = u.column(k).dot(&xp) / s;
            x0 += v_t.row(k).transpose() * coef;
        }
    }
    // Remove any rigid-body speed from the orbit: it would only shift the mean speed.
    let rigid = gearbox.rigid_body_mode();
    let mass = gearbox.mass_matrix();
    let mu: SVector<f64, N_DOF> = mass * rigid;
    let v = x0.fixed_rows::<N_DOF>(N_DOF).into_owned();
    let v = v - rigid * (mu.dot(&v) / mu.dot(&rigid));
    x0.fixed_rows_mut::<N_DOF>(N_DOF).copy_from(&v);

    // One period from the orbit, sampled evenly.
    let mut s = Dop853::new(gearbox, 0.0, x0, opts());
    let grid = SampleGrid::new(0.0, samples_per_period as f64 / period, samples_per_period);
    let probe = SignalProbe::new(signal, gearbox);
    let mut values = Vec::with_capacity(samples_per_period);
    let mut forces = ForceExtremes::new(gearbox);
    let out = integrate_observing_steps(
        &mut s,
        period,
        &grid,
        10_000_000,
        |_, t, x| {
            values.push(probe.value(gearbox, t, x));
            std::ops::ControlFlow::Continue(())
        },
        &mut forces,
    );
    rhs_evals += out.stats.rhs_evals;
    if !out.termination.is_completed() || values.len() != samples_per_period {
        return Err(FloquetError::Solve(out.termination));
    }
    Ok(PeriodicSteadyState::from_samples(
        gearbox,
        &x0,
        period,
        signal,
        &values,
        [forces.max, forces.min],
        rhs_evals,
    ))
}

impl PeriodicSteadyState {
    /// The steady state from one period's even samples of `signal` and the mesh forces'
    /// extremes over it ([max, min] per mesh, N), starting at `x0`.
    pub(crate) fn from_samples(
        gearbox: &Gearbox,
        x0: &State,
        period: f64,
        signal: Signal,
        values: &[f64],
        [force_max, force_min]: [[f64; 2]; 2],
        rhs_evals: u64,
    ) -> PeriodicSteadyState {
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        let rms =
            (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / values.len() as f64).sqrt();
        let stat = gearbox.static_loads().mesh_force;
        PeriodicSteadyState {
            period_s: period,
            signal,
            initial_state: std::array::from_fn(|i| x0[i]),
            samples_per_period: values.len(),
            signal_harmonics: periodic_harmonics(values),
            signal_rms: rms,
            mesh_force_max: force_max,
            mesh_force_min: force_min,
            dynamic_factor: [force_max[0] / stat[0], force_max[1] / stat[1]],
            rhs_evals,
        }
    }
}

/// Single-sided harmonic amplitudes of one exact period of samples (no window: a whole period
/// has no leakage). Entry 0 is the mean.
fn periodic_harmonics(x: &[f64]) -> Vec<f64> {
    use rustfft::num_complex::Complex as C;
    let n = x.len();
    let mut buf: Vec<C<f64>> = x.iter().map(|v| C::new(*v, 0.0)).collect();
    rustfft::FftPlanner::new()
        .plan_fft_forward(n)
        .process(&mut buf);
    (0..=n / 2)
        .map(|k| {
            let scale = if k == 0 || (n.is_multiple_of(2) && k == n / 2) {
                1.0
            } else {
                2.0
            };
            buf[k].norm() * scale / n as f64
        })
        .collect()
}
