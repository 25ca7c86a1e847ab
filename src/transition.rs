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
//! rounding of the products; tests/suite/transition.rs checks it against RK45 runs.

use crate::model::{DofVector, Gearbox, State, StateMatrix, N_DOF, N_STATE};
use crate::solver::{cpu, StepperOptions, Termination};
use crate::solver::{Dop853, Dop853Interpolant, OdeSystem, SolverStats, Stepper};
use crate::util::interrupt;

/// A run by exact propagation integrates its one-period map this much tighter than its own
/// rtol and atol: the error of Phi(T) is carried into every later period, amplified up to
/// 1 / (1 - |mu|) (~14 for the seed's slowest mode). At 1e-2 the seed's spectrum lines and
/// dynamic factors agree with an RK45 run at rtol 1e-10 as well as a full RK45 run at the
/// run's rtol does (tests/suite/transition.rs): the window's own integration sets the error.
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
    /// The (rtol, atol) the columns were integrated at.
    pub tolerances: (f64, f64),
    /// Work of the column integrations, summed.
    pub stats: SolverStats,
}

/// The one-period map with the whole one-period solution kept: the interpolant of every step
/// of every column, so that x(pT + tau) = Phi(tau) v_p + xi(tau) can be read at any phase
/// without integrating again (a run's window is read this way).
#[derive(Debug, Clone)]
pub struct PeriodFlow {
    pub map: PeriodMap,
    /// The ten integrated columns (basis vectors other than the rigid pair), by state index.
    columns: Vec<(usize, ColumnPath)>,
    /// xi(tau).
    forced: ColumnPath,
    /// The rigid-body mode u (K u = 0, C u = 0).
    rigid: DofVector,
    /// B^-1: coefficients of a state in the basis the columns start from.
    basis_inverse: StateMatrix,
}

/// One column's solution over [0, T]: the interpolants of its steps, in order.
#[derive(Debug, Clone, Default)]
struct ColumnPath {
    steps: Vec<Dop853Interpolant<N_STATE>>,
}

/// The basis the columns start from: unit vectors, with the rigid rotation u and spin [0; u]
/// in place of the driver's angle and speed.
const ANGLE: usize = 0;
const SPIN: usize = N_DOF;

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

/// Whether the column integrations keep their interpolants.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Paths {
    Keep,
    Drop,
}

impl PeriodMap {
    /// Integrates [Phi, xi] over one period at tolerances `rtol` and `atol` (in the columns'
    /// units: Phi's start as unit vectors, xi is in rad and rad/s).
    ///
    /// Columns are integrated one at a time, each with its own step control: one 13-column
    /// system would step at its worst column's pace (measured 1.3x the steps, and slower).
    /// Two columns are known exactly: the rigid-body rotation u (K u = 0) stays put and the
    /// rigid-body spin (C u = 0, K u = 0) advances the angles by t u. With them in place of
    /// the driver's unit vectors the basis B stays invertible (u_driver = 1), ten solves and
    /// the forced one give the rest, and Phi = (Phi B) B^-1.
    pub fn compute(
        gearbox: &Gearbox,
        tolerances: (f64, f64),
    ) -> Result<PeriodMap, TransitionError> {
        Ok(PeriodFlow::integrate(gearbox, tolerances, Paths::Drop)?.map)
    }

    /// The state one period on from `x`.
    #[inline]
    pub fn advance(&self, x: &State) -> State {
        self.monodromy.apply(x)
    }
}

impl PeriodFlow {
    /// [`PeriodMap::compute`], keeping every column's interpolants (three more right-hand
    /// sides per step for DOP853's dense output).
    pub fn compute(
        gearbox: &Gearbox,
        tolerances: (f64, f64),
    ) -> Result<PeriodFlow, TransitionError> {
        PeriodFlow::integrate(gearbox, tolerances, Paths::Keep)
    }

    fn integrate(
        gearbox: &Gearbox,
        tolerances: (f64, f64),
        paths: Paths,
    ) -> Result<PeriodFlow, TransitionError> {
        if !gearbox.is_periodic() || gearbox.has_backlash() {
            return Err(TransitionError::NotLinearPeriodic);
        }
        let period = gearbox.mesh_period();
        let (rtol, atol) = tolerances;
        let options = StepperOptions {
            rtol,
            atol,
            ..StepperOptions::default()
        };
        let u = gearbox.rigid_body_mode();
        let basis = basis(&u);
        let mut at_end = rigid_image(&u, period);
        let mut stats = SolverStats::default();
        let homogeneous = ColumnSystem {
            gearbox,
            offset: gearbox.forcing_vector(),
        };
        let mut columns = Vec::with_capacity(N_STATE - 2);
        for j in (0..N_STATE).filter(|j| *j != ANGLE && *j != SPIN) {
            let start = basis.column(j).into_owned();
            let (y_end, path, s) = solve_column(&homogeneous, start, period, options, paths)?;
            at_end.set_column(j, &y_end);
            columns.push((j, path));
            stats += s;
        }
        let forced = ColumnSystem {
            gearbox,
            offset: State::zeros(),
        };
        let (xi_end, forced, s) = solve_column(&forced, State::zeros(), period, options, paths)?;
        stats += s;
        let basis_inverse = basis
            .try_inverse()
            .expect("the rigid-body basis is invertible: its driver entries are 1");
        Ok(PeriodFlow {
            map: PeriodMap {
                period_s: period,
                monodromy: Transition {
                    phi: at_end * basis_inverse,
                    xi: xi_end,
                },
                tolerances,
                stats,
            },
            columns,
            forced,
            rigid: u,
            basis_inverse,
        })
    }

    /// x(tau) = Phi(tau) v + xi(tau): the state at phase `tau` (s, in [0, T]) of a period
    /// that started at `v`.
    pub fn state_at(&self, tau: f64, v: &State) -> State {
        let tau = tau.clamp(0.0, self.map.period_s);
        let c = self.basis_inverse * v;
        let mut x = self.rigid_part(tau, &c);
        Cursor::at(&self.forced, tau)
            .step_at(&self.forced, tau)
            .add_scaled(tau, 1.0, &mut x);
        for (j, path) in &self.columns {
            Cursor::at(path, tau)
                .step_at(path, tau)
                .add_scaled(tau, c[*j], &mut x);
        }
        x
    }

    /// The rigid pair's part of the state at phase `tau` for basis coefficients `c`, exact:
    /// c_angle [u; 0] + c_spin [tau u; u].
    fn rigid_part(&self, tau: f64, c: &State) -> State {
        let mut x = State::zeros();
        for d in 0..N_DOF {
            x[d] = self.rigid[d] * (c[ANGLE] + tau * c[SPIN]);
            x[N_DOF + d] = self.rigid[d] * c[SPIN];
        }
        x
    }

    /// [`Self::state_at`] for many queries at once, into `out`: query (tau, p) is phase tau of
    /// the period that started at `starts[p]`. The queries are visited in phase order with
    /// one cursor per column, so each column's steps are walked once and each output is
    /// written once (scattered writes per column cost more than the arithmetic).
    pub fn states_at(&self, starts: &[State], queries: &[(f64, usize)], out: &mut [State]) {
        assert_eq!(queries.len(), out.len(), "one output per query");
        let period = self.map.period_s;
        let mut order: Vec<usize> = (0..queries.len()).collect();
        // Stable merge sort: a window's phases are a few dozen ascending runs (one per period).
        order.sort_by(|&a, &b| queries[a].0.total_cmp(&queries[b].0));
        let coefficients: Vec<State> = starts.iter().map(|v| self.basis_inverse * v).collect();
        let mut forced = Cursor::default();
        let mut cursors = vec![Cursor::default(); self.columns.len()];
        for i in order {
            let tau = queries[i].0.clamp(0.0, period);
            let c = &coefficients[queries[i].1];
            let mut x = self.rigid_part(tau, c);
            forced
                .step_at(&self.forced, tau)
                .add_scaled(tau, 1.0, &mut x);
            for ((j, path), cursor) in self.columns.iter().zip(&mut cursors) {
                cursor.step_at(path, tau).add_scaled(tau, c[*j], &mut x);
            }
            out[i] = x;
        }
    }
}

/// A position in a column's steps, moved forward as ascending phases are read.
#[derive(Debug, Clone, Copy, Default)]
struct Cursor(usize);

impl Cursor {
    /// Positioned on the step of `path` that holds `tau`, found by bisection.
    #[inline]
    fn at(path: &ColumnPath, tau: f64) -> Cursor {
        let i = path.steps.partition_point(|s| s.t_end() < tau);
        Cursor(i.min(path.steps.len().saturating_sub(1)))
    }

    /// The step of `path` that holds `tau` (at or after the cursor's).
    #[inline]
    fn step_at<'p>(&mut self, path: &'p ColumnPath, tau: f64) -> &'p Dop853Interpolant<N_STATE> {
        while self.0 + 1 < path.steps.len() && path.steps[self.0].t_end() < tau {
            self.0 += 1;
        }
        &path.steps[self.0]
    }
}

/// The columns' start: the identity with the rigid rotation [u; 0] and spin [0; u] in place
/// of the driver's unit vectors.
fn basis(u: &DofVector) -> StateMatrix {
    let mut basis = StateMatrix::identity();
    basis.fixed_view_mut::<N_DOF, 1>(0, ANGLE).copy_from(u);
    basis.fixed_view_mut::<N_DOF, 1>(0, SPIN).fill(0.0);
    basis.fixed_view_mut::<N_DOF, 1>(N_DOF, SPIN).copy_from(u);
    basis
}

/// Where the rigid pair is after `t` (exact): the rotation stays, the spin turns by t u.
fn rigid_image(u: &DofVector, t: f64) -> StateMatrix {
    let mut image = StateMatrix::zeros();
    image.fixed_view_mut::<N_DOF, 1>(0, ANGLE).copy_from(u);
    image
        .fixed_view_mut::<N_DOF, 1>(0, SPIN)
        .copy_from(&(u * t));
    image.fixed_view_mut::<N_DOF, 1>(N_DOF, SPIN).copy_from(u);
    image
}

/// One column from `y0` over [0, `period`]: its end, its interpolants when kept, the work.
fn solve_column(
    sys: &ColumnSystem,
    y0: State,
    period: f64,
    options: StepperOptions,
    paths: Paths,
) -> Result<(State, ColumnPath, SolverStats), TransitionError> {
    cpu::run_loop(
        #[inline(always)]
        || column_loop(sys, y0, period, options, paths),
    )
}

/// [`solve_column`]'s loop, inlined into each CPU path's copy.
#[inline(always)]
fn column_loop(
    sys: &ColumnSystem,
    y0: State,
    period: f64,
    options: StepperOptions,
    paths: Paths,
) -> Result<(State, ColumnPath, SolverStats), TransitionError> {
    let mut stepper = Dop853::new(sys, 0.0, y0, options);
    let mut path = ColumnPath::default();
    while stepper.t() < period {
        if interrupt::requested() {
            let t = stepper.t();
            return Err(TransitionError::Integration(Termination::Interrupted { t }));
        }
        if stepper.stats().steps >= MAX_STEPS {
            let t = stepper.t();
            let limit = MAX_STEPS;
            return Err(TransitionError::Integration(Termination::MaxSteps {
                t,
                limit,
            }));
        }
        stepper
            .step(period)
            .map_err(|e| TransitionError::Integration(e.into()))?;
        if paths == Paths::Keep {
            path.steps.push(stepper.dense_output().clone());
        }
    }
    Ok((*stepper.y(), path, stepper.stats()))
}
