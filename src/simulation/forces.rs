//! The peak tooth forces of a run, read from the dense output: each accepted step (cut at
//! every contact change, so on one piece) probed and its peak refined
//! ([`crate::solver::extremes`]), so a peak between output samples is not missed.

use crate::model::State;
use crate::model::{Gearbox, N_STATE};
use crate::solver::extremes::{probe_times_in, refine_max, PROBES};
use crate::solver::{DenseOutput, OnStep};

/// The tooth forces' extremes over a run, from every step's interpolant (each step on one
/// contact piece, so the force is smooth on it): the peak between two output samples is
/// not missed, whatever the sampling.
pub struct ForceExtremes<'a> {
    gearbox: &'a Gearbox,
    /// Only the steps' parts inside [from, to], s, are seen (a run's steady window).
    from: f64,
    to: f64,
    /// The highest frequency the forces carry with weight, Hz, where it is known: twice the
    /// highest mesh frequency for smooth (sinusoidal) meshes without gear errors or
    /// backlash. Elsewhere (sharp stiffness shapes, errors, impacts) every step is probed
    /// at [`PROBES`] points.
    fastest_hz: Option<f64>,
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
        let highest = gearbox
            .meshes()
            .iter()
            .fold(0.0f64, |f, m| f.max(m.frequency_hz));
        ForceExtremes {
            gearbox,
            fastest_hz: gearbox.has_smooth_meshes().then_some(2.0 * highest),
            from,
            to,
            max: [f64::NEG_INFINITY; 2],
            min: [f64::INFINITY; 2],
        }
    }
}

/// The largest share of a cycle of the fastest frequency between two probes: a sinusoid
/// peaking between two probes so spaced exceeds them by at most (pi 0.03)^2 / 2 = 0.44 %
/// of its amplitude, below the refinement's margin (1 % of the largest force seen, which is
/// at least the amplitude: [`crate::solver::extremes::REFINE_SHARE`]).
const PROBE_CYCLES: f64 = 0.03;

impl ForceExtremes<'_> {
    /// How many intervals a step of `h` seconds is probed in: spaced by at most
    /// [`PROBE_CYCLES`] of the fastest frequency where it is known, never fewer than 2 (a
    /// middle probe), and [`PROBES`] - 1 where it is not.
    fn probe_intervals(&self, h: f64) -> usize {
        match self.fastest_hz {
            Some(f) => ((h * f / PROBE_CYCLES).ceil() as usize).clamp(2, PROBES - 1),
            None => PROBES - 1,
        }
    }
}

impl OnStep<N_STATE> for ForceExtremes<'_> {
    /// Only the steps that reach into [from, to].
    #[inline]
    fn wants(&self, t0: f64, t1: f64) -> bool {
        t1.min(self.to) > t0.max(self.from)
    }

    /// The step's state is evaluated once at the probes, for both meshes and both extremes;
    /// only a bracket that may hold a new extreme is refined.
    fn step<D: DenseOutput<N_STATE>>(&mut self, t0: f64, t1: f64, dense: &D) {
        let (t0, t1) = (t0.max(self.from), t1.min(self.to));
        if t1 <= t0 {
            return;
        }
        let n = self.probe_intervals(t1 - t0) + 1;
        let times = probe_times_in(t0, t1, n - 1);
        let states: [State; PROBES] = std::array::from_fn(|k| {
            if k < n {
                dense.eval(times[k])
            } else {
                State::zeros()
            }
        });
        for i in 0..2 {
            let force = |t: f64| self.gearbox.tooth_force(i, t, &dense.eval(t));
            let mut probed = [0.0; PROBES];
            for k in 0..n {
                probed[k] = self.gearbox.tooth_force(i, times[k], &states[k]);
            }
            let (times, probed) = (&times[..n], &mut probed[..n]);
            // The margin's scale: the largest force seen, at least the swing of the force, so
            // a minimum near zero is refined as surely as the maximum.
            let scale = self.max[i].abs().max(self.min[i].abs());
            let high = refine_max(force, times, probed, self.max[i], scale);
            probed.iter_mut().for_each(|v| *v = -*v);
            let low = -refine_max(|t| -force(t), times, probed, -self.min[i], scale);
            self.max[i] = self.max[i].max(high);
            self.min[i] = self.min[i].min(low);
        }
    }
}
