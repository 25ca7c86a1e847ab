//! Gear errors as a transmission error e along each line of action: the mesh deflects by
//! delta - e, so W = k (delta - e). Eccentricity (runout) gives a once-per-revolution term
//! E sin(theta + phi), which modulates the mesh into sidebands f_m +- k f_r; tooth-by-tooth
//! pitch errors give a tooth-periodic pattern whose pairing of pinion and gear teeth repeats
//! at the tooth repeat frequency f_tr and whose structure over N_A teeth gives f_ap
//! (Winterton; the seed's section 3).

use super::cycles::cos_cycles;
use super::params::GearErrorParams;
use crate::util::hash::hash_words;

/// Fraction of a tooth cycle over which the error passes from one tooth to the next (the
/// load shares between two pairs in double contact): a smooth ramp, not a jump, so the
/// solver's step control meets no discontinuity.
pub const TOOTH_TRANSITION: f64 = 0.3;

/// One gear's errors.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GearError {
    pub eccentricity: f64,
    pub phase: f64,
    /// Pitch error of each tooth, m (zero mean); empty when none.
    pub pitch: Vec<f64>,
}

impl GearError {
    /// Transmission error contribution at absolute rotation `theta` (rad), m.
    #[inline]
    fn error(&self, theta: f64, teeth: u32) -> f64 {
        let mut e = 0.0;
        if self.eccentricity != 0.0 {
            // sin x = cos(x - pi/2).
            e +=
                self.eccentricity * cos_cycles((theta + self.phase) / std::f64::consts::TAU - 0.25);
        }
        if !self.pitch.is_empty() {
            let c = theta * f64::from(teeth) / std::f64::consts::TAU;
            let n = c.floor();
            let frac = c - n;
            let z = self.pitch.len() as i64;
            let i = (n as i64).rem_euclid(z) as usize;
            let here = self.pitch[i];
            let start = 1.0 - TOOTH_TRANSITION;
            e += if frac <= start {
                here
            } else {
                let next = self.pitch[(i + 1) % self.pitch.len()];
                let s = (frac - start) / TOOTH_TRANSITION;
                // Raised-cosine ramp: C1-smooth at both ends.
                here + (next - here) * 0.5 * (1.0 - cos_cycles(0.5 * s))
            };
        }
        e
    }

    /// d e / d theta, rad^-1 m (for the exact Jacobian).
    fn slope(&self, theta: f64, teeth: u32) -> f64 {
        let mut d = 0.0;
        if self.eccentricity != 0.0 {
            d += self.eccentricity * cos_cycles((theta + self.phase) / std::f64::consts::TAU);
        }
        if !self.pitch.is_empty() {
            let z = f64::from(teeth);
            let c = theta * z / std::f64::consts::TAU;
            let n = c.floor();
            let frac = c - n;
            let start = 1.0 - TOOTH_TRANSITION;
            if frac > start {
                let len = self.pitch.len();
                let i = (n as i64).rem_euclid(len as i64) as usize;
                let (here, next) = (self.pitch[i], self.pitch[(i + 1) % len]);
                let s = (frac - start) / TOOTH_TRANSITION;
                // d/dtheta of 0.5 (1 - cos(pi s)), s = (c - n - start) / T, dc/dtheta = z / 2pi.
                d += (next - here) * 0.5 * std::f64::consts::PI * cos_cycles(0.5 * s - 0.25) * z
                    / (std::f64::consts::TAU * TOOTH_TRANSITION);
            }
        }
        d
    }
}

/// The errors of one mesh's pinion and gear, with their nominal speeds.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MeshErrors {
    pub pinion: GearError,
    pub gear: GearError,
    /// Local tooth fault of the pinion and of the gear: the mesh stiffness is multiplied by
    /// this factor while that gear's tooth 0 is in contact (1: no fault, 0: no contact).
    pub fault: [f64; 2],
    pub teeth: [u32; 2],
    /// Nominal speeds of pinion and gear, rad/s (absolute angle = speed t + deviation).
    pub speed: [f64; 2],
}

impl MeshErrors {
    /// Transmission error e(t, q_p, q_g), m.
    #[inline]
    pub fn error(&self, t: f64, q_pinion: f64, q_gear: f64) -> f64 {
        self.pinion
            .error(self.speed[0] * t + q_pinion, self.teeth[0])
            + self.gear.error(self.speed[1] * t + q_gear, self.teeth[1])
    }

    /// The fault factor on the mesh stiffness at (t, q_p, q_g): the product of the pinion's
    /// and the gear's while their faulty tooth (tooth 0, whose cycle starts at angle 0) is in
    /// contact.
    #[inline]
    pub(crate) fn fault_factor(&self, t: f64, q_pinion: f64, q_gear: f64) -> f64 {
        let on = |theta: f64, z: u32| {
            let c = theta * f64::from(z) / std::f64::consts::TAU;
            (c.floor() as i64).rem_euclid(i64::from(z)) == 0
        };
        let mut f = 1.0;
        if self.fault[0] != 1.0 && on(self.speed[0] * t + q_pinion, self.teeth[0]) {
            f *= self.fault[0];
        }
        if self.fault[1] != 1.0 && on(self.speed[1] * t + q_gear, self.teeth[1]) {
            f *= self.fault[1];
        }
        f
    }

    /// [d e / d q_p, d e / d q_g].
    pub fn slopes(&self, t: f64, q_pinion: f64, q_gear: f64) -> [f64; 2] {
        [
            self.pinion
                .slope(self.speed[0] * t + q_pinion, self.teeth[0]),
            self.gear.slope(self.speed[1] * t + q_gear, self.teeth[1]),
        ]
    }
}

/// The errors of both meshes, built from validated parameters.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GearErrors {
    pub meshes: [MeshErrors; 2],
}

impl GearErrors {
    /// None when every error is zero (the seed's perfect gears).
    pub(crate) fn from_params(
        p: &GearErrorParams,
        teeth: [u32; 4],
        speeds: [f64; 4],
    ) -> Option<GearErrors> {
        let any = p.eccentricity.iter().chain(&p.pitch_rms).any(|v| *v != 0.0)
            || p.fault.iter().any(|f| *f != 1.0);
        if !any {
            return None;
        }
        let gear = |g: usize| GearError {
            eccentricity: p.eccentricity[g],
            phase: p.eccentricity_phase[g],
            pitch: pitch_errors(p.pitch_rms[g], teeth[g], p.seed as u64, g as u64),
        };
        let mesh = |i: usize| MeshErrors {
            pinion: gear(2 * i),
            gear: gear(2 * i + 1),
            fault: [p.fault[2 * i], p.fault[2 * i + 1]],
            teeth: [teeth[2 * i], teeth[2 * i + 1]],
            speed: [speeds[2 * i], speeds[2 * i + 1]],
        };
        Some(GearErrors {
            meshes: [mesh(0), mesh(1)],
        })
    }
}

/// `teeth` pitch errors of RMS `rms` (zero mean, scaled to exactly that RMS), seeded by
/// (seed, gear): uniform draws, centred and rescaled. Empty when rms is 0.
pub(crate) fn pitch_errors(rms: f64, teeth: u32, seed: u64, gear: u64) -> Vec<f64> {
    if rms == 0.0 {
        return Vec::new();
    }
    let raw: Vec<f64> = (0..u64::from(teeth))
        .map(|k| (hash_words(&[seed, gear, k]) >> 11) as f64 / (1u64 << 53) as f64 - 0.5)
        .collect();
    let mean = raw.iter().sum::<f64>() / raw.len() as f64;
    let centred: Vec<f64> = raw.iter().map(|v| v - mean).collect();
    let r = (centred.iter().map(|v| v * v).sum::<f64>() / centred.len() as f64).sqrt();
    centred
        .iter()
        .map(|v| v * rms / r.max(f64::MIN_POSITIVE))
        .collect()
}
