//! Floquet multipliers of a monodromy matrix.

use nalgebra::{Complex, DMatrix, SMatrix};
use serde::Serialize;

/// Iteration cap of the Schur (and singular value) decomposition of a monodromy matrix.
pub const SCHUR_MAX_ITERATIONS: usize = 10_000;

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
pub(crate) fn floquet_multipliers<const N: usize>(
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

/// Which way a multiplier leaves the unit circle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Crossing {
    /// Real, through +1 (a fold or branch point).
    PlusOne,
    /// Real, through -1 (a period doubling).
    MinusOne,
    /// A complex pair (a torus bifurcation).
    Complex,
}

impl Crossing {
    fn of(re: f64, im: f64) -> Crossing {
        if im.abs() > 1e-9 * re.hypot(im) {
            Crossing::Complex
        } else if re > 0.0 {
            Crossing::PlusOne
        } else {
            Crossing::MinusOne
        }
    }
}

impl Multipliers {
    /// The non-neutral multipliers as (modulus, crossing kind).
    fn classified(&self) -> impl Iterator<Item = (f64, Crossing)> + '_ {
        self.values
            .iter()
            .enumerate()
            .filter(|(i, _)| !self.neutral.contains(i))
            .map(|(_, [re, im])| (re.hypot(*im), Crossing::of(*re, *im)))
    }

    /// The multipliers outside the unit circle: (real > 1, real < -1, complex pairs' members).
    pub fn outside(&self) -> (usize, usize, usize) {
        let mut out = (0, 0, 0);
        for (modulus, kind) in self.classified() {
            if modulus <= 1.0 {
                continue;
            }
            match kind {
                Crossing::PlusOne => out.0 += 1,
                Crossing::MinusOne => out.1 += 1,
                Crossing::Complex => out.2 += 1,
            }
        }
        out
    }

    /// The modulus of the multiplier of this kind nearest the unit circle, if any.
    pub(crate) fn nearest_circle(&self, kind: Crossing) -> Option<f64> {
        self.classified()
            .filter(|(_, k)| *k == kind)
            .map(|(m, _)| m)
            .min_by(|a, b| (a - 1.0).abs().total_cmp(&(b - 1.0).abs()))
    }
}

/// Where between two points (0 at `before`, 1 at `after`) a multiplier of `kind` crosses the
/// unit circle: its modulus interpolated linearly to 1, or the midpoint where a side has no
/// multiplier of that kind or the moduli do not bracket 1.
pub(crate) fn crossing_share(before: &Multipliers, after: &Multipliers, kind: Crossing) -> f64 {
    match (before.nearest_circle(kind), after.nearest_circle(kind)) {
        (Some(a), Some(b)) if (a - 1.0) * (b - 1.0) < 0.0 => (a - 1.0) / (a - b),
        _ => 0.5,
    }
}

#[cfg(test)]
mod tests {
    use super::{crossing_share, Crossing, Multipliers};

    fn real(values: &[f64]) -> Multipliers {
        Multipliers {
            values: values.iter().map(|v| [*v, 0.0]).collect(),
            max_modulus: values.iter().fold(0.0, |m, v| v.abs().max(m)),
            stable: values.iter().all(|v| v.abs() < 1.0),
            neutral: Vec::new(),
        }
    }

    #[test]
    fn a_crossing_sits_where_the_modulus_reaches_one_between_the_points() {
        // -0.9 to -1.3: the modulus reaches 1 a quarter of the way; the +0.5 is no doubling.
        let (before, after) = (real(&[0.5, -0.9]), real(&[0.5, -1.3]));
        let w = crossing_share(&before, &after, Crossing::MinusOne);
        assert!((w - 0.25).abs() < 1e-12, "{w}");
        // No multiplier of the kind on one side: the midpoint.
        assert_eq!(
            crossing_share(&real(&[0.5]), &after, Crossing::MinusOne),
            0.5
        );
    }
}
