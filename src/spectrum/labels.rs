//! Labelling peaks with the frequencies a gearbox generates.

use serde::Serialize;

use super::peaks::Peak;
use crate::model::{harmonic_name, CharacteristicFrequencies};

/// A frequency a peak may be attributed to.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrequencyCandidate {
    pub label: String,
    pub freq_hz: f64,
    /// Simplicity rank: when two candidates are equally near, the lower rank wins.
    pub rank: u32,
}

/// Every candidate label for a gearbox: characteristic frequencies, mesh harmonics, mesh
/// combinations n f_m1 + m f_m2, and natural frequencies (transient or resonance content).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LabelSet {
    pub candidates: Vec<FrequencyCandidate>,
}

/// Rank offset of mesh combinations: after every named frequency of equal order.
const COMBINATION_RANK: u32 = 10;
/// Rank of natural frequencies: a peak is explained by the forcing before a free mode.
const NATURAL_RANK: u32 = 100;

impl LabelSet {
    /// Candidates with mesh harmonics and combination orders up to `harmonics`.
    pub fn new(cf: &CharacteristicFrequencies, natural_hz: &[f64], harmonics: u32) -> LabelSet {
        let mut c = Vec::new();
        let mut push = |label: String, freq_hz: f64, rank: u32| {
            c.push(FrequencyCandidate {
                label,
                freq_hz,
                rank,
            })
        };
        for (i, f) in cf.mesh_hz.iter().enumerate() {
            for h in 1..=harmonics.max(1) {
                push(
                    harmonic_name(h, &format!("f_m{}", i + 1)),
                    f * f64::from(h),
                    h - 1,
                );
            }
        }
        for (i, f) in cf.rotational_hz.iter().enumerate() {
            push(format!("f_r{}", i + 1), *f, 1);
        }
        for (i, f) in cf.assembly_phase_passage_hz.iter().enumerate() {
            push(format!("f_ap{}", i + 1), *f, 2);
        }
        for (i, f) in cf.tooth_repeat_hz.iter().enumerate() {
            push(format!("f_tr{}", i + 1), *f, 3);
        }
        let h = harmonics as i32;
        for n in -h..=h {
            for m in -h..=h {
                if n == 0 || m == 0 || n.unsigned_abs() + m.unsigned_abs() > harmonics {
                    continue;
                }
                let f = f64::from(n) * cf.mesh_hz[0] + f64::from(m) * cf.mesh_hz[1];
                if f > 0.0 {
                    let rank = COMBINATION_RANK + n.unsigned_abs() + m.unsigned_abs();
                    push(combination_name(n, m), f, rank);
                }
            }
        }
        for (i, f) in natural_hz.iter().enumerate() {
            push(format!("f_n{}", i + 1), *f, NATURAL_RANK);
        }
        LabelSet { candidates: c }
    }

    /// The candidate nearest to `freq_hz` within `tolerance_hz`; ties go to the simplest.
    pub fn nearest(&self, freq_hz: f64, tolerance_hz: f64) -> Option<&FrequencyCandidate> {
        // Frequencies this close are the same frequency written two ways (3 f_m1 = 5 f_m2).
        let tie = 1e-9 * freq_hz.abs().max(1.0);
        self.candidates
            .iter()
            .filter(|c| (c.freq_hz - freq_hz).abs() <= tolerance_hz)
            .min_by(|a, b| {
                let (da, db) = ((a.freq_hz - freq_hz).abs(), (b.freq_hz - freq_hz).abs());
                if (da - db).abs() <= tie {
                    a.rank.cmp(&b.rank)
                } else {
                    da.total_cmp(&db)
                }
            })
    }
}

/// `2f_m1+f_m2`, `2f_m2-f_m1`: the positive term first.
fn combination_name(n: i32, m: i32) -> String {
    let term = |k: i32, base: &str| harmonic_name(k.unsigned_abs(), base);
    let (a, b) = (term(n, "f_m1"), term(m, "f_m2"));
    match (n > 0, m > 0) {
        (true, true) => format!("{a}+{b}"),
        (true, false) => format!("{a}-{b}"),
        (false, true) => format!("{b}-{a}"),
        (false, false) => unreachable!("combination frequency is positive"),
    }
}

/// Labels each peak with the nearest candidate within `tolerance_hz` (one bin, normally).
pub fn label_peaks(peaks: &mut [Peak], labels: &LabelSet, tolerance_hz: f64) {
    for p in peaks {
        p.label = labels
            .nearest(p.freq_hz, tolerance_hz)
            .map(|c| c.label.clone());
    }
}
