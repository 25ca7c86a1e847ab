//! Single-sided amplitude spectrum in physical units, with an amplitude-corrected window.

use std::sync::Arc;

use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};
use serde::Serialize;

use super::lines::fit_line_amplitudes;
use super::window::{Window, WindowKind};

/// Single-sided amplitude spectrum: `amplitude[k]` is the amplitude (signal units, peak, not
/// RMS) of the component at `k * sample_rate / nfft` Hz, for k = 0..=nfft/2.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AmplitudeSpectrum {
    pub sample_rate_hz: f64,
    pub nfft: usize,
    pub window: WindowKind,
    pub amplitude: Vec<f64>,
}

impl AmplitudeSpectrum {
    /// Bin spacing, Hz.
    pub fn resolution_hz(&self) -> f64 {
        self.sample_rate_hz / self.nfft as f64
    }

    /// Frequency of bin k, Hz.
    pub fn freq(&self, k: usize) -> f64 {
        k as f64 * self.resolution_hz()
    }

    /// Largest amplitude (the reference of relative amplitudes).
    pub(crate) fn max_amplitude(&self) -> f64 {
        self.amplitude.iter().copied().fold(0.0, f64::max)
    }

    /// Amplitudes relative to the largest one (the seed's figures 4 and 5).
    pub fn relative(&self) -> Vec<f64> {
        let max = self.max_amplitude();
        let scale = if max > 0.0 { 1.0 / max } else { 0.0 };
        self.amplitude.iter().map(|a| a * scale).collect()
    }
}

/// Computes spectra of fixed length, reusing the FFT plan and buffers across calls.
pub struct SpectrumAnalyzer {
    window: Window,
    fft: Arc<dyn Fft<f64>>,
    buffer: Vec<Complex<f64>>,
    scratch: Vec<Complex<f64>>,
}

/// Samples between exact re-evaluations of the rotating phasor in [`SpectrumAnalyzer::amplitude_at`],
/// so its rounding error stays near machine precision.
const PHASOR_REANCHOR: usize = 256;

impl SpectrumAnalyzer {
    pub fn new(nfft: usize, window: WindowKind) -> SpectrumAnalyzer {
        // A planner per thread: it keeps its plans, so a sweep's thousands of analyzers of one
        // length share one plan instead of planning (a tenth of a variant's spectrum work) each.
        thread_local! {
            static PLANNER: std::cell::RefCell<FftPlanner<f64>> = std::cell::RefCell::new(FftPlanner::new());
        }
        let fft = PLANNER.with(|p| p.borrow_mut().plan_fft_forward(nfft));
        let scratch = vec![Complex::default(); fft.get_inplace_scratch_len()];
        SpectrumAnalyzer {
            window: Window::new(window, nfft),
            fft,
            buffer: vec![Complex::default(); nfft],
            scratch,
        }
    }

    pub fn nfft(&self) -> usize {
        self.window.len()
    }

    pub fn window(&self) -> &Window {
        &self.window
    }

    /// Window-weighted mean sum(w x) / sum(w). Removing it zeroes the DC bin exactly; the
    /// plain mean of a window that holds no whole number of periods is off by up to
    /// A / (2 pi cycles), and the window would spread that error into the first bins, where
    /// it would pose as tooth-repeat content.
    fn weighted_mean(&self, signal: &[f64]) -> f64 {
        let weighted: f64 = signal
            .iter()
            .zip(&self.window.coeffs)
            .map(|(x, w)| x * w)
            .sum();
        weighted / self.window.sum
    }

    /// Spectrum of `signal` (exactly nfft samples at `sample_rate_hz`), its window-weighted
    /// mean removed first.
    pub fn spectrum(&mut self, signal: &[f64], sample_rate_hz: f64) -> AmplitudeSpectrum {
        let n = self.nfft();
        assert_eq!(signal.len(), n, "signal length must equal nfft");
        let mean = self.weighted_mean(signal);
        for ((b, x), w) in self.buffer.iter_mut().zip(signal).zip(&self.window.coeffs) {
            *b = Complex::new((x - mean) * w, 0.0);
        }
        self.fft
            .process_with_scratch(&mut self.buffer, &mut self.scratch);
        // A real tone A cos(.) on bin k gives |X_k| = A sum(w) / 2.
        let two_over_sum = 2.0 / self.window.sum;
        let amplitude = (0..=n / 2)
            .map(|k| {
                let edge = k == 0 || (n.is_multiple_of(2) && k == n / 2);
                let scale = if edge { 0.5 } else { 1.0 };
                self.buffer[k].norm() * two_over_sum * scale
            })
            .collect();
        AmplitudeSpectrum {
            sample_rate_hz,
            nfft: n,
            window: self.window.kind,
            amplitude,
        }
    }

    /// Amplitude of the component at exactly `freq_hz` (not rounded to a bin): the windowed
    /// discrete-time Fourier transform there, mean removed. Exact for a lone tone at that
    /// frequency; on a bin it equals the FFT's value.
    pub fn amplitude_at(&self, signal: &[f64], sample_rate_hz: f64, freq_hz: f64) -> f64 {
        self.amplitudes_at(signal, sample_rate_hz, &[freq_hz])[0]
    }

    /// [`Self::amplitude_at`] for several frequencies.
    pub fn amplitudes_at(&self, signal: &[f64], sample_rate_hz: f64, freqs: &[f64]) -> Vec<f64> {
        let transforms = self.transforms_at(signal, sample_rate_hz, freqs);
        self.windowed_amplitudes(sample_rate_hz, freqs, &transforms)
    }

    /// Each line's amplitude two ways: fitted with its neighbours by least squares over the
    /// window ([`fit_line_amplitudes`]: the line's own), and the windowed transform's
    /// ([`Self::amplitudes_at`]: the line plus what its neighbours leak into it).
    pub fn line_amplitudes(
        &self,
        signal: &[f64],
        sample_rate_hz: f64,
        freqs: &[f64],
    ) -> LineAmplitudes {
        let transforms = self.transforms_at(signal, sample_rate_hz, freqs);
        let omega: Vec<f64> = freqs
            .iter()
            .map(|f| std::f64::consts::TAU * f / sample_rate_hz)
            .collect();
        LineAmplitudes {
            fitted: fit_line_amplitudes(&self.window, &omega, &transforms),
            windowed: self.windowed_amplitudes(sample_rate_hz, freqs, &transforms),
        }
    }

    /// The windowed transform sum_n w_n (x_n - mean) exp(-i 2 pi f n / fs) at each frequency:
    /// the windowed signal is formed once, and [`LINES_AT_ONCE`] lines share each pass so
    /// that their phasor recurrences (a chain of complex products, latency-bound alone) run
    /// side by side. Each line's arithmetic is the one-line arithmetic, so the values do not
    /// depend on how lines are grouped.
    fn transforms_at(
        &self,
        signal: &[f64],
        sample_rate_hz: f64,
        freqs: &[f64],
    ) -> Vec<Complex<f64>> {
        let n = signal.len().min(self.nfft());
        let mean = self.weighted_mean(&signal[..n]);
        let weighted: Vec<f64> = signal[..n]
            .iter()
            .zip(&self.window.coeffs)
            .map(|(x, w)| (x - mean) * w)
            .collect();
        let mut out = Vec::with_capacity(freqs.len());
        for group in freqs.chunks(LINES_AT_ONCE) {
            let mut omega = [0.0; LINES_AT_ONCE];
            for (o, f) in omega.iter_mut().zip(group) {
                *o = -std::f64::consts::TAU * f / sample_rate_hz;
            }
            let sums = windowed_dtft(&weighted, &omega);
            out.extend(sums.into_iter().take(group.len()));
        }
        out
    }

    /// A real tone's amplitude from its windowed transform: 2 |X| / sum(w) (|X| / sum(w) at
    /// 0 Hz and at Nyquist).
    fn windowed_amplitudes(
        &self,
        sample_rate_hz: f64,
        freqs: &[f64],
        transforms: &[Complex<f64>],
    ) -> Vec<f64> {
        let nyquist = sample_rate_hz / 2.0;
        freqs
            .iter()
            .zip(transforms)
            .map(|(f, acc)| {
                let edge = f.abs() < 1e-12 || (f - nyquist).abs() < 1e-12;
                acc.norm() * 2.0 / self.window.sum * if edge { 0.5 } else { 1.0 }
            })
            .collect()
    }
}

/// The amplitudes of [`SpectrumAnalyzer::line_amplitudes`], signal units, in the order of the
/// frequencies asked for.
#[derive(Debug, Clone, PartialEq)]
pub struct LineAmplitudes {
    /// The line's own, fitted jointly with the others (NaN at 0 Hz or Nyquist and beyond).
    pub fitted: Vec<f64>,
    /// The windowed transform's, neighbours' leakage included.
    pub windowed: Vec<f64>,
}

/// Lines of [`SpectrumAnalyzer::amplitudes_at`] evaluated in one pass over the signal.
const LINES_AT_ONCE: usize = 4;

/// sum_i y_i exp(i omega_l i) for each of the angular frequencies `omega` (rad per sample),
/// by rotating phasors re-anchored every [`PHASOR_REANCHOR`] samples.
fn windowed_dtft(y: &[f64], omega: &[f64; LINES_AT_ONCE]) -> [Complex<f64>; LINES_AT_ONCE] {
    let step = omega.map(|w| Complex::from_polar(1.0, w));
    let mut acc = [Complex::new(0.0, 0.0); LINES_AT_ONCE];
    let mut phasor = [Complex::new(1.0, 0.0); LINES_AT_ONCE];
    for (i, v) in y.iter().enumerate() {
        if i % PHASOR_REANCHOR == 0 {
            phasor = omega.map(|w| Complex::from_polar(1.0, w * i as f64));
        }
        for l in 0..LINES_AT_ONCE {
            acc[l] += phasor[l] * v;
            phasor[l] *= step[l];
        }
    }
    acc
}
