//! Ordinary Kriging (constant mean, anisotropic squared-exponential correlation, hyperparameters
//! by maximum likelihood) through egobox-gp, its k-fold cross-validation, and the expected
//! improvement of a minimisation (Jones, Schonlau and Welch, J. Global Optim. 13, 1998).

use crate::util::error_kind::ErrorKind;
use egobox_gp::correlation_models::SquaredExponentialCorr;
use egobox_gp::mean_models::ConstantMean;
use egobox_gp::{GaussianProcess, ThetaTuning};
use linfa::prelude::*;
use ndarray::{Array1, Array2};
use serde::Serialize;

/// Likelihood-optimization restarts of a fit (egobox-gp's default is 10; the design space
/// is small and scaled, so fewer suffice).
const LIKELIHOOD_STARTS: usize = 4;
/// Bounds of each correlation length parameter theta on the [-1, 1] scaled axes.
const THETA_BOUNDS: (f64, f64) = (1e-3, 1e3);
/// Initial theta of every axis.
const THETA_INIT: f64 = 1.0;
/// Diagonal regularisation of the correlation matrix (relative), for near-duplicate points.
const NUGGET: f64 = 1e-10;

type Gp = GaussianProcess<f64, ConstantMean, SquaredExponentialCorr>;

/// A fitted Kriging model of z over scaled design points.
pub struct Kriging {
    gp: Gp,
    /// The fitted correlation parameters, one per axis.
    pub theta: Vec<f64>,
}

/// How well a Kriging model predicts points it was not fitted to.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct KrigingQuality {
    pub points: usize,
    pub folds: usize,
    /// Predictive coefficient Q2 = 1 - PRESS / TSS over the folds (1 is perfect).
    #[serde(with = "crate::util::json_float")]
    pub q2: f64,
    /// Root mean square of the fold predictions' errors, in the fitted units.
    #[serde(with = "crate::util::json_float")]
    pub cv_rmse: f64,
    pub theta: Vec<f64>,
}

/// Why a Kriging fit failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KrigingError {
    #[error("Kriging needs at least {needed} points for {dims} design variables, got {got}")]
    TooFewPoints {
        needed: usize,
        dims: usize,
        got: usize,
    },
    #[error("Kriging fit failed: {0}")]
    Fit(String),
    #[error("the metric value {value} has no logarithm; set `transform = \"none\"` in [optimize]")]
    Transform { value: f64 },
    #[error("true values were told with no proposals asked; ask first")]
    NothingAsked,
    #[error("{got} true values were told for {expected} designs asked; tell one per design, in the order asked")]
    WrongCount { expected: usize, got: usize },
    #[error("interrupted; the state of the last full round is kept (gearsweep optimize --resume goes on from it)")]
    Interrupted,
}

impl KrigingError {
    /// A fit that failed found no answer; the rest are the request's (too small a study, a
    /// metric with no logarithm, values told out of turn) or its interruption.
    pub fn kind(&self) -> ErrorKind {
        match self {
            KrigingError::Fit(_) | KrigingError::Interrupted => ErrorKind::NoAnswer,
            _ => ErrorKind::BadInput,
        }
    }
}

fn matrix(u: &[Vec<f64>]) -> Array2<f64> {
    let d = u.first().map_or(0, Vec::len);
    Array2::from_shape_fn((u.len(), d), |(i, j)| u[i][j])
}

impl Kriging {
    /// Fits z(u); `theta` fixes the correlation parameters instead of estimating them.
    pub fn fit(u: &[Vec<f64>], z: &[f64], theta: Option<&[f64]>) -> Result<Kriging, KrigingError> {
        let d = u.first().map_or(0, Vec::len);
        if u.len() < d + 2 {
            return Err(KrigingError::TooFewPoints {
                needed: d + 2,
                dims: d,
                got: u.len(),
            });
        }
        let tuning = match theta {
            Some(t) => ThetaTuning::Fixed(Array1::from_vec(t.to_vec())),
            None => ThetaTuning::Full {
                init: Array1::from_elem(d, THETA_INIT),
                bounds: Array1::from_elem(d, THETA_BOUNDS),
            },
        };
        let gp = Gp::params(ConstantMean::default(), SquaredExponentialCorr::default())
            .theta_tuning(tuning)
            .n_start(LIKELIHOOD_STARTS)
            .nugget(NUGGET)
            .fit(&Dataset::new(matrix(u), Array1::from_vec(z.to_vec())))
            .map_err(|e| KrigingError::Fit(e.to_string()))?;
        let theta = gp.theta().to_vec();
        Ok(Kriging { gp, theta })
    }

    /// Mean and standard deviation of the prediction at each point.
    pub fn predict(&self, points: &[Vec<f64>]) -> Vec<(f64, f64)> {
        if points.is_empty() {
            return Vec::new();
        }
        match self.gp.predict_valvar(&matrix(points)) {
            Ok((mean, var)) => mean
                .iter()
                .zip(var.iter())
                .map(|(m, v)| (*m, v.max(0.0).sqrt()))
                .collect(),
            Err(_) => vec![(f64::NAN, f64::NAN); points.len()],
        }
    }

    /// k-fold cross-validation with this model's correlation parameters held (refitting them
    /// per fold would cost a full fit each and measure the same thing).
    pub fn quality(&self, u: &[Vec<f64>], z: &[f64], folds: usize) -> KrigingQuality {
        let n = u.len();
        let folds = folds.clamp(2, n.max(2));
        let mean = z.iter().sum::<f64>() / n as f64;
        let (mut press, mut tss, mut counted) = (0.0, 0.0, 0);
        for fold in 0..folds {
            let (mut train_u, mut train_z, mut test) = (Vec::new(), Vec::new(), Vec::new());
            for i in 0..n {
                if i % folds == fold {
                    test.push(i);
                } else {
                    train_u.push(u[i].clone());
                    train_z.push(z[i]);
                }
            }
            let Ok(model) = Kriging::fit(&train_u, &train_z, Some(&self.theta)) else {
                continue;
            };
            let points: Vec<Vec<f64>> = test.iter().map(|&i| u[i].clone()).collect();
            for (&i, (m, _)) in test.iter().zip(model.predict(&points)) {
                if m.is_finite() {
                    press += (z[i] - m).powi(2);
                    tss += (z[i] - mean).powi(2);
                    counted += 1;
                }
            }
        }
        KrigingQuality {
            points: n,
            folds,
            q2: if tss > 0.0 {
                1.0 - press / tss
            } else {
                f64::NAN
            },
            cv_rmse: (press / counted.max(1) as f64).sqrt(),
            theta: self.theta.clone(),
        }
    }
}

/// The expected improvement below `best` of a normal prediction (mean, sd):
/// (best - mean) Phi(t) + sd phi(t), t = (best - mean) / sd; max(best - mean, 0) when sd = 0.
pub fn expected_improvement(best: f64, mean: f64, sd: f64) -> f64 {
    let gain = best - mean;
    if sd.is_nan() || sd <= 0.0 {
        return gain.max(0.0);
    }
    let t = gain / sd;
    gain * normal_cdf(t) + sd * normal_pdf(t)
}

fn normal_pdf(t: f64) -> f64 {
    (-0.5 * t * t).exp() / (2.0 * std::f64::consts::PI).sqrt()
}

/// Phi(t) = erfc(-t / sqrt 2) / 2.
fn normal_cdf(t: f64) -> f64 {
    0.5 * libm::erfc(-t / std::f64::consts::SQRT_2)
}
