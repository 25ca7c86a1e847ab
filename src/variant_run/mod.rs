//! One variant of a study, run and reduced to a row of metrics (and optionally its spectrum).
//! Pure: the runner at the edge writes the rows. This file dispatches a variant to its path
//! ([`contact`]: backlash, [`periodic`]: a linear periodic gearbox by shooting,
//! [`integrated`]: time integration) and holds the row every path starts from; [`modes`]
//! fills the modes, margins and API 684 that every path shares.

mod blank;
mod contact;
mod integrated;
mod modes;
mod periodic;

use crate::model::{Gearbox, GearboxParams, ParamError};
use crate::row::{RowStatus, SteadyState, VariantId, VariantResult};
use crate::simulation::{simulate, simulate_lanes};
use crate::solver::lanes::LANES;
use crate::study::Study;
use blank::{blank_row, failed, Integrated};
use contact::{contact_variant, response_metrics};
use integrated::integrated_variant;
use periodic::periodic_variant;

/// Runs variant `index` of `study`.
pub fn run_variant(study: &Study, index: u64) -> VariantResult {
    let variant = study.variant(index);
    run_params(study, index, variant.id, &variant.params)
}

/// Runs variants `indices` of `study`, in their order: those integrated by RK45 four at a
/// time in SIMD lanes (`simulation::simulate_lanes`), with the rows each gives alone.
pub(crate) fn run_variants(study: &Study, indices: &[u64]) -> Vec<VariantResult> {
    let variants: Vec<_> = indices.iter().map(|&i| (i, study.variant(i))).collect();
    let validated: Vec<_> = variants.iter().map(|(_, v)| v.params.validate()).collect();
    let mut reports: Vec<Option<Integrated>> = variants.iter().map(|_| None).collect();
    let integrated: Vec<usize> = (0..variants.len())
        .filter(|&j| validated[j].as_ref().is_ok_and(|g| integrates(study, g)))
        .collect();
    for group in integrated.chunks_exact(LANES) {
        let boxes: [&Gearbox; LANES] =
            std::array::from_fn(|l| validated[group[l]].as_ref().expect("validated"));
        let found = simulate_lanes(boxes, &study.simulation);
        for (&j, report) in group.iter().zip(found) {
            reports[j] = Some(report);
        }
    }
    variants
        .into_iter()
        .zip(validated)
        .zip(reports)
        .map(|(((index, v), g), report)| run_validated(study, index, v.id, &v.params, g, report))
        .collect()
}

/// Whether `gearbox` is run by [`integrated_variant`] under `study`.
fn integrates(study: &Study, gearbox: &Gearbox) -> bool {
    !(study.analysis.steady_state == SteadyState::Periodic && gearbox.is_periodic())
}

/// Runs one gearbox `params` under `study`'s settings, tagged as variant `index`.
pub fn run_params(
    study: &Study,
    index: u64,
    id: VariantId,
    params: &GearboxParams,
) -> VariantResult {
    run_validated(study, index, id, params, params.validate(), None)
}

/// [`run_params`] with `params` validated, and its simulation when it was already run.
fn run_validated(
    study: &Study,
    index: u64,
    id: VariantId,
    params: &GearboxParams,
    validated: Result<Gearbox, ParamError>,
    report: Option<Integrated>,
) -> VariantResult {
    // The resolved values where validation derived some (km from ISO 6336).
    let resolved = validated.as_ref().map_or(params, |g| g.params());
    let row = blank_row(index, id, resolved, study.characteristic_names().len());
    let gearbox = match validated {
        Ok(g) => g,
        Err(e) => return failed(row, RowStatus::INVALID, e.to_string()),
    };
    let range = study
        .analysis
        .margin_range(params.speed_rpm)
        .expect("validated speeds are positive");
    let mut result = if !integrates(study, &gearbox) {
        if gearbox.has_backlash() {
            contact_variant(row, &gearbox, study, range)
        } else {
            let mut result = periodic_variant(row, &gearbox, study, range);
            // A linear gearbox has one steady state: its orbit, when stable.
            if result.row.stable == Some(true) {
                result.row.attractors = 1;
                result.row.dynamic_factor_worst = result.row.dynamic_factor_max();
            }
            result
        }
    } else {
        let report = report.unwrap_or_else(|| simulate(&gearbox, &study.simulation));
        integrated_variant(row, &gearbox, study, range, report)
    };
    if study.analysis.response_points > 0 && result.row.status == RowStatus::OK {
        response_metrics(&mut result.row, &gearbox, study, range);
    }
    result
}
