//! What a driving loop tells the run it serves: each output sample ([`OnSample`]) and each
//! accepted step with its interpolant ([`OnStep`]). Either may stop the run with a reason.

use std::ops::ControlFlow;

use nalgebra::SVector;

use super::DenseOutput;

/// Sees each output sample: its index on the grid, its time (s) and the state; `Break`
/// stops the run there with the reason given. Any such closure is one.
pub trait OnSample<const N: usize>:
    FnMut(usize, f64, &SVector<f64, N>) -> ControlFlow<String>
{
}

impl<const N: usize, F> OnSample<N> for F where
    F: FnMut(usize, f64, &SVector<f64, N>) -> ControlFlow<String>
{
}

/// Sees every accepted step: the state that ends it, then (if it wants the step) its
/// interval [t0, t1] (cut at a switch, so one smooth piece) and its interpolant.
pub trait OnStep<const N: usize> {
    /// The state at the end of an accepted step (before any switch), t in s; `Break` stops
    /// the run there with the reason given. The default sees nothing.
    #[inline]
    fn end(&mut self, _t: f64, _y: &SVector<f64, N>) -> ControlFlow<String> {
        ControlFlow::Continue(())
    }

    /// Whether [`Self::step`] wants the step [t0, t1]: a step not wanted is not handed over,
    /// so a stepper that builds its interpolant on demand (DOP853's three extra stages)
    /// builds none for it.
    fn wants(&self, t0: f64, t1: f64) -> bool;

    fn step<D: DenseOutput<N>>(&mut self, t0: f64, t1: f64, dense: &D);
}

/// No step observer.
impl<const N: usize> OnStep<N> for () {
    #[inline]
    fn wants(&self, _: f64, _: f64) -> bool {
        false
    }

    fn step<D: DenseOutput<N>>(&mut self, _: f64, _: f64, _: &D) {}
}

impl<const N: usize, T: OnStep<N>> OnStep<N> for &mut T {
    #[inline]
    fn end(&mut self, t: f64, y: &SVector<f64, N>) -> ControlFlow<String> {
        (**self).end(t, y)
    }

    #[inline]
    fn wants(&self, t0: f64, t1: f64) -> bool {
        (**self).wants(t0, t1)
    }

    #[inline]
    fn step<D: DenseOutput<N>>(&mut self, t0: f64, t1: f64, dense: &D) {
        (**self).step(t0, t1, dense);
    }
}
