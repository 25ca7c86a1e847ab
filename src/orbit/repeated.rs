//! A periodic system seen over n of its periods, so that shooting finds its period-n orbits
//! (subharmonics: x(nT) = x0 with x(T) != x0) with the same Newton iteration, the same
//! switches and saltation, and multipliers of the n-period map.

use nalgebra::{SMatrix, SVector};

use super::PeriodicSystem;
use crate::solver::{OdeSystem, Switched};

/// `inner` with period `times` x its own.
pub struct Repeated<'a, S> {
    pub inner: &'a S,
    /// How many of the inner system's periods make one period here (1 or more).
    pub times: usize,
}

impl<S: OdeSystem<N>, const N: usize> OdeSystem<N> for Repeated<'_, S> {
    fn rhs(&self, t: f64, y: &SVector<f64, N>) -> SVector<f64, N> {
        self.inner.rhs(t, y)
    }

    fn jacobian(&self, t: f64, y: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        self.inner.jacobian(t, y)
    }
}

impl<S: Switched<N>, const N: usize> Switched<N> for Repeated<'_, S> {
    fn guard_count(&self) -> usize {
        self.inner.guard_count()
    }

    fn guard(&self, index: usize, t: f64, y: &SVector<f64, N>) -> f64 {
        self.inner.guard(index, t, y)
    }

    fn switch(&self, index: usize, rising: bool, t: f64, y: &mut SVector<f64, N>) {
        self.inner.switch(index, rising, t, y)
    }
}

impl<S: PeriodicSystem<N>, const N: usize> PeriodicSystem<N> for Repeated<'_, S> {
    fn period(&self) -> f64 {
        self.times.max(1) as f64 * self.inner.period()
    }

    fn enter(&self, t: f64, y: &SVector<f64, N>) {
        self.inner.enter(t, y)
    }

    fn guard_gradient(&self, index: usize, t: f64, y: &SVector<f64, N>) -> (SVector<f64, N>, f64) {
        self.inner.guard_gradient(index, t, y)
    }

    fn gauges(&self) -> Vec<SVector<f64, N>> {
        self.inner.gauges()
    }

    fn neutral_multipliers(&self) -> usize {
        self.inner.neutral_multipliers()
    }

    fn scale(&self) -> SVector<f64, N> {
        self.inner.scale()
    }

    fn jacobian_product(
        &self,
        t: f64,
        y: &SVector<f64, N>,
        x: &SMatrix<f64, N, N>,
    ) -> SMatrix<f64, N, N> {
        self.inner.jacobian_product(t, y, x)
    }
}
