//! Periodic orbits of piecewise-smooth, time-periodic systems: Newton shooting with the
//! monodromy matrix from the variational equations ([`shooting`]), their Floquet multipliers,
//! and pseudo-arclength continuation in a parameter with fold, period-doubling and torus
//! detection ([`continuation`]); period-n orbits by shooting over n periods ([`Repeated`]).
//! Generic over the system: the gearbox with backlash is one
//! ([`crate::model::ContactSystem`]), a one-DOF clearance oscillator in the tests another.

mod continuation;
mod corrector;
mod multipliers;
mod repeated;
mod shooting;
mod variational;

use nalgebra::SVector;

use crate::solver::Switched;

pub(crate) use continuation::continue_both_ways;
pub use continuation::{
    continue_orbit, Bifurcation, BifurcationKind, Branch, BranchEnd, BranchPoint,
    ContinuationOptions,
};
pub(crate) use multipliers::floquet_multipliers;
pub use multipliers::{Multipliers, SCHUR_MAX_ITERATIONS};
pub use repeated::{settle, shoot_period, Repeated, Settled, REPEATS};
pub use shooting::scaled_rms;
pub use shooting::{
    flow, flow_with_monodromy, shoot, FlowError, Orbit, ShootingError, ShootingOptions,
    ShootingStatus,
};
pub use variational::Variational;

/// A [`Switched`] system whose field repeats with a period, so that it may have periodic
/// orbits.
pub trait PeriodicSystem<const N: usize>: Switched<N> {
    /// The period T of the field, s.
    fn period(&self) -> f64;
    /// Makes the piece that the state (t, y) lies in the active one.
    fn enter(&self, t: f64, y: &SVector<f64, N>);
    /// Gradient of guard `index` in y, and its partial derivative in t, at (t, y): the normal
    /// of the switching surface, which the saltation matrix needs.
    fn guard_gradient(&self, index: usize, t: f64, y: &SVector<f64, N>) -> (SVector<f64, N>, f64);
    /// Rows c with c . x0 = 0 that pick one orbit out of a family of equivalent ones (for the
    /// gearbox: no rigid-body angle offset, no rigid-body momentum). None by default.
    fn gauges(&self) -> Vec<SVector<f64, N>> {
        Vec::new()
    }
    /// The representative of the states equivalent to `x` (for the gearbox: x turned back by
    /// its rigid-body angle offset, which changes no deflection and so no motion), so that
    /// two states of one motion compare equal whatever turn they carry. `x` by default.
    fn canonical(&self, x: &SVector<f64, N>) -> SVector<f64, N> {
        *x
    }
    /// How many multipliers are exactly 1 by construction (the neutral directions the gauges
    /// remove); they are left out of the stability verdict.
    fn neutral_multipliers(&self) -> usize {
        0
    }
    /// Typical size of each state component in its unit: the scale of convergence tests.
    fn scale(&self) -> SVector<f64, N>;
    /// J(t, y) X for the columns of X stacked in `columns` (N each), written to `out`: the
    /// variational equations' right-hand side. A system with a sparse or structured
    /// Jacobian overrides it (the product is most of a variational step's work).
    fn jacobian_product(&self, t: f64, y: &SVector<f64, N>, columns: &[f64], out: &mut [f64]) {
        let j = self.jacobian(t, y);
        for (c, o) in columns.chunks_exact(N).zip(out.chunks_exact_mut(N)) {
            o.copy_from_slice((j * SVector::<f64, N>::from_column_slice(c)).as_slice());
        }
    }
    /// Directions d of x0 whose sensitivity X(duration) d is known without integrating, as
    /// (d, X(duration) d), with d invariant under every switch's saltation (for the gearbox:
    /// the rigid-body rotation and spin). The variational equations then carry fewer
    /// columns. None by default.
    fn known_sensitivities(&self, duration: f64) -> Vec<(SVector<f64, N>, SVector<f64, N>)> {
        let _ = duration;
        Vec::new()
    }
}
