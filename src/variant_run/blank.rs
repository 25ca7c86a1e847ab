//! The row every path of a variant starts from, and the ways a path ends it or adds to it.

use crate::campbell::ResonanceMargin;
use crate::modal::ModalError;
use crate::model::{GearboxParams, ParamKey};
use crate::row::{RowStatus, TrackedColumns, VariantId, VariantResult, VariantRow, MODES};
use crate::simulation::SimulationReport;

/// A simulation already run for a variant (or its failure).
pub(super) type Integrated = Result<SimulationReport, ModalError>;

/// Appends `text` to a row's reason, after a separator when it already holds one.
pub(super) fn append_reason(reason: &mut String, text: &str) {
    if !reason.is_empty() {
        reason.push_str("; ");
    }
    reason.push_str(text);
}

/// A row with the variant's parameters and models, every metric NaN or absent.
pub(super) fn blank_row(
    index: u64,
    id: VariantId,
    params: &GearboxParams,
    amplitudes: usize,
) -> VariantRow {
    VariantRow {
        index,
        id,
        status: RowStatus::OK,
        status_reason: String::new(),
        params: ParamKey::columns()
            .map(|k| k.get(params).expect("column"))
            .collect(),
        driver_torque_profile: params.loading.driver.to_string(),
        load_torque_profile: params.loading.load.to_string(),
        models: params.models,
        natural_hz: [f64::NAN; MODES],
        damping: [f64::NAN; MODES],
        tracked: [TrackedColumns::UNKNOWN; MODES],
        resonance: ResonanceMargin::missing(),
        critical: ResonanceMargin::missing(),
        steady_method: None,
        floquet_max_modulus: f64::NAN,
        stable: None,
        amplitudes: vec![f64::NAN; amplitudes],
        windowed_amplitudes: vec![f64::NAN; amplitudes],
        present: vec![None; amplitudes],
        signal_rms: f64::NAN,
        dynamic_factor: [f64::NAN; 2],
        mesh_force_min: [f64::NAN; 2],
        contact: None,
        periodic_orbits: 0,
        coexisting: None,
        attractors: 0,
        dynamic_factor_worst: f64::NAN,
        api684_separation: f64::NAN,
        dynamic_factor_peak: f64::NAN,
        speed_at_peak_rpm: f64::NAN,
        hysteresis_rpm: f64::NAN,
        peak_period_multiple: 0,
        response_branches: 0,
        transient_residual: f64::NAN,
        steps: 0,
        rejected_steps: 0,
        rhs_evals: 0,
        events: 0,
        wall_s: 0.0,
    }
}

/// `row` ended with `status` before any metric.
pub(super) fn failed(mut row: VariantRow, status: RowStatus, reason: String) -> VariantResult {
    row.status = status;
    row.status_reason = reason;
    VariantResult {
        row,
        spectrum: None,
    }
}

#[cfg(test)]
mod tests {
    use crate::variant_run::blank::append_reason;

    #[test]
    fn a_reason_gets_a_separator_only_between_parts() {
        // The Floquet failure of an integrated variant used to start an empty reason with "; ".
        let mut reason = String::new();
        append_reason(&mut reason, "Floquet: no convergence");
        assert_eq!(reason, "Floquet: no convergence");
        append_reason(&mut reason, "speed response: none");
        assert_eq!(reason, "Floquet: no convergence; speed response: none");
    }
}
