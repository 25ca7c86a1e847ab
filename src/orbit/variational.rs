//! The state and its sensitivity X = d x(t) / d x(0) integrated together: x' = f(t, x),
//! X' = J(t, x) X, X(0) = 1. At a switch X jumps by the saltation matrix
//! S = 1 + (f+ - f-) n^T / (n . f- + dh/dt), n the guard's gradient (Leine and Nijmeijer,
//! "Dynamics and bifurcations of non-smooth mechanical systems", 2004, eq. 3.61).
//!
//! For the gearbox with backlash the elastic mesh force is continuous across a switch
//! (k s vanishes at s = 0, and k (s + b) at s = -b), so without mesh damping f+ = f- and
//! S = 1: no saltation term is needed. The mesh damper c s' acts only in contact, so with
//! damping the field jumps by c s' at the switch and S corrects the monodromy matrix.
//!
//! Directions whose flow the system knows exactly ([`PeriodicSystem::known_sensitivities`]:
//! the gearbox's rigid-body rotation and spin) are not integrated: with C of the N columns
//! carried, the packed state has M = N (C + 1) components, and X(T) is rebuilt from the
//! carried columns and the known images.

use std::marker::PhantomData;

use nalgebra::{SMatrix, SVector};

use super::PeriodicSystem;
use crate::solver::{OdeSystem, Switched};

/// The variational system of `S` on the packed state [x; X d_1; ...; X d_C], size
/// M = N (C + 1) (checked when built: const generics cannot compute it).
pub struct Variational<'a, S, const N: usize, const M: usize> {
    sys: &'a S,
    /// The directions d_j integrated: coordinate vectors, all but the known directions'
    /// pivots.
    carried: Vec<SVector<f64, N>>,
    /// The directions whose flow is known, with their images X(T) d.
    known: Vec<(SVector<f64, N>, SVector<f64, N>)>,
    _size: PhantomData<[(); M]>,
}

/// Coordinate vectors that complete `known` (linearly independent) to a basis: for each
/// known direction, eliminated against the earlier ones, its largest component's index is
/// left out.
fn complement<const N: usize>(known: &[SVector<f64, N>]) -> Vec<SVector<f64, N>> {
    let mut pivots: Vec<usize> = Vec::new();
    let mut reduced: Vec<SVector<f64, N>> = Vec::new();
    for d in known {
        let mut r = *d;
        for (&p, e) in pivots.iter().zip(&reduced) {
            r -= e * (r[p] / e[p]);
        }
        let pivot = (0..N)
            .filter(|i| !pivots.contains(i))
            .max_by(|&a, &b| r[a].abs().total_cmp(&r[b].abs()))
            .expect("fewer known directions than components");
        pivots.push(pivot);
        reduced.push(r);
    }
    (0..N)
        .filter(|i| !pivots.contains(i))
        .map(|i| SVector::<f64, N>::from_fn(|r, _| if r == i { 1.0 } else { 0.0 }))
        .collect()
}

impl<'a, S: PeriodicSystem<N>, const N: usize, const M: usize> Variational<'a, S, N, M> {
    /// Columns carried.
    const CARRIED: usize = M / N - 1;

    /// The variational system of `sys` over `duration` (the flow's length, which the known
    /// images depend on). Panics unless M = N (C + 1) with at least N - C known directions.
    pub fn new(sys: &'a S, duration: f64) -> Self {
        assert!(
            M.is_multiple_of(N) && Self::CARRIED <= N,
            "the packed size must be N (C + 1), C <= N"
        );
        let mut known = sys.known_sensitivities(duration);
        let need = N - Self::CARRIED;
        assert!(
            known.len() >= need,
            "{need} directions must be known to carry {} columns, the system knows {}",
            Self::CARRIED,
            known.len()
        );
        known.truncate(need);
        let directions: Vec<SVector<f64, N>> = known.iter().map(|(d, _)| *d).collect();
        Variational {
            sys,
            carried: complement(&directions),
            known,
            _size: PhantomData,
        }
    }

    /// [x; X(0) d_j] packed, X(0) = 1.
    pub fn start(&self, x: &SVector<f64, N>) -> SVector<f64, M> {
        let mut y = SVector::<f64, M>::zeros();
        y.as_mut_slice()[..N].copy_from_slice(x.as_slice());
        for (j, d) in self.carried.iter().enumerate() {
            y.as_mut_slice()[N * (j + 1)..N * (j + 2)].copy_from_slice(d.as_slice());
        }
        y
    }

    /// (x, X) of a packed state: X = [X d_j, images] [d_j, known]^-1.
    pub(crate) fn unpack(&self, y: &SVector<f64, M>) -> (SVector<f64, N>, SMatrix<f64, N, N>) {
        let x = SVector::from_column_slice(&y.as_slice()[..N]);
        if self.known.is_empty() {
            return (x, SMatrix::from_column_slice(&y.as_slice()[N..]));
        }
        let mut images = SMatrix::<f64, N, N>::zeros();
        let mut directions = SMatrix::<f64, N, N>::zeros();
        for (j, d) in self.carried.iter().enumerate() {
            images
                .column_mut(j)
                .copy_from_slice(&y.as_slice()[N * (j + 1)..N * (j + 2)]);
            directions.set_column(j, d);
        }
        for (i, (d, image)) in self.known.iter().enumerate() {
            let j = self.carried.len() + i;
            images.set_column(j, image);
            directions.set_column(j, d);
        }
        let inverse = directions
            .try_inverse()
            .expect("the carried and known directions form a basis");
        (x, images * inverse)
    }
}

impl<S: PeriodicSystem<N>, const N: usize, const M: usize> OdeSystem<M>
    for Variational<'_, S, N, M>
{
    fn rhs(&self, t: f64, y: &SVector<f64, M>) -> SVector<f64, M> {
        let (head, columns) = y.as_slice().split_at(N);
        let x = SVector::<f64, N>::from_column_slice(head);
        let mut out = SVector::<f64, M>::zeros();
        let (out_head, out_columns) = out.as_mut_slice().split_at_mut(N);
        out_head.copy_from_slice(self.sys.rhs(t, &x).as_slice());
        self.sys.jacobian_product(t, &x, columns, out_columns);
        out
    }

    /// Block diagonal [J, J, ..., J]: exact when J does not depend on x within a piece (the
    /// gearbox with time-phased meshes); only implicit methods use it.
    fn jacobian(&self, t: f64, y: &SVector<f64, M>) -> SMatrix<f64, M, M> {
        let x = SVector::<f64, N>::from_column_slice(&y.as_slice()[..N]);
        let j = self.sys.jacobian(t, &x);
        let mut out = SMatrix::<f64, M, M>::zeros();
        for block in 0..M / N {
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

    /// The guards read x alone.
    fn guard_components(&self) -> usize {
        N
    }

    fn guard(&self, index: usize, t: f64, y: &SVector<f64, M>) -> f64 {
        let x = SVector::<f64, N>::from_column_slice(&y.as_slice()[..N]);
        self.sys.guard(index, t, &x)
    }

    /// The state switches piece; each carried column X d_j jumps to S X d_j. (The known
    /// directions are the system's to keep invariant: their images assume S d = d.)
    fn switch(&self, index: usize, rising: bool, t: f64, y: &mut SVector<f64, M>) {
        let (head, columns) = y.as_mut_slice().split_at_mut(N);
        let mut x = SVector::<f64, N>::from_column_slice(head);
        let before = self.sys.rhs(t, &x);
        self.sys.switch(index, rising, t, &mut x);
        head.copy_from_slice(x.as_slice());
        let after = self.sys.rhs(t, &x);
        let jump = after - before;
        if jump.iter().all(|v| *v == 0.0) {
            return;
        }
        let (n, dt) = self.sys.guard_gradient(index, t, &x);
        let denominator = n.dot(&before) + dt;
        for column in columns.chunks_exact_mut(N) {
            let c = SVector::<f64, N>::from_column_slice(column);
            let salted = c + jump * (n.dot(&c) / denominator);
            column.copy_from_slice(salted.as_slice());
        }
    }
}
