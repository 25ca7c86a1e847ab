//! A run's divergence guard, and what a run watches at each accepted step: the guard on the
//! step's end state, and the window's tooth force extremes on its interpolant.

use std::ops::ControlFlow;

use super::forces::ForceExtremes;
use crate::model::{Dof, Gearbox, State, StaticLoads, N_DOF, N_STATE};
use crate::solver::{DenseOutput, OnStep};

/// Stops a run whose state leaves the bounded region: a mesh deflection departing from its
/// static value, or a speed deviation exceeding its nominal speed, by more than `factor`
/// times.
#[derive(Debug, Clone, Copy)]
pub(super) struct DivergenceGuard {
    /// Each mesh's static deflection, m.
    static_deflection: [f64; 2],
    /// Each mesh's largest departure from it, m: `factor` times its size.
    deflection_limit: [f64; 2],
    /// Each inertia's nominal speed, rad/s.
    nominal_speeds: [f64; N_DOF],
    /// Each inertia's largest speed deviation, rad/s: `factor` times its nominal speed.
    speed_limit: [f64; N_DOF],
    /// The multiple of the static deflection or nominal speed counted as divergence.
    factor: f64,
}

impl DivergenceGuard {
    pub fn new(gearbox: &Gearbox, static_loads: &StaticLoads, factor: f64) -> DivergenceGuard {
        let nominal = gearbox.nominal_speeds();
        let static_deflection = static_loads.mesh_deflection;
        DivergenceGuard {
            static_deflection,
            deflection_limit: static_deflection.map(|d| factor * d.abs()),
            nominal_speeds: std::array::from_fn(|i| nominal[i]),
            speed_limit: std::array::from_fn(|i| factor * nominal[i].abs()),
            factor,
        }
    }

    /// Why the state at `t` (s) counts as diverged, if it does. Kept out of line: inlined
    /// into the lanes' loop, it tipped the compiler out of vectorising the lanes' stages
    /// (measured: 1.3x more instructions for a lanes sweep).
    #[inline(never)]
    pub fn diverged(&self, gearbox: &Gearbox, t: f64, x: &State) -> Option<String> {
        let q = &x.as_slice()[..N_DOF];
        let mut bounded = true;
        for (i, mesh) in gearbox.meshes().iter().enumerate() {
            bounded &= within(
                (mesh.deflection(q) - self.static_deflection[i]).abs(),
                self.deflection_limit[i],
            );
        }
        for d in 0..N_DOF {
            bounded &= within(x[N_DOF + d].abs(), self.speed_limit[d]);
        }
        if bounded {
            None
        } else {
            Some(self.reason(gearbox, t, x))
        }
    }

    /// What diverged in the state at `t`, s: the first mesh or speed over its limit.
    #[cold]
    fn reason(&self, gearbox: &Gearbox, t: f64, x: &State) -> String {
        let q = &x.as_slice()[..N_DOF];
        for (i, mesh) in gearbox.meshes().iter().enumerate() {
            let delta = mesh.deflection(q);
            if !within(
                (delta - self.static_deflection[i]).abs(),
                self.deflection_limit[i],
            ) {
                return format!(
                    "mesh {} deflection {delta:.3e} m departs from its static value {:.3e} m \
                     by more than {}x at t = {t:.6} s",
                    i + 1,
                    self.static_deflection[i],
                    self.factor
                );
            }
        }
        let d = Dof::ALL
            .into_iter()
            .find(|d| !within(x[N_DOF + d.index()].abs(), self.speed_limit[d.index()]))
            .expect("a check failed");
        format!(
            "{} speed deviates from its nominal {:.3} rad/s by {:.3e} rad/s (more than {}x) \
             at t = {t:.6} s",
            d.name(),
            self.nominal_speeds[d.index()].abs(),
            x[N_DOF + d.index()],
            self.factor
        )
    }
}

/// `value` is within `limit`; false for NaN, so a non-finite state counts as diverged.
#[inline(always)]
fn within(value: f64, limit: f64) -> bool {
    value <= limit
}

/// What a run watches at every accepted step: the guard on the state that ends it (exact,
/// with no interpolation, so the transient's output samples need not be made at all), and
/// the window's tooth force extremes on the steps that reach into the window.
pub(super) struct StepWatch<'g> {
    gearbox: &'g Gearbox,
    guard: DivergenceGuard,
    pub forces: ForceExtremes<'g>,
}

impl<'g> StepWatch<'g> {
    pub fn new(gearbox: &'g Gearbox, guard: DivergenceGuard, forces: ForceExtremes<'g>) -> Self {
        StepWatch {
            gearbox,
            guard,
            forces,
        }
    }
}

impl OnStep<N_STATE> for StepWatch<'_> {
    #[inline]
    fn end(&mut self, t: f64, y: &State) -> ControlFlow<String> {
        match self.guard.diverged(self.gearbox, t, y) {
            Some(reason) => ControlFlow::Break(reason),
            None => ControlFlow::Continue(()),
        }
    }

    #[inline]
    fn wants(&self, t0: f64, t1: f64) -> bool {
        self.forces.wants(t0, t1)
    }

    fn step<D: DenseOutput<N_STATE>>(&mut self, t0: f64, t1: f64, dense: &D) {
        self.forces.step(t0, t1, dense);
    }
}
