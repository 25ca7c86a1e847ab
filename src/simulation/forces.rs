//! The peak tooth forces of a run, read from the dense output: each accepted step (cut at
//! every contact change, so on one piece) probed and its peak refined
//! ([`crate::solver::step_max`]), so a peak between output samples is not missed.

use crate::model::{Gearbox, N_STATE};
use crate::solver::{step_max, DenseOutput, OnStep};

/// The tooth forces' extremes over a run, from every step's interpolant (each step on one
/// contact piece, so the force is smooth on it): the peak between two output samples is
/// not missed, whatever the sampling.
pub struct ForceExtremes<'a> {
    gearbox: &'a Gearbox,
    /// Steps (or their parts) before this time are not counted, s.
    from_s: f64,
    /// Largest tooth force of each mesh, N.
    pub max: [f64; 2],
    /// Smallest, N.
    pub min: [f64; 2],
}

impl<'a> ForceExtremes<'a> {
    pub fn new(gearbox: &'a Gearbox) -> ForceExtremes<'a> {
        Self::from_time(gearbox, f64::NEG_INFINITY)
    }

    /// Counting only from `from_s` on (a run's analysis window), s.
    pub fn from_time(gearbox: &'a Gearbox, from_s: f64) -> ForceExtremes<'a> {
        ForceExtremes {
            gearbox,
            from_s,
            max: [f64::NEG_INFINITY; 2],
            min: [f64::INFINITY; 2],
        }
    }
}

impl OnStep<N_STATE> for ForceExtremes<'_> {
    fn step<D: DenseOutput<N_STATE>>(&mut self, t0: f64, t1: f64, dense: &D) {
        if t1 < self.from_s {
            return;
        }
        let t0 = t0.max(self.from_s);
        for i in 0..2 {
            let force = |t: f64| self.gearbox.tooth_force(i, t, &dense.eval(t));
            self.max[i] = self.max[i].max(step_max(force, t0, t1, self.max[i]));
            let low = -step_max(|t| -force(t), t0, t1, -self.min[i]);
            self.min[i] = self.min[i].min(low);
        }
    }
}
