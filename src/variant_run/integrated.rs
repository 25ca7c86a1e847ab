//! A gearbox integrated in time (RK45, DOP853, BDF or exact propagation): the row filled from
//! the simulation's report, and its spectrum rows.

use super::blank::{append_reason, failed, Integrated};
use super::modes::{fill_modes, set_floquet};
use crate::campbell::SpeedRange;
use crate::floquet;
use crate::model::Gearbox;
use crate::row::{RowStatus, SpectrumRows, SteadyState, VariantResult, VariantRow};
use crate::simulation::SimulationReport;
use crate::study::{SpectraPolicy, Stability, Study};

/// The steady state by time integration, with Floquet stability when it applies.
pub(super) fn integrated_variant(
    mut row: VariantRow,
    gearbox: &Gearbox,
    study: &Study,
    range: SpeedRange,
    report: Integrated,
) -> VariantResult {
    let report = match report {
        Ok(r) => r,
        Err(e) => return failed(row, RowStatus::MODAL_FAILURE, e.to_string()),
    };
    row.status = report.status.into();
    row.status_reason.clone_from(&report.status_reason);
    row.steady_method = Some(SteadyState::Integrate);
    fill_modes(&mut row, &report.modal, gearbox, study, range);
    fill_row(&mut row, &report);
    if study.analysis.stability == Stability::Floquet
        && gearbox.is_periodic()
        && !gearbox.has_backlash()
    {
        match floquet::analyse_with(gearbox, report.period_map.as_ref()) {
            Ok(f) => set_floquet(&mut row, &f),
            Err(e) => append_reason(&mut row.status_reason, &format!("Floquet: {e}")),
        }
    }
    let spectrum = spectrum_rows(&report, study.output.spectra);
    VariantResult { row, spectrum }
}

pub(super) fn fill_row(row: &mut VariantRow, r: &SimulationReport) {
    row.steps = r.solver.stats.steps;
    row.rejected_steps = r.solver.stats.rejected_steps;
    row.rhs_evals = r.solver.stats.rhs_evals;
    row.events = r.solver.stats.events;
    row.wall_s = r.solver.wall_s;
    if let Some(m) = &r.metrics {
        row.amplitudes = r.characteristic.iter().map(|c| c.amplitude).collect();
        row.windowed_amplitudes = r
            .characteristic
            .iter()
            .map(|c| c.windowed_amplitude)
            .collect();
        row.present = r.characteristic.iter().map(|c| Some(c.present)).collect();
        row.signal_rms = m.signal_rms;
        row.dynamic_factor = m.dynamic_factor;
        row.mesh_force_min = m.mesh_force_min;
        row.contact = Some(m.contact);
        row.transient_residual = m.transient_residual;
    }
}

pub(super) fn spectrum_rows(r: &SimulationReport, policy: SpectraPolicy) -> Option<SpectrumRows> {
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
