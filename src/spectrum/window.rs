//! Window functions.

use serde::{Deserialize, Serialize};

/// The window applied before the FFT.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WindowKind {
    /// Periodic Hann, w[n] = 0.5 - 0.5 cos(2 pi n / N) (SciPy's `get_window("hann", N)`).
    Hann,
    /// No window (rectangular): exact only for frequencies on a bin.
    Rectangular,
}

impl WindowKind {
    /// Normalised magnitude of the window's spectrum at `offset` bins from a tone, relative
    /// to its value at zero offset (the scalloping curve used to correct peak amplitudes).
    pub(crate) fn relative_response(self, offset: f64) -> f64 {
        let x = offset.abs();
        if x < 1e-12 {
            return 1.0;
        }
        let sinc = (std::f64::consts::PI * x).sin() / (std::f64::consts::PI * x);
        match self {
            // Hann: sinc(x) / (1 - x^2), whose limit at x = 1 is 1/2.
            WindowKind::Hann if (x - 1.0).abs() < 1e-9 => 0.5,
            WindowKind::Hann => sinc / (1.0 - x * x),
            WindowKind::Rectangular => sinc,
        }
        .abs()
    }
}

/// Window coefficients with their sum (the coherent gain times N).
#[derive(Debug, Clone, PartialEq)]
pub struct Window {
    pub kind: WindowKind,
    pub coeffs: Vec<f64>,
    pub sum: f64,
}

impl Window {
    pub fn new(kind: WindowKind, n: usize) -> Window {
        let coeffs: Vec<f64> = match kind {
            WindowKind::Hann => (0..n)
                .map(|i| 0.5 - 0.5 * (std::f64::consts::TAU * i as f64 / n as f64).cos())
                .collect(),
            WindowKind::Rectangular => vec![1.0; n],
        };
        let sum = coeffs.iter().sum();
        Window { kind, coeffs, sum }
    }

    pub fn len(&self) -> usize {
        self.coeffs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.coeffs.is_empty()
    }
}
