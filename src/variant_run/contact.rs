//! A gearbox with backlash: its steady state by shooting from several starts (the orbit a
//! run from rest settles on when one is stable, else time integration), and the speed
//! response's metrics of any variant.

use super::blank::{append_reason, failed};
use super::integrated::integrated_variant;
use super::modes::shot_modes;
use super::periodic::fill_orbit;
use crate::campbell::SpeedRange;
use crate::model::Gearbox;
use crate::nonlinear::{attractors, speed_response, AttractorOptions, ResponseOptions};
use crate::orbit::{BranchEnd, ShootingOptions};
use crate::row::{RowStatus, SteadyState, VariantResult, VariantRow};
use crate::simulation::simulate;
use crate::study::Study;
use std::time::Instant;

/// Samples per period of each speed-response orbit (its dynamic factor needs the peak, not
/// the harmonics).
const RESPONSE_SAMPLES: usize = 128;

/// The steady state of a gearbox with backlash by shooting from several starts: the orbit a
/// run from rest settles on when one is stable, else time integration.
pub(super) fn contact_variant(
    row: VariantRow,
    gearbox: &Gearbox,
    study: &Study,
    range: SpeedRange,
) -> VariantResult {
    let started = Instant::now();
    let signal = study.simulation.options().signal;
    let samples = study.analysis.samples_per_period;
    let search = AttractorOptions {
        samples_per_period: samples,
        ..AttractorOptions::default()
    };
    let found = attractors(gearbox, signal, &search);
    let (count, coexisting, fallback_reason) = match &found {
        Ok(f) => (
            f.periodic.orbits.len() as u32,
            Some(f.periodic.coexisting()),
            None,
        ),
        Err(e) => (0, None, Some(e.to_string())),
    };
    let (attractor_count, worst) = found.as_ref().map_or((0, f64::NAN), |f| {
        (f.count() as u32, f.worst_dynamic_factor())
    });
    let preferred = found
        .as_ref()
        .ok()
        .and_then(|f| f.periodic.preferred().map(|o| (o, f.periodic.rhs_evals)));
    let Some((orbit, rhs_evals)) = preferred else {
        let why = fallback_reason.unwrap_or_else(|| {
            format!(
                "no stable periodic orbit among the {count} found from {} starts",
                search.start_count()
            )
        });
        let mut result = integrated_variant(
            row,
            gearbox,
            study,
            range,
            simulate(gearbox, &study.simulation),
        );
        result.row.periodic_orbits = count;
        result.row.coexisting = coexisting;
        result.row.attractors = attractor_count;
        result.row.dynamic_factor_worst = worst;
        append_reason(
            &mut result.row.status_reason,
            &format!("{why}: integrated instead"),
        );
        return result;
    };
    let mut row = row;
    row.steady_method = Some(SteadyState::Periodic);
    if let Err(e) = shot_modes(&mut row, gearbox, study, range) {
        return failed(row, RowStatus::MODAL_FAILURE, e);
    }
    fill_orbit(&mut row, gearbox, study, &orbit.steady);
    row.floquet_max_modulus = orbit.multipliers.max_modulus;
    row.stable = Some(orbit.multipliers.stable);
    row.contact = Some(orbit.contact);
    row.periodic_orbits = count;
    row.coexisting = coexisting;
    row.attractors = attractor_count;
    row.dynamic_factor_worst = worst;
    row.rhs_evals = rhs_evals;
    row.events = orbit.events_per_period;
    row.wall_s = started.elapsed().as_secs_f64();
    VariantResult {
        row,
        spectrum: None,
    }
}

/// The worst dynamic factor over the study's speed range, from the continuation (its time
/// added to the row's `wall_s`).
pub(super) fn response_metrics(
    row: &mut VariantRow,
    gearbox: &Gearbox,
    study: &Study,
    range: SpeedRange,
) {
    let started = Instant::now();
    let opts = ResponseOptions {
        range,
        points: study.analysis.response_points,
        sweep_time_s: 0.0,
        samples_per_period: RESPONSE_SAMPLES,
        harmonics: study.simulation.options().harmonics,
        max_period: crate::nonlinear::DEFAULT_MAX_PERIOD,
        search_points: study.analysis.response_search_points,
        shooting: ShootingOptions::default(),
    };
    match speed_response(gearbox, &opts) {
        Ok(r) => {
            row.dynamic_factor_peak = r.dynamic_factor_peak;
            row.speed_at_peak_rpm = r.speed_at_peak_rpm;
            row.hysteresis_rpm = r.hysteresis_rpm;
            row.peak_period_multiple = r
                .branch_at_peak
                .map_or(0, |id| r.branches[id].period_multiple as u32);
            row.response_branches = r.branches.len() as u32;
            if r.unstable_rpm > 0.0 {
                append_reason(&mut row.status_reason, &format!("the period-1 orbit is unstable over {:.1} rpm of the speed range: dynamic_factor_peak covers the {} other branches traced there, not motion that is not periodic", r.unstable_rpm, r.branches.len() - 1));
            }
            let failed =
                |e: &BranchEnd| matches!(e, BranchEnd::StepTooSmall { .. } | BranchEnd::MaxPoints);
            for b in r.branches.iter().filter(|b| failed(&b.end)) {
                let end = match &b.end {
                    crate::orbit::BranchEnd::StepTooSmall { parameter } => {
                        format!(
                            "the corrector failed down to its smallest step at {parameter:.1} rpm"
                        )
                    }
                    other => other.to_string(),
                };
                append_reason(&mut row.status_reason, &format!("speed response branch {} ended early ({end}): dynamic_factor_peak covers only the traced part", b.id));
            }
        }
        Err(e) => append_reason(&mut row.status_reason, &format!("speed response: {e}")),
    }
    row.wall_s += started.elapsed().as_secs_f64();
}
