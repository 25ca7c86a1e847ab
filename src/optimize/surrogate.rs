//! Full quadratic response surfaces y ~ c0 + g'u + 1/2 u'Hu over design variables scaled to
//! [-1, 1], fitted by least squares as a QP (Clarabel), optionally constrained convex.

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use serde::Serialize;

use super::qp::{QpError, QuadraticProgram};
use crate::util::hash::mix64;

/// Iteration cap of the symmetric eigen-solver that checks and projects the Hessian, and of
/// the SVD that checks the design matrix's rank.
pub const HESSIAN_EIGEN_MAX_ITERATIONS: usize = 1_000;

/// A singular value of the design matrix below this fraction of the largest counts as zero.
const RANK_TOLERANCE: f64 = 1e-10;

crate::named_enum! {
/// Which shape the fit may take.
pub enum Convexity ("convexity") {
    /// H diagonally dominant with a non-negative diagonal, H_ii >= sum_j |H_ij|: a linear,
    /// sufficient condition for H >= 0, so the surrogate has one minimum (default).
    DiagonalDominance = "diagonal_dominance",
    /// Any quadratic. An indefinite fit is made convex (negative Hessian eigenvalues set to
    /// zero) before it is minimised, and the report says so.
    Free = "free",
}
}

/// A quadratic in d scaled variables.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Quadratic {
    pub c0: f64,
    pub gradient: Vec<f64>,
    /// Symmetric Hessian, row-major d x d.
    pub hessian: Vec<Vec<f64>>,
}

impl Quadratic {
    pub(crate) fn dim(&self) -> usize {
        self.gradient.len()
    }

    pub fn eval(&self, u: &[f64]) -> f64 {
        let d = self.dim();
        let mut y = self.c0;
        for i in 0..d {
            y += self.gradient[i] * u[i];
            for j in 0..d {
                y += 0.5 * self.hessian[i][j] * u[i] * u[j];
            }
        }
        y
    }

    pub(crate) fn hessian_matrix(&self) -> DMatrix<f64> {
        let d = self.dim();
        DMatrix::from_fn(d, d, |i, j| self.hessian[i][j])
    }

    /// Smallest Hessian eigenvalue (None if the capped eigen-solver did not converge).
    pub fn min_curvature(&self) -> Option<f64> {
        SymmetricEigen::try_new(
            self.hessian_matrix(),
            f64::EPSILON,
            HESSIAN_EIGEN_MAX_ITERATIONS,
        )
        .map(|e| e.eigenvalues.min())
    }

    /// The nearest convex quadratic (negative Hessian eigenvalues set to 0).
    pub fn convexified(&self) -> Option<Quadratic> {
        let e = SymmetricEigen::try_new(
            self.hessian_matrix(),
            f64::EPSILON,
            HESSIAN_EIGEN_MAX_ITERATIONS,
        )?;
        let lambda = e.eigenvalues.map(|l| l.max(0.0));
        let h = &e.eigenvectors * DMatrix::from_diagonal(&lambda) * e.eigenvectors.transpose();
        let d = self.dim();
        Some(Quadratic {
            c0: self.c0,
            gradient: self.gradient.clone(),
            hessian: (0..d)
                .map(|i| (0..d).map(|j| h[(i, j)]).collect())
                .collect(),
        })
    }
}

/// Number of coefficients of a full quadratic in d variables.
pub(crate) fn coefficient_count(d: usize) -> usize {
    1 + d + d * (d + 1) / 2
}

/// The basis 1, u_i, u_i u_j (i <= j) at u.
fn basis(u: &[f64]) -> Vec<f64> {
    let d = u.len();
    let mut phi = Vec::with_capacity(coefficient_count(d));
    phi.push(1.0);
    phi.extend_from_slice(u);
    for i in 0..d {
        for j in i..d {
            phi.push(u[i] * u[j]);
        }
    }
    phi
}

/// Why a fit cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    #[error("{points} points cannot determine a quadratic in {dim} variables ({needed} coefficients); sample more variants")]
    TooFewPoints {
        points: usize,
        dim: usize,
        needed: usize,
    },
    #[error("the {points} points do not determine a quadratic in {dim} variables (its design matrix has rank {rank} of {needed}): the samples lie on a lower-dimensional set; sample the axes independently (lhs, sobol or random)")]
    Degenerate {
        points: usize,
        dim: usize,
        rank: usize,
        needed: usize,
    },
    #[error("the least-squares QP failed: {0}")]
    Qp(#[from] QpError),
}

/// Fits a quadratic to (u, y) by least squares, min ||Phi c - y||^2, solved with Clarabel;
/// with [`Convexity::DiagonalDominance`] the Hessian is constrained through auxiliary
/// t_ij >= |H_ij|, sum_j t_ij <= H_ii.
pub fn fit_quadratic(
    u: &[Vec<f64>],
    y: &[f64],
    convexity: Convexity,
) -> Result<Quadratic, FitError> {
    let d = u.first().map_or(0, Vec::len);
    let nc = coefficient_count(d);
    if u.len() < nc {
        return Err(FitError::TooFewPoints {
            points: u.len(),
            dim: d,
            needed: nc,
        });
    }
    // Centre and scale y so the QP is well conditioned whatever the metric's units.
    let mean = y.iter().sum::<f64>() / y.len() as f64;
    let spread = (y.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / y.len() as f64)
        .sqrt()
        .max(f64::MIN_POSITIVE.sqrt());
    let phi = DMatrix::from_fn(u.len(), nc, |r, c| basis(&u[r])[c]);
    let rank = nalgebra::SVD::try_new(
        phi.clone(),
        false,
        false,
        f64::EPSILON,
        HESSIAN_EIGEN_MAX_ITERATIONS,
    )
    .map_or(0, |svd| {
        let cut = RANK_TOLERANCE * svd.singular_values.max();
        svd.singular_values.iter().filter(|s| **s > cut).count()
    });
    if rank < nc {
        return Err(FitError::Degenerate {
            points: u.len(),
            dim: d,
            rank,
            needed: nc,
        });
    }
    let ys = DVector::from_iterator(y.len(), y.iter().map(|v| (v - mean) / spread));
    let pairs: Vec<(usize, usize)> = (0..d)
        .flat_map(|i| (i + 1..d).map(move |j| (i, j)))
        .collect();
    let na = match convexity {
        Convexity::Free => 0,
        Convexity::DiagonalDominance => pairs.len(),
    };
    let n = nc + na;
    let mut p = DMatrix::zeros(n, n);
    p.view_mut((0, 0), (nc, nc))
        .copy_from(&(phi.transpose() * &phi));
    let mut q = DVector::zeros(n);
    q.rows_mut(0, nc).copy_from(&(-(phi.transpose() * &ys)));
    let mut qp = QuadraticProgram::new(p, q);
    if convexity == Convexity::DiagonalDominance {
        // Index of coefficient u_i u_j (i <= j) in the basis.
        let index = |i: usize, j: usize| {
            let mut k = 1 + d;
            for a in 0..i {
                k += d - a;
            }
            k + (j - i)
        };
        // H_ij = c_ij (i < j), H_ii = 2 c_ii.
        for (a, &(i, j)) in pairs.iter().enumerate() {
            let mut row = vec![0.0; n];
            row[index(i, j)] = 1.0;
            row[nc + a] = -1.0;
            qp.push_le(&row, 0.0);
            row[index(i, j)] = -1.0;
            qp.push_le(&row, 0.0);
        }
        for i in 0..d {
            let mut row = vec![0.0; n];
            row[index(i, i)] = -2.0;
            for (a, &(k, l)) in pairs.iter().enumerate() {
                if k == i || l == i {
                    row[nc + a] = 1.0;
                }
            }
            qp.push_le(&row, 0.0);
        }
    }
    let sol = qp.solve()?;
    let c: Vec<f64> = sol.x[..nc].iter().map(|v| v * spread).collect();
    // Unpack u_i u_j (i <= j) in basis order: H_ii = 2 c_ii, H_ij = H_ji = c_ij.
    let mut h = DMatrix::zeros(d, d);
    let mut coefficients = c[1 + d..].iter();
    for i in 0..d {
        for j in i..d {
            let v = *coefficients.next().expect("basis size");
            if i == j {
                h[(i, i)] = 2.0 * v;
            } else {
                h[(i, j)] = v;
                h[(j, i)] = v;
            }
        }
    }
    let hessian = (0..d).map(|i| h.row(i).iter().copied().collect()).collect();
    Ok(Quadratic {
        c0: c[0] + mean,
        gradient: c[1..=d].to_vec(),
        hessian,
    })
}

/// How well a surrogate fits its data.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitQuality {
    pub points: usize,
    /// Coefficient of determination on the fitting data.
    pub r_squared: f64,
    /// Root-mean-square residual on the fitting data, metric units.
    pub rmse: f64,
    pub folds: usize,
    /// Root-mean-square error of k-fold cross-validated predictions, metric units.
    pub cv_rmse: f64,
    /// cv_rmse / RMS of the data about its mean (1: no better than the mean).
    pub cv_relative: f64,
}

/// R^2 and RMS residual of `model` on (u, y).
pub fn goodness(model: &Quadratic, u: &[Vec<f64>], y: &[f64]) -> (f64, f64) {
    let mean = y.iter().sum::<f64>() / y.len() as f64;
    let ss_tot: f64 = y.iter().map(|v| (v - mean).powi(2)).sum();
    let ss_res: f64 = u
        .iter()
        .zip(y)
        .map(|(x, v)| (model.eval(x) - v).powi(2))
        .sum();
    let r2 = if ss_tot > 0.0 {
        1.0 - ss_res / ss_tot
    } else {
        1.0
    };
    (r2, (ss_res / y.len() as f64).sqrt())
}

/// R^2 on the data and the k-fold cross-validated error; folds are assigned by a seeded hash
/// of the point index, so the split is reproducible and independent of the data's order.
pub fn fit_quality(
    model: &Quadratic,
    u: &[Vec<f64>],
    y: &[f64],
    convexity: Convexity,
    folds: usize,
    seed: u64,
) -> Result<FitQuality, FitError> {
    let (r_squared, rmse) = goodness(model, u, y);
    let mut order: Vec<usize> = (0..u.len()).collect();
    order.sort_by_key(|&i| mix64(seed ^ mix64(i as u64)));
    let mut fold_of = vec![0; u.len()];
    for (rank, &i) in order.iter().enumerate() {
        fold_of[i] = rank % folds;
    }
    let mut sq = 0.0;
    for f in 0..folds {
        let (train_u, train_y): (Vec<Vec<f64>>, Vec<f64>) = (0..u.len())
            .filter(|&i| fold_of[i] != f)
            .map(|i| (u[i].clone(), y[i]))
            .unzip();
        let m = fit_quadratic(&train_u, &train_y, convexity)?;
        sq += (0..u.len())
            .filter(|&i| fold_of[i] == f)
            .map(|i| (m.eval(&u[i]) - y[i]).powi(2))
            .sum::<f64>();
    }
    let cv_rmse = (sq / u.len() as f64).sqrt();
    let mean = y.iter().sum::<f64>() / y.len() as f64;
    let spread = (y.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / y.len() as f64).sqrt();
    Ok(FitQuality {
        points: u.len(),
        r_squared,
        rmse,
        folds,
        cv_rmse,
        cv_relative: if spread > 0.0 { cv_rmse / spread } else { 0.0 },
    })
}
