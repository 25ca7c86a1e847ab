//! Exact propagation of the linear time-periodic model.
//!
//! With time-phased meshes and constant torques the model is x' = A(t) x + b with
//! A(t + T) = A(t), T the period both mesh stiffnesses share (15/1312 s for the seed). Its
//! solution over one period is affine, x(tau) = Phi(tau) x(0) + xi(tau) for tau in [0, T]
//! (Phi(0) = 1, xi(0) = 0), and, because A is periodic, the same map carries every period:
//! x(pT + tau) = Phi(tau) v_p + xi(tau) with v_{p+1} = Phi(T) v_p + xi(T) (Floquet's theorem;
//! Yakubovich and Starzhinskii, "Linear differential equations with periodic coefficients",
//! 1975, ch. II). Integrating the columns of [Phi, xi] over one period, at a tight tolerance,
//! replaces integrating the run: 100 s of the seed are 8,747 matrix-vector products.
//!
//! The accuracy is that of the one integration (its tolerances) plus the
//! rounding of the products; tests/transition.rs checks it against RK45 runs.

use std::ops::ControlFlow;

use crate::model::{Gearbox, State, StateMatrix, N_DOF, N_STATE};
use crate::solver::{integrate, Dop853, OdeSystem, SampleGrid, SolverStats, Stepper};
use crate::solver::{StepperOptions, Termination};

/// A run by exact propagation integrates its one-period map this much tighter than its own
/// rtol and atol: the error of Phi(T) is carried into every later period, amplified up to
/// 1 / (1 - |mu|) (~14 for the seed's slowest mode). At 1e-2 the seed's spectrum lines and
/// dynamic factors agree with an RK45 run at rtol 1e-10 as well as a full RK45 run at the
/// run's rtol does (tests/transition.rs): the window's own integration sets the error.
pub const RUN_TOLERANCE_FACTOR: f64 = 1e-2;
/// Step limit of each column's integration.
const MAX_STEPS: u64 = 1_000_000;

/// The affine transition x(tau) = phi x(0) + xi over part of a period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transition {
    pub phi: StateMatrix,
    pub xi: State,
}

impl Transition {
    /// The state reached from `x`.
    #[inline]
    pub fn apply(&self, x: &State) -> State {
        self.phi * x + self.xi
    }
}

/// Why the one-period map could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TransitionError {
    #[error("exact propagation needs a linear time-periodic gearbox (time-phased meshes, constant torques, no gear errors, no backlash)")]
    NotLinearPeriodic,
    #[error("the one-period integration of the transition matrix failed: {0:?}")]
    Integration(Termination),
}

/// The one-period map of a linear time-periodic gearbox, and what it cost.
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodMap {
    /// The shared mesh period T, s.
    pub period_s: f64,
    /// x(T) = monodromy.apply(x(0)).
    pub monodromy: Transition,
    /// The transition to the phase asked for ([`PeriodMap::compute`]).
    pub to_phase: Transition,
    /// Work of the column integrations, summed.
    pub stats: SolverStats,
}

/// y' = A(t) y (the model less its constant forcing b), or the model itself when forced.
struct ColumnSystem<'a> {
    gearbox: &'a Gearbox,
    /// Subtracted from the model's derivative: b for the homogeneous columns, 0 when forced.
    offset: State,
}

impl OdeSystem<N_STATE> for ColumnSystem<'_> {
    #[inline]
    fn rhs(&self, t: f64, y: &State) -> State {
        // The model is affine, A(t) y + b: its derivative less b is the homogeneous part.
        self.gearbox.derivative(t, y) - self.offset
    }

    fn jacobian(&self, t: f64, _y: &State) -> StateMatrix {
        self.gearbox.state_matrix(t)
    }
}

impl PeriodMap {
    /// Integrates [Phi, xi] over one period at tolerances `rtol` and `atol` (in the columns'
    /// units: Phi's start as unit vectors, xi is in rad and rad/s), keeping the transition to `phase` (s, in [0, T]) on the way.
    ///
    /// Columns are integrated one at a time, each with its own step control: one 13-column
    /// system would step at its worst column's pace (measured 1.3x the steps, and slower).
    /// Two columns are known exactly: the rigid-body rotation u (K u = 0) stays put and the
    /// rigid-body spin (C u = 0, K u = 0) advances the angles by t u. With them in place of
    /// the driver's unit vectors the basis B stays invertible (u_driver = 1), ten solves and
    /// the forced one give the rest, and Phi = (Phi B) B^-1.
    pub fn compute(
        gearbox: &Gearbox,
        (rtol, atol): (f64, f64),
        phase: f64,
    ) -> Result<PeriodMap, TransitionError> {
        if !gearbox.is_periodic() || gearbox.has_backlash() {
            return Err(TransitionError::NotLinearPeriodic);
        }
        let period = gearbox.mesh_period();
        let phase = phase.clamp(0.0, period);
        let options = StepperOptions {
            rtol,
            atol,
            ..StepperOptions::default()
        };
        let u = gearbox.rigid_body_mode();
        let (angle, spin) = (0, N_DOF);
        let mut basis = StateMatrix::identity();
        basis.fixed_view_mut::<N_DOF, 1>(0, angle).copy_from(&u);
        basis.fixed_view_mut::<N_DOF, 1>(0, spin).fill(0.0);
        basis.fixed_view_mut::<N_DOF, 1>(N_DOF, spin).copy_from(&u);
        let rigid_image = |t: f64| {
            let mut image = StateMatrix::zeros();
            image.fixed_view_mut::<N_DOF, 1>(0, angle).copy_from(&u);
            image
                .fixed_view_mut::<N_DOF, 1>(0, spin)
                .copy_from(&(u * t));
            image.fixed_view_mut::<N_DOF, 1>(N_DOF, spin).copy_from(&u);
            image
        };
        let (mut at_phase, mut at_end) = (rigid_image(phase), rigid_image(period));
        let mut stats = SolverStats::default();
        let homogeneous = ColumnSystem {
            gearbox,
            offset: gearbox.forcing_vector(),
        };
        for j in (0..N_STATE).filter(|j| *j != angle && *j != spin) {
            let start = basis.column(j).into_owned();
            let (y_phase, y_end, s) = solve_column(&homogeneous, start, phase, period, options)?;
            at_phase.set_column(j, &y_phase);
            at_end.set_column(j, &y_end);
            stats += s;
        }
        let forced = ColumnSystem {
            gearbox,
            offset: State::zeros(),
        };
        let (xi_phase, xi_end, s) = solve_column(&forced, State::zeros(), phase, period, options)?;
        stats += s;
        let inverse = basis
            .try_inverse()
            .expect("the rigid-body basis is invertible: its driver entries are 1");
        Ok(PeriodMap {
            period_s: period,
            monodromy: Transition {
                phi: at_end * inverse,
                xi: xi_end,
            },
            to_phase: Transition {
                phi: at_phase * inverse,
                xi: xi_phase,
            },
            stats,
        })
    }

    /// The state one period on from `x`.
    #[inline]
    pub fn advance(&self, x: &State) -> State {
        self.monodromy.apply(x)
    }
}

/// One column from `y0` over [0, `period`]: its value at `phase`, at the end, and the work.
fn solve_column(
    sys: &ColumnSystem,
    y0: State,
    phase: f64,
    period: f64,
    options: StepperOptions,
) -> Result<(State, State, SolverStats), TransitionError> {
    let mut stepper = Dop853::new(sys, 0.0, y0, options);
    let grid = SampleGrid {
        t0: phase,
        rate_hz: 1.0,
        count: 1,
    };
    let mut y_phase = y0;
    let out = integrate(&mut stepper, period, &grid, MAX_STEPS, |_, _, y| {
        y_phase = *y;
        ControlFlow::Continue(())
    });
    if !out.termination.is_completed() {
        return Err(TransitionError::Integration(out.termination));
    }
    Ok((y_phase, *stepper.y(), out.stats))
}
