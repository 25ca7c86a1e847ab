//! The peak tooth forces of a run, read from the dense output: each accepted step (cut at
//! every contact change, so on one piece) probed and its peak refined
//! ([`crate::solver::extremes`]), so a peak between output samples is not missed.

use crate::model::{Gearbox, N_STATE};
use crate::solver::extremes::{probe_times, refine_max, PROBES};
use crate::solver::{DenseOutput, OnStep};

/// The tooth forces' extremes over a run, from every step's interpolant (each step on one
/// contact piece, so the force is smooth on it): the peak between two output samples is
/// not missed, whatever the sampling.
pub struct ForceExtremes<'a> {
    gearbox: &'a Gearbox,
    /// Only the steps' parts inside [from, to], s, are seen (a run's steady window).
    from: f64,
    to: f64,
    /// Largest tooth force of each mesh, N.
    pub max: [f64; 2],
    /// Smallest, N.
    pub min: [f64; 2],
}

impl<'a> ForceExtremes<'a> {
    pub fn new(gearbox: &'a Gearbox) -> ForceExtremes<'a> {
        Self::after(gearbox, f64::NEG_INFINITY)
    }

    /// The extremes over the steps' parts after `from`, s.
    pub fn after(gearbox: &'a Gearbox, from: f64) -> ForceExtremes<'a> {
        Self::within(gearbox, from, f64::INFINITY)
    }

    /// The extremes over the steps' parts inside [`from`, `to`], s (a run's steady window).
    pub fn within(gearbox: &'a Gearbox, from: f64, to: f64) -> ForceExtremes<'a> {
        ForceExtremes {
            gearbox,
            from,
            to,
            max: [f64::NEG_INFINITY; 2],
            min: [f64::INFINITY; 2],
        }
    }
}

impl OnStep<N_STATE> for ForceExtremes<'_> {
    /// The step's state is evaluated once at the probes, for both meshes and both extremes;
    /// only a bracket that may hold a new extreme is refined.
    fn step<D: DenseOutput<N_STATE>>(&mut self, t0: f64, t1: f64, dense: &D) {
        let (t0, t1) = (t0.max(self.from), t1.min(self.to));
        if t1 <= t0 {
            return;
        }
        let times = probe_times(t0, t1);
        let states = times.map(|t| dense.eval(t));
        for i in 0..2 {
            let force = |t: f64| self.gearbox.tooth_force(i, t, &dense.eval(t));
            let probed: [f64; PROBES] =
                std::array::from_fn(|k| self.gearbox.tooth_force(i, times[k], &states[k]));
            let high = refine_max(force, &times, &probed, self.max[i]);
            let low = -refine_max(|t| -force(t), &times, &probed.map(|v| -v), -self.min[i]);
            self.max[i] = self.max[i].max(high);
            self.min[i] = self.min[i].min(low);
        }
    }
}
