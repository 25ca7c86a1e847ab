//! Gear-generated characteristic frequencies (seed section 3, after Winterton).

use serde::Serialize;

use super::gearbox::{gcd, Gearbox};

/// The family a characteristic frequency belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FrequencyKind {
    /// Shaft rotational frequency f_r.
    Rotational,
    /// Mesh frequency f_m and its harmonics h f_m.
    Mesh,
    /// Assembly phase passage frequency f_ap = f_m / N_A.
    AssemblyPhasePassage,
    /// Tooth repeat frequency f_tr = f_m N_A / (z_p z_g).
    ToothRepeat,
    /// Modulation sideband f_m +- k f_r of a mesh by one of its two shafts (eccentricity,
    /// runout, a local fault).
    Sideband,
}

/// Sideband orders k = 1..=SIDEBAND_ORDERS reported around each mesh frequency.
pub const SIDEBAND_ORDERS: u32 = 2;

/// A named frequency, e.g. `f_m1` or `3f_m2`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NamedFrequency {
    pub name: String,
    pub kind: FrequencyKind,
    /// Harmonic number (1 for the fundamental).
    pub harmonic: u32,
    pub freq_hz: f64,
}

/// Characteristic frequencies of a two-stage gearbox at its operating speed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CharacteristicFrequencies {
    /// Shaft rotational frequencies [shaft 1, 2, 3], Hz.
    pub rotational_hz: [f64; 3],
    /// Mesh frequencies [f_m1, f_m2] (seed eq. 4), Hz.
    pub mesh_hz: [f64; 2],
    /// Common factor of each stage's tooth counts, N_A = gcd(z_p, z_g).
    pub common_factor: [u32; 2],
    /// Assembly phase passage frequencies f_ap = f_m / N_A, Hz.
    pub assembly_phase_passage_hz: [f64; 2],
    /// Tooth repeat frequencies f_tr = f_m N_A / (z_p z_g), Hz.
    pub tooth_repeat_hz: [f64; 2],
    /// Frequency whose period both mesh stiffnesses share, f_m1 / (z_g1 / gcd(z_g1, z_p2)), Hz.
    /// A constant-torque steady state contains only its multiples.
    pub mesh_common_hz: f64,
}

impl CharacteristicFrequencies {
    pub fn of(gearbox: &Gearbox) -> CharacteristicFrequencies {
        let [m1, m2] = &gearbox.meshes;
        let f_r1 = gearbox.driver_speed / std::f64::consts::TAU;
        let f_r2 = f_r1 * f64::from(m1.teeth_pinion) / f64::from(m1.teeth_gear);
        let f_r3 = f_r2 * f64::from(m2.teeth_pinion) / f64::from(m2.teeth_gear);
        let mesh_hz = [m1.frequency_hz, m2.frequency_hz];
        let common_factor = [m1.common_factor(), m2.common_factor()];
        let ap = |i: usize| mesh_hz[i] / f64::from(common_factor[i]);
        let tr = |i: usize, m: &crate::model::Mesh| {
            mesh_hz[i] * f64::from(common_factor[i])
                / (f64::from(m.teeth_pinion) * f64::from(m.teeth_gear))
        };
        // f_m1 / f_m2 = z_g1 / z_p2; the shared period holds z_g1 / gcd stage-1 mesh cycles.
        let cycles = m1.teeth_gear / gcd(m1.teeth_gear, m2.teeth_pinion);
        CharacteristicFrequencies {
            rotational_hz: [f_r1, f_r2, f_r3],
            mesh_hz,
            common_factor,
            assembly_phase_passage_hz: [ap(0), ap(1)],
            tooth_repeat_hz: [tr(0, m1), tr(1, m2)],
            mesh_common_hz: mesh_hz[0] / f64::from(cycles),
        }
    }

    /// Every characteristic frequency by name, with mesh harmonics 1..=`harmonics`.
    pub fn named(&self, harmonics: u32) -> Vec<NamedFrequency> {
        let one = |name: String, kind, freq_hz| NamedFrequency {
            name,
            kind,
            harmonic: 1,
            freq_hz,
        };
        let mut out = Vec::new();
        for (i, f) in self.rotational_hz.iter().enumerate() {
            out.push(one(format!("f_r{}", i + 1), FrequencyKind::Rotational, *f));
        }
        for (i, f) in self.mesh_hz.iter().enumerate() {
            for h in 1..=harmonics.max(1) {
                out.push(NamedFrequency {
                    name: harmonic_name(h, &format!("f_m{}", i + 1)),
                    kind: FrequencyKind::Mesh,
                    harmonic: h,
                    freq_hz: f * f64::from(h),
                });
            }
        }
        for (i, f) in self.assembly_phase_passage_hz.iter().enumerate() {
            let kind = FrequencyKind::AssemblyPhasePassage;
            out.push(one(format!("f_ap{}", i + 1), kind, *f));
        }
        for (i, f) in self.tooth_repeat_hz.iter().enumerate() {
            out.push(one(
                format!("f_tr{}", i + 1),
                FrequencyKind::ToothRepeat,
                *f,
            ));
        }
        // Mesh i is carried by shafts i + 1 (its pinion) and i + 2 (its gear).
        for (i, fm) in self.mesh_hz.iter().enumerate() {
            for s in [i, i + 1] {
                for k in 1..=SIDEBAND_ORDERS {
                    let fr = self.rotational_hz[s] * f64::from(k);
                    let shaft = harmonic_name(k, &format!("f_r{}", s + 1));
                    for (sign, name) in [(-1.0, "-"), (1.0, "+")] {
                        out.push(NamedFrequency {
                            name: format!("f_m{}{name}{shaft}", i + 1),
                            kind: FrequencyKind::Sideband,
                            harmonic: k,
                            freq_hz: fm + sign * fr,
                        });
                    }
                }
            }
        }
        out
    }
}

/// `f` for h = 1, `3f` for h = 3.
pub fn harmonic_name(h: u32, base: &str) -> String {
    if h == 1 {
        base.to_string()
    } else {
        format!("{h}{base}")
    }
}

impl Gearbox {
    /// The period both mesh stiffnesses share, T = 1 / f_common (15/1312 s for the seed), s.
    pub fn mesh_period(&self) -> f64 {
        1.0 / CharacteristicFrequencies::of(self).mesh_common_hz
    }
}
