//! Floquet multipliers of a monodromy matrix.

use nalgebra::{Complex, DMatrix, SMatrix};
use serde::Serialize;

/// Iteration cap of the Schur decomposition.
const SCHUR_MAX_ITERATIONS: usize = 10_000;

/// The multipliers and the stability verdict.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Multipliers {
    /// Every multiplier as (re, im), largest modulus first.
    pub values: Vec<[f64; 2]>,
    /// Largest modulus apart from the neutral ones.
    pub max_modulus: f64,
    /// max_modulus < 1.
    pub stable: bool,
    /// Indices into `values` of the neutral multipliers.
    #[serde(skip)]
    pub neutral: Vec<usize>,
}

/// Eigenvalues of `phi`, the `neutral` ones closest to 1 left out of the verdict; `None` when
/// the Schur decomposition does not converge.
pub fn floquet_multipliers<const N: usize>(
    phi: &SMatrix<f64, N, N>,
    neutral: usize,
) -> Option<Multipliers> {
    let d = DMatrix::from_column_slice(N, N, phi.as_slice());
    let schur = nalgebra::Schur::try_new(d, f64::EPSILON, SCHUR_MAX_ITERATIONS)?;
    let mut mu: Vec<Complex<f64>> = schur.complex_eigenvalues().iter().copied().collect();
    mu.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
    let mut by_distance: Vec<usize> = (0..mu.len()).collect();
    by_distance.sort_by(|&a, &b| (mu[a] - 1.0).norm().total_cmp(&(mu[b] - 1.0).norm()));
    let skip = &by_distance[..neutral.min(mu.len())];
    let max_modulus = (0..mu.len())
        .filter(|i| !skip.contains(i))
        .map(|i| mu[i].norm())
        .fold(0.0, f64::max);
    Some(Multipliers {
        values: mu.iter().map(|m| [m.re, m.im]).collect(),
        max_modulus,
        stable: max_modulus < 1.0,
        neutral: skip.to_vec(),
    })
}

impl Multipliers {
    /// The multipliers outside the unit circle: (real > 1, real < -1, complex pairs' members).
    pub fn outside(&self) -> (usize, usize, usize) {
        let mut out = (0, 0, 0);
        for (i, [re, im]) in self.values.iter().enumerate() {
            if re.hypot(*im) <= 1.0 || self.neutral.contains(&i) {
                continue;
            }
            if im.abs() > 1e-9 * re.hypot(*im) {
                out.2 += 1;
            } else if *re > 0.0 {
                out.0 += 1;
            } else {
                out.1 += 1;
            }
        }
        out
    }
}
