//! Adaptive ODE solvers on nalgebra static types, built the way SciPy's `integrate/_ivp` is:
//! a stepper advances one accepted step and keeps the interpolant of that step (dense output),
//! and a separate driving loop ([`integrate`]) steps to the end and samples the interpolant on
//! a fixed output grid. Tableaus are data ([`tableau`]).
//!
//! - [`Rk45`]: explicit Dormand-Prince 5(4) with SciPy's step control and quartic dense output.
//! - [`integrate_switched`]: the same loop for piecewise fields, cutting steps at every switch.
//! - [`Dop853`]: explicit Dormand-Prince 8(5,3) with SciPy's step control and seventh-order
//!   dense output.
//! - [`lanes`]: RK45 for several systems at once in SIMD lanes, each lane bit for bit its
//!   own single run.
//! - [`cpu`]: the explicit loops compiled for baseline x86-64 and for AVX2, chosen at run
//!   time, with bit-identical results.
//! - [`Bdf`]: variable-order (1-5) quasi-constant-step BDF with the NDF modification, as in
//!   SciPy's `BDF` (Shampine and Reichelt, SIAM J. Sci. Comput. 18, 1997).

mod bdf;
mod control;
pub mod cpu;
mod dop853;
pub(crate) mod dop853_tableau;
mod events;
pub(crate) mod extremes;
mod integration;
pub mod lanes;
mod linalg;
mod norm;
mod observer;
mod rk45;
pub(crate) mod tableau;

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

pub use bdf::{Bdf, BdfInterpolant, BDF_MAX_ORDER};
pub use dop853::{Dop853, Dop853Interpolant};
pub use events::{
    integrate_switched, integrate_switched_observing_steps, Restart, Switched, MAX_GUARDS,
};
pub(crate) use integration::integrate_observing_steps;
pub use integration::{integrate, SampleGrid, SolveOutcome, Termination};
pub use linalg::DenseLu;
pub use norm::{scaled_rms, select_initial_step};
pub use observer::{OnSample, OnStep};
pub use rk45::{rk_step, Rk45, Rk45Interpolant};

/// A first-order system y' = f(t, y) of fixed size N.
pub trait OdeSystem<const N: usize> {
    /// The right-hand side f(t, y).
    fn rhs(&self, t: f64, y: &SVector<f64, N>) -> SVector<f64, N>;
    /// The Jacobian df/dy at (t, y); needed by implicit methods.
    fn jacobian(&self, t: f64, y: &SVector<f64, N>) -> SMatrix<f64, N, N>;
}

/// The interpolant of one accepted step.
pub trait DenseOutput<const N: usize> {
    /// The solution at `t`, which should lie in the step's interval.
    fn eval(&self, t: f64) -> SVector<f64, N>;
    /// Its first `n` components, the rest unspecified: what a guard reads of a long state
    /// (the variational equations' x of [x; X]) costs no more than the guard's part.
    fn eval_leading(&self, t: f64, n: usize) -> SVector<f64, N> {
        let _ = n;
        self.eval(t)
    }
}

/// One adaptive method: advances by accepted steps and interpolates within the last one.
pub trait Stepper<const N: usize> {
    type Interpolant: DenseOutput<N>;
    /// Time reached by the last accepted step.
    fn t(&self) -> f64;
    /// Solution at [`Self::t`].
    fn y(&self) -> &SVector<f64, N>;
    /// Start of the last accepted step.
    fn t_prev(&self) -> f64;
    /// Takes one accepted step, never past `t_bound`.
    fn step(&mut self, t_bound: f64) -> Result<(), StepError>;
    /// Interpolant over [t_prev, t] (built on demand, hence `&mut`).
    fn dense_output(&mut self) -> &Self::Interpolant;
    /// Work counters so far.
    fn stats(&self) -> SolverStats;
}

/// Why a stepper could not take a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepError {
    /// The step size fell below the floating-point resolution of t.
    StepSizeUnderflow { t: f64, h: f64 },
    /// The solution or its error estimate was NaN or infinite at every step size tried, down
    /// to the floor (a non-finite trial is otherwise rejected and retried smaller).
    NonFinite { t: f64 },
    /// The implicit method's iteration matrix I - c J was singular.
    SingularMatrix { t: f64 },
}

crate::named_enum! {
/// The integration method.
pub enum Method ("solver method") {
    /// Explicit Runge-Kutta 5(4), Dormand-Prince (SciPy `RK45`).
    Rk45 = "rk45",
    /// Implicit variable-order BDF/NDF 1-5 (SciPy `BDF`).
    Bdf = "bdf",
    /// Explicit Runge-Kutta 8(5,3), Dormand-Prince (SciPy `DOP853`, Hairer's code).
    Dop853 = "dop853",
    /// Exact propagation of a linear time-periodic gearbox (`crate::transition`): one
    /// period integrated once (DOP853, interpolants kept), the state carried period by period,
    /// the steady window read from the kept period. Other gearboxes are integrated with RK45.
    Transition = "transition",
    /// `transition` where it applies, else RK45 (the default).
    Auto = "auto",
}
}

/// When the BDF stepper evaluates the Jacobian.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JacobianPolicy {
    /// At every step, at the new time (exact Newton for linear systems; one LU per step).
    EveryStep,
    /// Only when Newton fails to converge, as SciPy does.
    Reuse,
}

/// Settings shared by the steppers.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StepperOptions {
    /// Relative tolerance, dimensionless (default 1e-6).
    pub rtol: f64,
    /// Absolute tolerance, in the state's units (default 1e-9).
    pub atol: f64,
    /// Largest step allowed, s (default unbounded).
    pub max_step: f64,
    /// First step size, s; `None` selects it as SciPy does.
    pub first_step: Option<f64>,
    /// BDF Jacobian evaluation policy (default [`JacobianPolicy::EveryStep`]).
    pub jacobian: JacobianPolicy,
    /// RK45 controls the error of the first this many components only (default all). A
    /// variational system leaves its sensitivities out, as CVODES does with
    /// `errconS = false`: the steps the state needs also integrate its sensitivities well.
    pub error_components: usize,
    /// How the error estimate is measured (default [`ErrorNorm::Rms`]).
    pub error_norm: ErrorNorm,
}

/// How a step's error estimate becomes one number to hold below 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ErrorNorm {
    /// The root mean square over the controlled components (SciPy's norm).
    Rms,
    /// The state interleaves `solutions` independent solutions (entry i `solutions` + s is
    /// component i of solution s), integrated at one step size: the largest of their own
    /// norms, so each is held to the tolerance it would be held to alone (the columns of a
    /// transition matrix). DOP853 only; the other steppers refuse it.
    Interleaved { solutions: usize },
}

impl Default for StepperOptions {
    fn default() -> Self {
        StepperOptions {
            rtol: 1e-6,
            atol: 1e-9,
            max_step: f64::INFINITY,
            first_step: None,
            jacobian: JacobianPolicy::EveryStep,
            error_components: usize::MAX,
            error_norm: ErrorNorm::Rms,
        }
    }
}

/// Work done by a solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct SolverStats {
    /// Accepted steps.
    pub steps: u64,
    /// Rejected step attempts (error too large or Newton failure).
    pub rejected_steps: u64,
    /// Right-hand-side evaluations.
    pub rhs_evals: u64,
    /// Jacobian evaluations.
    pub jacobian_evals: u64,
    /// LU decompositions.
    pub lu_decompositions: u64,
    /// Switches of a piecewise field located and restarted at (teeth leaving or regaining
    /// contact); 0 for a smooth system.
    pub events: u64,
}

impl std::ops::AddAssign for SolverStats {
    fn add_assign(&mut self, o: SolverStats) {
        self.steps += o.steps;
        self.rejected_steps += o.rejected_steps;
        self.rhs_evals += o.rhs_evals;
        self.jacobian_evals += o.jacobian_evals;
        self.lu_decompositions += o.lu_decompositions;
        self.events += o.events;
    }
}

/// SciPy's `min_step`: ten units in the last place of t.
pub(crate) fn min_step(t: f64) -> f64 {
    10.0 * (t.next_up() - t).abs()
}
