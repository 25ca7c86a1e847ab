//! The state and its sensitivity X = d x(t) / d x(0) integrated together: x' = f(t, x),
//! X' = J(t, x) X, X(0) = 1. At a switch X jumps by the saltation matrix
//! S = 1 + (f+ - f-) n^T / (n . f- + dh/dt), n the guard's gradient (Leine and Nijmeijer,
//! "Dynamics and bifurcations of non-smooth mechanical systems", 2004, eq. 3.61).
//!
//! For the gearbox with backlash the elastic mesh force is continuous across a switch
//! (k s vanishes at s = 0, and k (s + b) at s = -b), so without mesh damping f+ = f- and
//! S = 1: no saltation term is needed. The mesh damper c s' acts only in contact, so with
//! damping the field jumps by c s' at the switch and S corrects the monodromy matrix.

use std::marker::PhantomData;

use nalgebra::{SMatrix, SVector};

use super::PeriodicSystem;
use crate::solver::{OdeSystem, Switched};

/// The variational system of `S` on the packed state [x; X column by column], size
/// M = N (N + 1) (checked when built: const generics cannot compute it).
pub struct Variational<'a, S, const N: usize, const M: usize> {
    sys: &'a S,
    _size: PhantomData<[(); M]>,
}

impl<'a, S: PeriodicSystem<N>, const N: usize, const M: usize> Variational<'a, S, N, M> {
    pub fn new(sys: &'a S) -> Self {
        assert_eq!(M, N * (N + 1), "the packed size must be N (N + 1)");
        Variational {
            sys,
            _size: PhantomData,
        }
    }

    /// [x; X] packed.
    pub fn pack(x: &SVector<f64, N>, m: &SMatrix<f64, N, N>) -> SVector<f64, M> {
        let mut y = SVector::<f64, M>::zeros();
        y.as_mut_slice()[..N].copy_from_slice(x.as_slice());
        y.as_mut_slice()[N..].copy_from_slice(m.as_slice());
        y
    }

    /// (x, X) unpacked.
    pub fn unpack(y: &SVector<f64, M>) -> (SVector<f64, N>, SMatrix<f64, N, N>) {
        (
            SVector::from_column_slice(&y.as_slice()[..N]),
            SMatrix::from_column_slice(&y.as_slice()[N..]),
        )
    }
}

impl<S: PeriodicSystem<N>, const N: usize, const M: usize> OdeSystem<M>
    for Variational<'_, S, N, M>
{
    fn rhs(&self, t: f64, y: &SVector<f64, M>) -> SVector<f64, M> {
        let (x, m) = Self::unpack(y);
        let f = self.sys.rhs(t, &x);
        Self::pack(&f, &self.sys.jacobian_product(t, &x, &m))
    }

    /// Block diagonal [J, J, ..., J]: exact when J does not depend on x within a piece (the
    /// gearbox with time-phased meshes); only implicit methods use it.
    fn jacobian(&self, t: f64, y: &SVector<f64, M>) -> SMatrix<f64, M, M> {
        let x = SVector::<f64, N>::from_column_slice(&y.as_slice()[..N]);
        let j = self.sys.jacobian(t, &x);
        let mut out = SMatrix::<f64, M, M>::zeros();
        for block in 0..=N {
            out.fixed_view_mut::<N, N>(block * N, block * N)
                .copy_from(&j);
        }
        out
    }
}

impl<S: PeriodicSystem<N>, const N: usize, const M: usize> Switched<M>
    for Variational<'_, S, N, M>
{
    fn guard_count(&self) -> usize {
        self.sys.guard_count()
    }

    fn guard(&self, index: usize, t: f64, y: &SVector<f64, M>) -> f64 {
        let x = SVector::<f64, N>::from_column_slice(&y.as_slice()[..N]);
        self.sys.guard(index, t, &x)
    }

    fn switch(&self, index: usize, rising: bool, t: f64, y: &mut SVector<f64, M>) {
        let (mut x, m) = Self::unpack(y);
        let before = self.sys.rhs(t, &x);
        self.sys.switch(index, rising, t, &mut x);
        let after = self.sys.rhs(t, &x);
        let jump = after - before;
        let m = if jump.iter().all(|v| *v == 0.0) {
            m
        } else {
            let (n, dt) = self.sys.guard_gradient(index, t, &x);
            let saltation =
                SMatrix::<f64, N, N>::identity() + jump * n.transpose() / (n.dot(&before) + dt);
            saltation * m
        };
        *y = Self::pack(&x, &m);
    }
}
