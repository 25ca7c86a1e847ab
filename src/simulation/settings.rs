//! Simulation and spectrum settings: plain options with defaults, validated once into
//! [`SimulationSettings`].

use serde::Serialize;

use super::error::SettingsError;
use super::signal::Signal;
use crate::model::Dof;
use crate::solver::{JacobianPolicy, Method, StepperOptions};
use crate::spectrum::WindowKind;

crate::named_enum! {
/// Which part of the recorded signal a report keeps.
pub enum SeriesPolicy ("series policy") {
    /// Only the steady window that the spectrum is taken from (default).
    Window = "window",
    /// Every sample from t = 0 (t_end * sample rate values; 2 million for the seed's 100 s).
    Full = "full",
}
}

/// Options of one run, as a user gives them. Validate with [`SimulationOptions::validate`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimulationOptions {
    /// Simulated duration, s (default 100, as the seed).
    pub t_end: f64,
    /// Time discarded before the steady window, s (default: the window is the last nfft
    /// samples, i.e. t_settle = t_end - nfft / sample_rate).
    pub t_settle: Option<f64>,
    /// Integration method (default `auto`: exact propagation where the gearbox is linear
    /// time-periodic, RK45, the seed's own solver, elsewhere).
    pub method: Method,
    /// Relative tolerance (default 1e-6).
    pub rtol: f64,
    /// Absolute tolerance on angle (rad) and speed (rad/s) deviations (default 1e-9).
    pub atol: f64,
    /// BDF Jacobian policy (default every step).
    pub jacobian: JacobianPolicy,
    /// Output sample rate, Hz (default 20 000, as the seed).
    pub sample_rate_hz: f64,
    /// FFT length, samples (default 8192: 2.44 Hz/bin at 20 kHz, as the seed).
    pub nfft: usize,
    /// Window before the FFT (default Hann, amplitude-corrected).
    pub window: WindowKind,
    /// Signal analysed (default the load speed, as the seed).
    pub signal: Signal,
    /// Mesh harmonics reported and used for labels (default 5).
    pub harmonics: u32,
    /// Smallest peak reported, relative to the largest bin (default 1e-4).
    pub peak_threshold: f64,
    /// Most peaks reported (default 40).
    pub max_peaks: usize,
    /// A characteristic frequency is `present` when its amplitude is at least this multiple of
    /// the local noise floor (default 10, i.e. 20 dB).
    pub presence_factor: f64,
    /// Time series kept in the report (default the steady window).
    pub series: SeriesPolicy,
    /// Accepted-step limit before the run is stopped (default 50 million).
    pub max_steps: u64,
    /// A run is unstable once a mesh deflection departs from its static value by more than
    /// this multiple of it, or a DOF speed from its nominal speed by more than this multiple
    /// of the nominal speed (default 100), checked on every accepted step's end state (exact
    /// propagation: every period start and window sample). Bounded responses, however large, stay far below;
    /// a parametric instability grows exponentially and crosses it within a few periods.
    pub divergence_factor: f64,
}

impl Default for SimulationOptions {
    fn default() -> Self {
        SimulationOptions {
            t_end: 100.0,
            t_settle: None,
            method: Method::Auto,
            rtol: 1e-6,
            atol: 1e-9,
            jacobian: JacobianPolicy::EveryStep,
            sample_rate_hz: 20_000.0,
            nfft: 8192,
            window: WindowKind::Hann,
            signal: Signal::Speed(Dof::Load),
            harmonics: 5,
            peak_threshold: 1e-4,
            max_peaks: 40,
            presence_factor: 10.0,
            series: SeriesPolicy::Window,
            max_steps: 50_000_000,
            divergence_factor: 100.0,
        }
    }
}

/// Options that passed validation. Only [`SimulationOptions::validate`] makes one.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(transparent)]
pub struct SimulationSettings(SimulationOptions);

/// Smallest FFT length accepted.
pub const MIN_NFFT: usize = 16;
/// Largest FFT length accepted (2^24 samples: 13 minutes at 20 kHz).
pub const MAX_NFFT: usize = 1 << 24;
/// Longest simulated time accepted, s (a day).
pub const MAX_T_END: f64 = 86_400.0;
/// Highest output sample rate accepted, Hz (50x the highest mesh harmonic of any real gearbox).
pub const MAX_SAMPLE_RATE_HZ: f64 = 1e7;
/// Most output samples of one run (t_end x sample rate): 8 GB of f64, what one machine holds.
pub const MAX_SAMPLES: f64 = 1e9;
/// Most peaks reported.
pub const MAX_PEAKS: usize = 100_000;
/// Tightest relative tolerance accepted: below ~100 eps the error control is rounding noise.
pub const MIN_RTOL: f64 = 100.0 * f64::EPSILON;

fn require(
    ok: bool,
    name: &'static str,
    value: f64,
    requirement: &'static str,
) -> Result<(), SettingsError> {
    if ok {
        Ok(())
    } else {
        Err(SettingsError::OutOfRange {
            name,
            value,
            requirement,
        })
    }
}

impl SimulationOptions {
    pub fn validate(self) -> Result<SimulationSettings, SettingsError> {
        let o = &self;
        let fin = |v: f64| v.is_finite();
        require(
            fin(o.t_end) && o.t_end > 0.0 && o.t_end <= MAX_T_END,
            "t_end",
            o.t_end,
            "must be a positive time in seconds, at most 86400 (a day)",
        )?;
        require(
            fin(o.sample_rate_hz)
                && o.sample_rate_hz > 0.0
                && o.sample_rate_hz <= MAX_SAMPLE_RATE_HZ,
            "sample_rate_hz",
            o.sample_rate_hz,
            "must be positive and at most 1e7 Hz",
        )?;
        require(
            o.t_end * o.sample_rate_hz <= MAX_SAMPLES,
            "sample_rate_hz",
            o.sample_rate_hz,
            "times t_end must be at most 1e9 output samples; lower one of them",
        )?;
        require(
            fin(o.rtol) && (MIN_RTOL..1.0).contains(&o.rtol),
            "rtol",
            o.rtol,
            "must lie in [2.2e-14, 1)",
        )?;
        require(
            fin(o.atol) && o.atol > 0.0,
            "atol",
            o.atol,
            "must be positive",
        )?;
        require(
            (MIN_NFFT..=MAX_NFFT).contains(&o.nfft),
            "nfft",
            o.nfft as f64,
            "must be between 16 and 2^24 samples",
        )?;
        require(
            (1..=100).contains(&o.harmonics),
            "harmonics",
            f64::from(o.harmonics),
            "must be between 1 and 100",
        )?;
        require(
            fin(o.peak_threshold) && o.peak_threshold > 0.0 && o.peak_threshold <= 1.0,
            "peak_threshold",
            o.peak_threshold,
            "must lie in (0, 1]",
        )?;
        require(
            (1..=MAX_PEAKS).contains(&o.max_peaks),
            "max_peaks",
            o.max_peaks as f64,
            "must be between 1 and 100000",
        )?;
        require(
            fin(o.presence_factor) && (1.0..=1e6).contains(&o.presence_factor),
            "presence_factor",
            o.presence_factor,
            "must be between 1 and 1e6 (a multiple of the local noise floor)",
        )?;
        require(
            o.max_steps >= 1,
            "max_steps",
            o.max_steps as f64,
            "must be at least 1",
        )?;
        require(
            fin(o.divergence_factor) && o.divergence_factor > 1.0 && o.divergence_factor <= 1e12,
            "divergence_factor",
            o.divergence_factor,
            "must be greater than 1 and at most 1e12",
        )?;
        if let Some(ts) = o.t_settle {
            require(
                fin(ts) && ts >= 0.0 && ts < o.t_end,
                "t_settle",
                ts,
                "must lie in [0, t_end)",
            )?;
        }
        let needed_s = o.nfft as f64 / o.sample_rate_hz;
        let window_s = o.t_end - o.t_settle.unwrap_or(0.0);
        // The window is whole samples; one sample of slack absorbs the grid's rounding.
        if needed_s > window_s + 0.5 / o.sample_rate_hz {
            return Err(SettingsError::WindowTooShort {
                nfft: o.nfft,
                sample_rate_hz: o.sample_rate_hz,
                needed_s,
                window_s,
            });
        }
        Ok(SimulationSettings(self))
    }
}

impl SimulationSettings {
    pub fn options(&self) -> &SimulationOptions {
        &self.0
    }

    /// Stepper options derived from these settings.
    pub(crate) fn stepper_options(&self) -> StepperOptions {
        StepperOptions {
            rtol: self.0.rtol,
            atol: self.0.atol,
            jacobian: self.0.jacobian,
            ..StepperOptions::default()
        }
    }
}
