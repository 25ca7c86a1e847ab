//! Convex quadratic programs, solved with Clarabel's interior-point method:
//! minimise 1/2 x'Px + q'x subject to A x <= b and E x = d (P positive semidefinite).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, SupportedConeT,
    ZeroConeT,
};
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// Clarabel's iteration cap.
pub const QP_MAX_ITERATIONS: u32 = 200;
/// Clarabel's feasibility and optimality gap tolerances (tighter than its 1e-8 defaults, so a
/// well-posed fit is recovered to ~1e-9).
pub const QP_TOLERANCE: f64 = 1e-10;
/// Entries of |P| and |A| below this are left out of the sparse matrices.
const ZERO: f64 = 0.0;

/// A convex QP in dense form.
#[derive(Debug, Clone, PartialEq)]
pub struct QuadraticProgram {
    /// Symmetric positive semidefinite, n x n.
    pub p: DMatrix<f64>,
    pub q: DVector<f64>,
    /// Inequalities A x <= b (m x n, m).
    pub a: DMatrix<f64>,
    pub b: DVector<f64>,
    /// Equalities E x = d.
    pub e: DMatrix<f64>,
    pub d: DVector<f64>,
}

/// Why a QP has no usable solution.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum QpError {
    #[error("the problem is infeasible: no point meets every constraint")]
    Infeasible,
    #[error("the problem is unbounded below: add bounds on every variable")]
    Unbounded,
    #[error("Clarabel stopped without a solution: {0}")]
    Failed(String),
    #[error("the problem data are inconsistent: {0}")]
    Setup(String),
}

/// A solved QP and the solver's statistics.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct QpSolution {
    pub x: Vec<f64>,
    pub objective: f64,
    pub iterations: u32,
    /// `solved` or `almost_solved` (reduced accuracy).
    pub status: String,
    pub solve_time_s: f64,
}

impl QuadraticProgram {
    /// An unconstrained program with n variables.
    pub fn new(p: DMatrix<f64>, q: DVector<f64>) -> QuadraticProgram {
        let n = q.len();
        QuadraticProgram {
            p,
            q,
            a: DMatrix::zeros(0, n),
            b: DVector::zeros(0),
            e: DMatrix::zeros(0, n),
            d: DVector::zeros(0),
        }
    }

    pub(crate) fn dim(&self) -> usize {
        self.q.len()
    }

    /// Adds the inequality row . x <= rhs.
    pub fn push_le(&mut self, row: &[f64], rhs: f64) {
        let m = self.a.nrows();
        self.a = self.a.clone().insert_row(m, 0.0);
        for (j, v) in row.iter().enumerate() {
            self.a[(m, j)] = *v;
        }
        self.b = self.b.clone().push(rhs);
    }

    /// Adds lo <= x_j <= hi.
    pub fn bound(&mut self, j: usize, lo: f64, hi: f64) {
        let mut row = vec![0.0; self.dim()];
        row[j] = 1.0;
        self.push_le(&row, hi);
        row[j] = -1.0;
        self.push_le(&row, -lo);
    }

    /// Objective value at x.
    pub fn objective(&self, x: &DVector<f64>) -> f64 {
        0.5 * x.dot(&(&self.p * x)) + self.q.dot(x)
    }

    pub fn solve(&self) -> Result<QpSolution, QpError> {
        let n = self.dim();
        let p = csc(&self.p, true);
        let stacked = DMatrix::from_fn(self.e.nrows() + self.a.nrows(), n, |i, j| {
            if i < self.e.nrows() {
                self.e[(i, j)]
            } else {
                self.a[(i - self.e.nrows(), j)]
            }
        });
        let rhs: Vec<f64> = self.d.iter().chain(self.b.iter()).copied().collect();
        let mut cones: Vec<SupportedConeT<f64>> = Vec::new();
        if self.e.nrows() > 0 {
            cones.push(ZeroConeT(self.e.nrows()));
        }
        if self.a.nrows() > 0 {
            cones.push(NonnegativeConeT(self.a.nrows()));
        }
        let settings = DefaultSettings {
            verbose: false,
            max_iter: QP_MAX_ITERATIONS,
            tol_gap_abs: QP_TOLERANCE,
            tol_gap_rel: QP_TOLERANCE,
            tol_feas: QP_TOLERANCE,
            ..DefaultSettings::default()
        };
        let mut solver = DefaultSolver::new(
            &p,
            self.q.as_slice(),
            &csc(&stacked, false),
            &rhs,
            &cones,
            settings,
        )
        .map_err(|e| QpError::Setup(format!("{e:?}")))?;
        solver.solve();
        let s = &solver.solution;
        let status = match s.status {
            SolverStatus::Solved => "solved",
            SolverStatus::AlmostSolved => "almost_solved",
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                return Err(QpError::Infeasible)
            }
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
                return Err(QpError::Unbounded)
            }
            other => return Err(QpError::Failed(format!("{other:?}"))),
        };
        Ok(QpSolution {
            x: s.x.clone(),
            objective: s.obj_val,
            iterations: s.iterations,
            status: status.to_string(),
            solve_time_s: s.solve_time,
        })
    }
}

/// Compressed sparse columns of `m` (its upper triangle only when `upper`, as Clarabel wants
/// for P).
fn csc(m: &DMatrix<f64>, upper: bool) -> CscMatrix<f64> {
    let (rows, cols) = m.shape();
    let mut colptr = vec![0];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for j in 0..cols {
        let last = if upper { (j + 1).min(rows) } else { rows };
        for i in 0..last {
            let v = m[(i, j)];
            if v.abs() > ZERO {
                rowval.push(i);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(rows, cols, colptr, rowval, nzval)
}
