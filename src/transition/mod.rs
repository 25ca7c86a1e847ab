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

mod columns;
mod error;

pub use error::TransitionError;

use crate::model::{DofVector, Gearbox, State, StateMatrix, N_DOF};
use crate::solver::{DenseOutput, Dop853Interpolant, SolverStats, StepperOptions};
use columns::{COLUMNS, FLAT, FORCED};

/// A run by exact propagation integrates its one-period map this much tighter than its own
/// rtol and atol: the error of Phi(T) is carried into every later period, amplified up to
/// 1 / (1 - |mu|) (~14 for the seed's slowest mode). At 1e-2 the seed's spectrum lines and
/// dynamic factors agree with an RK45 run at rtol 1e-10 as well as a full RK45 run at the
/// run's rtol does (tests/suite/transition.rs): the window's own integration sets the error.
pub const RUN_TOLERANCE_FACTOR: f64 = 1e-2;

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
/// of the joint column solve, so that x(pT + tau) = Phi(tau) v_p + xi(tau) can be read at any
/// phase without integrating again (a run's window is read this way).
#[derive(Debug, Clone)]
pub struct PeriodFlow {
    pub map: PeriodMap,
    /// The columns' steps over [0, T], in order ([`columns`]).
    steps: Vec<Dop853Interpolant<FLAT>>,
    /// The rigid-body mode u (K u = 0, C u = 0).
    rigid: DofVector,
    /// B^-1: coefficients of a state in the basis the columns start from.
    basis_inverse: StateMatrix,
}

/// A period's start state in the columns' terms: its basis coefficients c = B^-1 v (the
/// rigid pair's read exactly) and the weights of the integrated columns (c_j for the column of
/// basis vector j, 1 for the forced one, 0 for the padding).
struct Start {
    coefficients: State,
    weights: [f64; COLUMNS],
}

impl Start {
    fn of(flow: &PeriodFlow, v: &State) -> Start {
        let coefficients = flow.basis_inverse * v;
        let mut weights = [0.0; COLUMNS];
        for (k, &j) in COLUMN_STATES.iter().enumerate() {
            weights[k] = coefficients[j];
        }
        weights[FORCED] = 1.0;
        Start {
            coefficients,
            weights,
        }
    }
}

/// The basis the columns start from: unit vectors, with the rigid rotation u and spin [0; u]
/// in place of the driver's angle and speed.
const ANGLE: usize = 0;
const SPIN: usize = N_DOF;

/// The state index of each integrated homogeneous column: every basis vector but the rigid
/// pair's, in order.
const COLUMN_STATES: [usize; FORCED] = [1, 2, 3, 4, 5, 7, 8, 9, 10, 11];

impl PeriodMap {
    /// Integrates [Phi, xi] over one period at tolerances `rtol` and `atol` (in the columns'
    /// units: Phi's start as unit vectors, xi is in rad and rad/s).
    ///
    /// Two columns are known exactly: the rigid-body rotation u (K u = 0) stays put and the
    /// rigid-body spin (C u = 0, K u = 0) advances the angles by t u. With them in place of
    /// the driver's unit vectors the basis B stays invertible (u_driver = 1), ten solves and
    /// the forced one give the rest, and Phi = (Phi B) B^-1. The eleven are integrated
    /// together ([`columns`]), each held to the tolerances alone.
    pub fn compute(
        gearbox: &Gearbox,
        tolerances: (f64, f64),
    ) -> Result<PeriodMap, TransitionError> {
        Ok(PeriodFlow::integrate(gearbox, tolerances, false)?.map)
    }

    /// The state one period on from `x`.
    #[inline]
    pub fn advance(&self, x: &State) -> State {
        self.monodromy.apply(x)
    }
}

impl PeriodFlow {
    /// [`PeriodMap::compute`], keeping every step's interpolant (three more right-hand
    /// sides per step for DOP853's dense output).
    pub fn compute(
        gearbox: &Gearbox,
        tolerances: (f64, f64),
    ) -> Result<PeriodFlow, TransitionError> {
        PeriodFlow::integrate(gearbox, tolerances, true)
    }

    fn integrate(
        gearbox: &Gearbox,
        tolerances: (f64, f64),
        keep: bool,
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
        let starts: Vec<(usize, State)> = COLUMN_STATES
            .iter()
            .enumerate()
            .map(|(c, &j)| (c, basis.column(j).into_owned()))
            .collect();
        let solved = columns::solve(gearbox, &columns::joint(&starts), period, options, keep)?;
        let mut at_end = rigid_image(&u, period);
        for (c, &j) in COLUMN_STATES.iter().enumerate() {
            at_end.set_column(j, &columns::column(&solved.end, c));
        }
        let basis_inverse = basis
            .try_inverse()
            .expect("the rigid-body basis is invertible: its driver entries are 1");
        Ok(PeriodFlow {
            map: PeriodMap {
                period_s: period,
                monodromy: Transition {
                    phi: at_end * basis_inverse,
                    xi: columns::column(&solved.end, FORCED),
                },
                tolerances,
                stats: solved.stats,
            },
            steps: solved.steps,
            rigid: u,
            basis_inverse,
        })
    }

    /// x(tau) = Phi(tau) v + xi(tau): the state at phase `tau` (s, in [0, T]) of a period
    /// that started at `v`.
    pub fn state_at(&self, tau: f64, v: &State) -> State {
        let tau = tau.clamp(0.0, self.map.period_s);
        let i = self.steps.partition_point(|s| s.t_end() < tau);
        let step = &self.steps[i.min(self.steps.len() - 1)];
        self.state_in(step, tau, &Start::of(self, v))
    }

    /// The state at phase `tau` in `step` of the period that began at `start`.
    #[inline(always)]
    fn state_in(&self, step: &Dop853Interpolant<FLAT>, tau: f64, start: &Start) -> State {
        self.rigid_part(tau, &start.coefficients)
            + columns::weighted(&step.eval(tau), &start.weights)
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
    /// the period that started at `starts[p]`. The queries are visited in phase order, so the
    /// steps are walked once.
    pub(crate) fn states_at(&self, starts: &[State], queries: &[(f64, usize)], out: &mut [State]) {
        assert_eq!(queries.len(), out.len(), "one output per query");
        let period = self.map.period_s;
        let mut order: Vec<usize> = (0..queries.len()).collect();
        // Stable merge sort: a window's phases are a few dozen ascending runs (one per period).
        order.sort_by(|&a, &b| queries[a].0.total_cmp(&queries[b].0));
        let starts: Vec<Start> = starts.iter().map(|v| Start::of(self, v)).collect();
        let mut at = 0;
        for i in order {
            let tau = queries[i].0.clamp(0.0, period);
            while at + 1 < self.steps.len() && self.steps[at].t_end() < tau {
                at += 1;
            }
            out[i] = self.state_in(&self.steps[at], tau, &starts[queries[i].1]);
        }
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
