//! Amplitude spectra of sampled signals, peak detection and labelling with the gear-generated
//! frequencies (seed section 5). No I/O.

mod amplitude;
mod floor;
mod labels;
mod lines;
mod peaks;
mod window;

pub use amplitude::{AmplitudeSpectrum, LineAmplitudes, SpectrumAnalyzer};
pub use floor::{
    leakage, presence, Presence, FLOOR_EXCLUDED_BINS, FLOOR_HALF_WIDTH_BINS, LEAKAGE_MARGIN,
};
pub use labels::{label_peaks, FrequencyCandidate, LabelSet};
pub use lines::resolution_bins;
pub use peaks::{find_peaks, Peak};
pub use window::{Window, WindowKind};
