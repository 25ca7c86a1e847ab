//! Peak detection with window-aware interpolation of frequency and amplitude.

use serde::Serialize;

use super::amplitude::AmplitudeSpectrum;
use super::window::WindowKind;

/// A spectral peak.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Peak {
    /// Interpolated frequency of the tone, Hz.
    pub freq_hz: f64,
    /// Interpolated amplitude (corrected for the window's scalloping loss), signal units.
    pub amplitude: f64,
    /// Amplitude relative to the largest peak.
    pub rel_amplitude: f64,
    /// FFT bin of the local maximum.
    pub bin: usize,
    /// Nearest characteristic frequency within one bin, if any.
    pub label: Option<String>,
}

/// Offset in bins (-0.5..0.5) of a lone tone from bin k, from the magnitudes at k-1, k, k+1.
///
/// For the Hann window the bin magnitudes of a tone at k + d satisfy
/// |X_{k+1}| / |X_k| = (1 + d) / (2 - d), which inverts exactly; for the rectangular window
/// |X_{k+1}| / |X_k| = d / (1 - d).
fn tone_offset(kind: WindowKind, left: f64, centre: f64, right: f64) -> f64 {
    let (side, sign) = if right >= left {
        (right, 1.0)
    } else {
        (left, -1.0)
    };
    let d = match kind {
        WindowKind::Hann => (2.0 * side - centre) / (centre + side),
        WindowKind::Rectangular => side / (centre + side),
    };
    sign * d.clamp(0.0, 0.5)
}

/// Local maxima whose amplitude is at least `threshold_rel` of the largest bin, largest first,
/// at most `max_peaks` of them. Frequencies and amplitudes are interpolated between bins.
pub fn find_peaks(spec: &AmplitudeSpectrum, threshold_rel: f64, max_peaks: usize) -> Vec<Peak> {
    let a = &spec.amplitude;
    let max = spec.max_amplitude();
    if max <= 0.0 || a.len() < 3 {
        return Vec::new();
    }
    let df = spec.resolution_hz();
    let mut peaks: Vec<Peak> = (1..a.len() - 1)
        .filter(|&k| a[k] > a[k - 1] && a[k] >= a[k + 1] && a[k] >= threshold_rel * max)
        .map(|k| {
            let d = tone_offset(spec.window, a[k - 1], a[k], a[k + 1]);
            Peak {
                freq_hz: (k as f64 + d) * df,
                amplitude: a[k] / spec.window.relative_response(d),
                rel_amplitude: 0.0,
                bin: k,
                label: None,
            }
        })
        .collect();
    peaks.sort_by(|x, y| y.amplitude.total_cmp(&x.amplitude));
    peaks.truncate(max_peaks);
    let top = peaks.first().map_or(1.0, |p| p.amplitude);
    for p in &mut peaks {
        p.rel_amplitude = p.amplitude / top;
    }
    peaks
}
