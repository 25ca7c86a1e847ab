//! The local noise floor of an amplitude spectrum, and whether a frequency stands above it:
//! "present" as against leakage or numerical noise.

use serde::Serialize;

use super::{AmplitudeSpectrum, WindowKind};

/// A frequency is present only if its amplitude is at least this multiple of what the
/// strong tones nearby leak into it through the window.
pub const LEAKAGE_MARGIN: f64 = 2.0;

/// Bins each side of a frequency over which its local floor is taken.
pub const FLOOR_HALF_WIDTH_BINS: usize = 32;
/// Bins each side of the frequency left out of its floor (the Hann main lobe is +-2 bins).
pub const FLOOR_EXCLUDED_BINS: usize = 4;

/// A frequency's amplitude against its local floor and its neighbours' leakage.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Presence {
    /// Median amplitude of the bins around the frequency, its own main lobe left out.
    pub floor: f64,
    /// amplitude / floor (infinite on a zero floor).
    pub ratio: f64,
    /// What the given tones leak into this frequency through the window, signal units.
    pub leakage: f64,
    /// ratio >= the required factor, and amplitude >= [`LEAKAGE_MARGIN`] x leakage.
    pub present: bool,
}

/// What `tones` (frequency Hz, amplitude) farther than half a bin from `freq_hz` leak into
/// it: sum of A_p |W(f - f_p)| / W(0), the window's normalised response (a tone closer than
/// half a bin is the frequency itself).
pub fn leakage(kind: WindowKind, tones: &[(f64, f64)], freq_hz: f64, resolution_hz: f64) -> f64 {
    tones
        .iter()
        .map(|(f, a)| ((freq_hz - f) / resolution_hz, a))
        .filter(|(bins, _)| bins.abs() > 0.5)
        .map(|(bins, a)| a * kind.relative_response(bins))
        .sum()
}

/// Median of the bins within [`FLOOR_HALF_WIDTH_BINS`] of `freq_hz`, without the
/// [`FLOOR_EXCLUDED_BINS`] nearest each side (and without DC). A median, so the other tones
/// inside the band do not raise it.
pub(crate) fn local_floor(spectrum: &AmplitudeSpectrum, freq_hz: f64) -> f64 {
    let n = spectrum.amplitude.len();
    let centre = (freq_hz / spectrum.resolution_hz()).round().max(0.0) as usize;
    let lo = centre.saturating_sub(FLOOR_HALF_WIDTH_BINS).max(1);
    let hi = (centre + FLOOR_HALF_WIDTH_BINS).min(n - 1);
    let mut bins: Vec<f64> = (lo..=hi)
        .filter(|k| k.abs_diff(centre) > FLOOR_EXCLUDED_BINS)
        .map(|k| spectrum.amplitude[k])
        .collect();
    if bins.is_empty() {
        return 0.0;
    }
    bins.sort_by(f64::total_cmp);
    let m = bins.len();
    if m % 2 == 1 {
        bins[m / 2]
    } else {
        0.5 * (bins[m / 2 - 1] + bins[m / 2])
    }
}

/// Whether `amplitude` at `freq_hz` stands `factor` times above the local floor and clear of
/// the `leakage` of its neighbours.
pub fn presence(
    spectrum: &AmplitudeSpectrum,
    freq_hz: f64,
    amplitude: f64,
    factor: f64,
    leakage: f64,
) -> Presence {
    let floor = local_floor(spectrum, freq_hz);
    let ratio = if floor > 0.0 {
        amplitude / floor
    } else if amplitude > 0.0 {
        f64::INFINITY
    } else {
        0.0
    };
    Presence {
        floor,
        ratio,
        leakage,
        present: ratio >= factor && amplitude >= LEAKAGE_MARGIN * leakage,
    }
}
