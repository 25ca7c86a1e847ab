//! Modes followed by shape rather than by rank. Sorted ascending, "mode 2" of one variant
//! can be a different mode from "mode 2" of the next where two frequencies veer; the modal
//! assurance criterion (Allemang and Brown, 1982) against a reference set of shapes says
//! which is which.

use super::{ModalAnalysis, MODE_COUNT};

/// Below this MAC a match is ambiguous: the mode has changed shape too much to be called
/// the reference mode, and its tracked columns are left NaN.
pub const MAC_THRESHOLD: f64 = 0.8;

/// Mass-weighted modal assurance criterion (a^T M b)^2 / ((a^T M a)(b^T M b)) with M the
/// diagonal `inertia`: 1 for the same shape, 0 for M-orthogonal ones.
pub fn mac(a: &[f64], b: &[f64], inertia: &[f64]) -> f64 {
    let dot = |x: &[f64], y: &[f64]| -> f64 {
        x.iter()
            .zip(y)
            .zip(inertia)
            .map(|((p, q), m)| p * q * m)
            .sum()
    };
    let ab = dot(a, b);
    ab * ab / (dot(a, a) * dot(b, b))
}

/// The mode of a variant that matches one reference mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackedMode {
    /// Index (0-based, ascending frequency) of the matching mode among the variant's.
    pub index: usize,
    /// Its MAC with the reference mode.
    pub mac: f64,
}

impl TrackedMode {
    /// True when the match is clear (MAC at least [`MAC_THRESHOLD`]).
    pub fn is_clear(&self) -> bool {
        self.mac >= MAC_THRESHOLD
    }
}

/// For each reference mode j, the variant mode that matches it: the one-to-one assignment
/// with the largest total MAC (all 120 permutations of five modes), so two reference modes
/// never claim the same variant mode. MACs use the variant's inertias.
pub fn track(
    reference: &ModalAnalysis,
    modes: &ModalAnalysis,
    inertia: &[f64],
) -> [TrackedMode; MODE_COUNT] {
    let mut table = [[0.0; MODE_COUNT]; MODE_COUNT];
    for (j, r) in reference.modes.iter().enumerate().take(MODE_COUNT) {
        for (i, m) in modes.modes.iter().enumerate().take(MODE_COUNT) {
            table[j][i] = mac(&r.shape, &m.shape, inertia);
        }
    }
    let mut best = (f64::NEG_INFINITY, [0; MODE_COUNT]);
    let mut perm: [usize; MODE_COUNT] = std::array::from_fn(|i| i);
    permutations(&mut perm, 0, &mut |p| {
        let total: f64 = (0..MODE_COUNT).map(|j| table[j][p[j]]).sum();
        if total > best.0 {
            best = (total, *p);
        }
    });
    std::array::from_fn(|j| TrackedMode {
        index: best.1[j],
        mac: table[j][best.1[j]],
    })
}

/// Calls `visit` with every permutation of `p[k..]` (p[..k] held).
fn permutations(
    p: &mut [usize; MODE_COUNT],
    k: usize,
    visit: &mut impl FnMut(&[usize; MODE_COUNT]),
) {
    if k == MODE_COUNT {
        visit(p);
        return;
    }
    for i in k..MODE_COUNT {
        p.swap(k, i);
        permutations(p, k + 1, visit);
        p.swap(k, i);
    }
}
