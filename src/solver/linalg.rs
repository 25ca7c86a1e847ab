//! LU factorisation with partial pivoting for any static size (nalgebra's own LU needs
//! type-level dimension bounds that a const-generic stepper cannot name).

use nalgebra::{SMatrix, SVector};

/// P A = L U, stored compactly: U on and above the diagonal, L (unit diagonal) below it.
#[derive(Debug, Clone)]
pub struct DenseLu<const N: usize> {
    lu: SMatrix<f64, N, N>,
    perm: [usize; N],
}

impl<const N: usize> DenseLu<N> {
    /// Factorises `a`; `None` when a pivot is exactly zero (a singular matrix).
    pub fn new(a: SMatrix<f64, N, N>) -> Option<Self> {
        let mut lu = a;
        let mut perm: [usize; N] = std::array::from_fn(|i| i);
        for k in 0..N {
            let p = (k..N).max_by(|&i, &j| lu[(i, k)].abs().total_cmp(&lu[(j, k)].abs()))?;
            if lu[(p, k)] == 0.0 {
                return None;
            }
            if p != k {
                lu.swap_rows(p, k);
                perm.swap(p, k);
            }
            let pivot = lu[(k, k)];
            for i in k + 1..N {
                let l = lu[(i, k)] / pivot;
                lu[(i, k)] = l;
                for j in k + 1..N {
                    lu[(i, j)] -= l * lu[(k, j)];
                }
            }
        }
        Some(DenseLu { lu, perm })
    }

    /// Solves A x = b.
    pub fn solve(&self, b: &SVector<f64, N>) -> SVector<f64, N> {
        let mut x = SVector::<f64, N>::from_fn(|i, _| b[self.perm[i]]);
        for i in 0..N {
            for j in 0..i {
                x[i] -= self.lu[(i, j)] * x[j];
            }
        }
        for i in (0..N).rev() {
            for j in i + 1..N {
                x[i] -= self.lu[(i, j)] * x[j];
            }
            x[i] /= self.lu[(i, i)];
        }
        x
    }
}
