//! The one-period columns [Phi B, xi] integrated together, at one step size.
//!
//! The ten homogeneous columns and the forced one share A(t): integrated side by side, a
//! stage evaluates the two mesh stiffnesses (their cosines) once for all of them, and each
//! line of the model's equations is one loop over the columns that the compiler vectorises.
//! The state is stored component by component (entry i [`COLUMNS`] + c is component i of
//! column c), so those loops read and write contiguous memory. Each column keeps the
//! accuracy it would have alone: the step is accepted only when every column's own DOP853
//! error norm is below 1 ([`ErrorNorm::Interleaved`]).

use nalgebra::{SMatrix, SVector};

use crate::model::{ChainValue, Gearbox, State, N_STATE};
use crate::solver::{cpu, Dop853, Dop853Interpolant, ErrorNorm, OdeSystem, SolverStats};
use crate::solver::{Stepper, StepperOptions, Termination};
use crate::util::interrupt;

use super::error::TransitionError;

/// Columns integrated together: ten basis vectors, the forced response and one column of
/// zeros that pads them to a multiple of the vector width (4 doubles with AVX2, 2 with SSE2).
pub(super) const COLUMNS: usize = 12;
/// The forced response xi's column.
pub(super) const FORCED: usize = 10;
/// Columns that hold a solution (the padding is not one): what the work counters count.
const SOLVED: usize = 11;
/// Entries of the columns' joint state.
pub(super) const FLAT: usize = N_STATE * COLUMNS;
/// The columns' joint state, component by component.
pub(super) type Flat = SVector<f64, FLAT>;
/// Step limit of the joint integration.
const MAX_STEPS: u64 = 1_000_000;

/// One component of every column: the chain's equations on it are vector loops.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Row([f64; COLUMNS]);

impl std::ops::Add for Row {
    type Output = Row;
    #[inline(always)]
    fn add(self, o: Row) -> Row {
        Row(std::array::from_fn(|c| self.0[c] + o.0[c]))
    }
}

impl std::ops::Sub for Row {
    type Output = Row;
    #[inline(always)]
    fn sub(self, o: Row) -> Row {
        Row(std::array::from_fn(|c| self.0[c] - o.0[c]))
    }
}

impl std::ops::Mul<f64> for Row {
    type Output = Row;
    #[inline(always)]
    fn mul(self, s: f64) -> Row {
        Row(std::array::from_fn(|c| self.0[c] * s))
    }
}

impl ChainValue for Row {}

/// Y' = [A(t) y_c + b_c]_c with b_c = b for the forced column and 0 for the others.
struct Columns<'a> {
    gearbox: &'a Gearbox,
    /// Driver and load torque per column, N m: the gearbox's for the forced column, 0 else.
    torques: (Row, Row),
}

impl OdeSystem<FLAT> for Columns<'_> {
    #[inline(always)]
    fn rhs(&self, t: f64, y: &Flat) -> Flat {
        let k = self.gearbox.time_phased_stiffnesses(t);
        let y = y.as_slice();
        let x: [Row; N_STATE] = std::array::from_fn(|i| {
            Row(y[i * COLUMNS..(i + 1) * COLUMNS].try_into().expect("a row"))
        });
        let w = self
            .gearbox
            .chain_mesh_forces(&x, k, [Row([0.0; COLUMNS]); 2]);
        let d = self.gearbox.chain_derivative(&x, w, self.torques);
        let mut out = [0.0; FLAT];
        for (i, row) in d.iter().enumerate() {
            out[i * COLUMNS..(i + 1) * COLUMNS].copy_from_slice(&row.0);
        }
        Flat::from(out)
    }

    /// Block diagonal, A(t) per column (interleaved as the state is). Explicit methods do not
    /// call it.
    fn jacobian(&self, t: f64, _y: &Flat) -> SMatrix<f64, FLAT, FLAT> {
        let a = self.gearbox.state_matrix(t);
        let mut j = SMatrix::<f64, FLAT, FLAT>::zeros();
        for c in 0..COLUMNS {
            for (r, s) in (0..N_STATE).flat_map(|r| (0..N_STATE).map(move |s| (r, s))) {
                j[(r * COLUMNS + c, s * COLUMNS + c)] = a[(r, s)];
            }
        }
        j
    }
}

/// The joint solve's result: the columns at T, each step's interpolant when kept, the work.
pub(super) struct Solved {
    pub end: Flat,
    pub steps: Vec<Dop853Interpolant<FLAT>>,
    pub stats: SolverStats,
}

/// Integrates the columns `start` (component by component) over [0, `period`] at `options`'
/// tolerances, keeping every step's interpolant when `keep`.
pub(super) fn solve(
    gearbox: &Gearbox,
    start: &Flat,
    period: f64,
    options: StepperOptions,
    keep: bool,
) -> Result<Solved, TransitionError> {
    let (driver, load) = gearbox.constant_torques();
    let only_forced = |v: f64| Row(std::array::from_fn(|c| if c == FORCED { v } else { 0.0 }));
    let sys = Columns {
        gearbox,
        torques: (only_forced(driver), only_forced(load)),
    };
    let options = StepperOptions {
        error_norm: ErrorNorm::Interleaved { solutions: COLUMNS },
        ..options
    };
    cpu::run_loop(
        #[inline(always)]
        || solve_loop(&sys, start, period, options, keep),
    )
}

/// [`solve`]'s loop, inlined into each CPU path's copy.
#[inline(always)]
fn solve_loop(
    sys: &Columns,
    start: &Flat,
    period: f64,
    options: StepperOptions,
    keep: bool,
) -> Result<Solved, TransitionError> {
    let mut stepper = Dop853::new(sys, 0.0, *start, options);
    let mut steps = Vec::new();
    while stepper.t() < period {
        let t = stepper.t();
        if interrupt::requested() {
            return Err(TransitionError::Integration(Termination::Interrupted { t }));
        }
        if stepper.stats().steps >= MAX_STEPS {
            let limit = MAX_STEPS;
            return Err(TransitionError::Integration(Termination::MaxSteps {
                t,
                limit,
            }));
        }
        stepper
            .step(period)
            .map_err(|e| TransitionError::Integration(e.into()))?;
        if keep {
            steps.push(stepper.dense_output().clone());
        }
    }
    let mut stats = stepper.stats();
    // One joint evaluation is the model's right-hand side for each solved column.
    stats.rhs_evals *= SOLVED as u64;
    Ok(Solved {
        end: *stepper.y(),
        steps,
        stats,
    })
}

/// Column `c` of the joint state.
pub(super) fn column(y: &Flat, c: usize) -> State {
    State::from_fn(|i, _| y[i * COLUMNS + c])
}

/// The joint state whose columns are `columns` (the rest zero).
pub(super) fn joint(columns: &[(usize, State)]) -> Flat {
    let mut y = Flat::zeros();
    for (c, x) in columns {
        for i in 0..N_STATE {
            y[i * COLUMNS + c] = x[i];
        }
    }
    y
}

/// Y w: the columns of the joint state `y` weighted by `w` and summed.
#[inline(always)]
pub(super) fn weighted(y: &Flat, w: &[f64; COLUMNS]) -> State {
    let y = y.as_slice();
    State::from_fn(|i, _| {
        let row = &y[i * COLUMNS..(i + 1) * COLUMNS];
        row.iter().zip(w).map(|(a, b)| a * b).sum()
    })
}

#[cfg(test)]
mod tests {
    use crate::model::{StateMatrix, N_STATE};
    use crate::transition::columns::{column, joint, weighted, COLUMNS};

    #[test]
    fn columns_round_trip_through_the_joint_state() {
        let m = StateMatrix::from_fn(|r, c| (r * 31 + c * 7) as f64);
        let y = joint(
            &(0..N_STATE)
                .map(|c| (c, m.column(c).into_owned()))
                .collect::<Vec<_>>(),
        );
        for c in 0..N_STATE {
            assert_eq!(column(&y, c), m.column(c).into_owned());
        }
        let mut w = [0.0; COLUMNS];
        w[3] = 2.0;
        w[5] = -1.0;
        assert_eq!(weighted(&y, &w), m.column(3) * 2.0 - m.column(5));
    }
}
