//! One variant of a study, run and reduced to a row of metrics (and optionally its spectrum).
//! Pure: the runner at the edge writes the rows.

use serde::Serialize;

use crate::modal::ModalAnalysis;
use crate::model::{harmonic_name, CharacteristicFrequencies, MeshPhase, ParamKey, N_DOF};
use crate::simulation::{simulate, SimulationReport};
use crate::study::{SpectraPolicy, Study, VariantId};

/// Elastic modes of the six-DOF model.
pub const MODES: usize = N_DOF - 1;

/// The smallest relative distance |f_n - h f_m| / (h f_m) between any natural frequency and
/// any mesh harmonic h = 1..=harmonics, with the mode (1-based) and harmonic it is to.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResonanceMargin {
    pub margin: f64,
    pub mode: usize,
    pub harmonic: String,
}

pub fn resonance_margin(
    modal: &ModalAnalysis,
    cf: &CharacteristicFrequencies,
    harmonics: u32,
) -> ResonanceMargin {
    let mut best = ResonanceMargin {
        margin: f64::INFINITY,
        mode: 0,
        harmonic: String::new(),
    };
    for (j, f_n) in modal.natural_frequencies_hz().iter().enumerate() {
        for (i, f_m) in cf.mesh_hz.iter().enumerate() {
            for h in 1..=harmonics {
                let f = f64::from(h) * f_m;
                let margin = (f_n - f).abs() / f;
                if margin < best.margin {
                    best = ResonanceMargin {
                        margin,
                        mode: j + 1,
                        harmonic: harmonic_name(h, &format!("f_m{}", i + 1)),
                    };
                }
            }
        }
    }
    best
}

/// One row of the variants table. Metrics of a variant that did not complete are NaN.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VariantRow {
    pub index: u64,
    pub id: VariantId,
    /// `ok`, `unstable`, `non_finite`, `step_size_underflow`, `max_steps`, `singular_matrix`, or `invalid`
    /// (non-physical parameters) and `modal_failure`.
    pub status: String,
    pub status_reason: String,
    /// Parameter values in [`ParamKey::columns`] order.
    pub params: Vec<f64>,
    /// Driver and load torque profiles, as text (`constant`, `sinusoid(a=0.1,f=2Hz,...)`).
    pub driver_torque_profile: String,
    pub load_torque_profile: String,
    /// `time` or `rotation`.
    pub mesh_phase: String,
    pub natural_hz: [f64; MODES],
    pub damping: [f64; MODES],
    pub resonance: ResonanceMargin,
    /// Amplitudes at the characteristic frequencies, in [`characteristic_names`] order.
    pub amplitudes: Vec<f64>,
    pub signal_rms: f64,
    pub dynamic_factor: [f64; 2],
    pub mesh_force_min: [f64; 2],
    pub transient_residual: f64,
    pub steps: u64,
    pub rejected_steps: u64,
    pub rhs_evals: u64,
    /// Wall time of the integration, s (the one column that differs between runs).
    pub wall_s: f64,
}

/// A variant's spectrum rows (long format), as the study's spectra policy keeps them.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct SpectrumRows {
    pub freq_hz: Vec<f64>,
    pub amplitude: Vec<f64>,
    /// Peak labels (peaks policy only).
    pub label: Vec<Option<String>>,
}

/// Result of one variant.
#[derive(Debug, Clone, PartialEq)]
pub struct VariantResult {
    pub row: VariantRow,
    pub spectrum: Option<SpectrumRows>,
}

/// Names of the characteristic-frequency amplitude columns (without prefix), fixed by the
/// study's harmonics setting.
pub fn characteristic_names(study: &Study) -> Vec<String> {
    let harmonics = study.simulation.options().harmonics;
    let mut names: Vec<String> = (1..=3).map(|i| format!("f_r{i}")).collect();
    for i in 1..=2 {
        names.extend((1..=harmonics.max(1)).map(|h| harmonic_name(h, &format!("f_m{i}"))));
    }
    names.extend(["f_ap1", "f_ap2", "f_tr1", "f_tr2"].map(String::from));
    names
}

/// Runs variant `index` of `study`.
pub fn run_variant(study: &Study, index: u64) -> VariantResult {
    let variant = study.variant(index);
    let params: Vec<f64> = ParamKey::columns()
        .map(|k| k.get(&variant.params).expect("column"))
        .collect();
    let names = characteristic_names(study);
    let nan_row = |status: &str, reason: String| VariantRow {
        index,
        id: variant.id,
        status: status.to_string(),
        status_reason: reason,
        params: params.clone(),
        driver_torque_profile: variant.params.loading.driver.to_string(),
        load_torque_profile: variant.params.loading.load.to_string(),
        mesh_phase: match variant.params.mesh_phase {
            MeshPhase::Time => "time".into(),
            MeshPhase::Rotation => "rotation".into(),
        },
        natural_hz: [f64::NAN; MODES],
        damping: [f64::NAN; MODES],
        resonance: ResonanceMargin {
            margin: f64::NAN,
            mode: 0,
            harmonic: String::new(),
        },
        amplitudes: vec![f64::NAN; names.len()],
        signal_rms: f64::NAN,
        dynamic_factor: [f64::NAN; 2],
        mesh_force_min: [f64::NAN; 2],
        transient_residual: f64::NAN,
        steps: 0,
        rejected_steps: 0,
        rhs_evals: 0,
        wall_s: 0.0,
    };
    let gearbox = match variant.params.validate() {
        Ok(g) => g,
        Err(e) => {
            return VariantResult {
                row: nan_row("invalid", e.to_string()),
                spectrum: None,
            }
        }
    };
    let report = match simulate(&gearbox, &study.simulation) {
        Ok(r) => r,
        Err(e) => {
            return VariantResult {
                row: nan_row("modal_failure", e.to_string()),
                spectrum: None,
            }
        }
    };
    let mut row = nan_row(report.status.name(), report.status_reason.clone());
    fill_row(&mut row, &report, study.simulation.options().harmonics);
    let spectrum = spectrum_rows(&report, study.output.spectra);
    VariantResult { row, spectrum }
}

fn fill_row(row: &mut VariantRow, r: &SimulationReport, harmonics: u32) {
    for (j, m) in r.modal.modes.iter().enumerate().take(MODES) {
        row.natural_hz[j] = m.natural_frequency_hz;
        row.damping[j] = m.damping_ratio;
    }
    row.resonance = resonance_margin(&r.modal, &r.frequencies, harmonics);
    row.steps = r.solver.stats.steps;
    row.rejected_steps = r.solver.stats.rejected_steps;
    row.rhs_evals = r.solver.stats.rhs_evals;
    row.wall_s = r.solver.wall_s;
    if let Some(m) = &r.metrics {
        row.amplitudes = r.characteristic.iter().map(|c| c.amplitude).collect();
        row.signal_rms = m.signal_rms;
        row.dynamic_factor = m.dynamic_factor;
        row.mesh_force_min = m.mesh_force_min;
        row.transient_residual = m.transient_residual;
    }
}

fn spectrum_rows(r: &SimulationReport, policy: SpectraPolicy) -> Option<SpectrumRows> {
    let spectrum = r.spectrum.as_ref()?;
    match policy {
        SpectraPolicy::None => None,
        SpectraPolicy::Peaks => Some(SpectrumRows {
            freq_hz: r.peaks.iter().map(|p| p.freq_hz).collect(),
            amplitude: r.peaks.iter().map(|p| p.amplitude).collect(),
            label: r.peaks.iter().map(|p| p.label.clone()).collect(),
        }),
        SpectraPolicy::Full => Some(SpectrumRows {
            freq_hz: (0..spectrum.amplitude.len())
                .map(|k| spectrum.freq(k))
                .collect(),
            amplitude: spectrum.amplitude.clone(),
            label: Vec::new(),
        }),
    }
}
