//! A linear periodic gearbox: its periodic steady state by shooting, and the row filled
//! from the orbit.

use super::blank::failed;
use super::modes::{set_floquet, shot_modes};
use crate::campbell::SpeedRange;
use crate::floquet::{self, PeriodicSteadyState};
use crate::model::{CharacteristicFrequencies, ContactShare, Gearbox};
use crate::row::{RowStatus, SteadyState, VariantResult, VariantRow};
use crate::study::Study;
use std::time::Instant;

/// A periodic orbit's harmonic is present when above this fraction of its largest (the
/// orbit has no noise floor: what is not a harmonic is exactly zero).
const PERIODIC_PRESENCE: f64 = 1e-9;

/// The steady state by shooting: modes, Floquet multipliers and the periodic orbit.
pub(super) fn periodic_variant(
    mut row: VariantRow,
    gearbox: &Gearbox,
    study: &Study,
    range: SpeedRange,
) -> VariantResult {
    let started = Instant::now();
    row.steady_method = Some(SteadyState::Periodic);
    if let Err(e) = shot_modes(&mut row, gearbox, study, range) {
        return failed(row, RowStatus::MODAL_FAILURE, e);
    }
    periodic_row(&mut row, gearbox, study);
    row.wall_s = started.elapsed().as_secs_f64();
    VariantResult {
        row,
        spectrum: None,
    }
}

/// The steady metrics from the periodic orbit (stability from the same monodromy matrix).
pub(super) fn periodic_row(row: &mut VariantRow, gearbox: &Gearbox, study: &Study) {
    let fail = |row: &mut VariantRow, status: RowStatus, reason: String| {
        row.status = status;
        row.status_reason = reason;
    };
    let map = match floquet::monodromy(gearbox) {
        Ok(m) => m,
        Err(e) => return fail(row, RowStatus::NON_FINITE, e.to_string()),
    };
    let (phi, period, evals) = (&map.monodromy.phi, map.period_s, map.stats.rhs_evals);
    row.rhs_evals = evals;
    let f = match floquet::multipliers(phi, period, evals) {
        Ok(f) => f,
        Err(e) => return fail(row, RowStatus::MODAL_FAILURE, e.to_string()),
    };
    set_floquet(row, &f);
    if !f.stable {
        let reason = format!(
            "largest Floquet multiplier |mu| = {:.4} > 1: parametric instability, growing at {:.3}/s; no steady state",
            f.max_modulus, f.growth_rate
        );
        return fail(row, RowStatus::UNSTABLE, reason);
    }
    let options = study.simulation.options();
    let pss = match floquet::orbit(
        gearbox,
        &map,
        study.analysis.samples_per_period,
        options.signal,
    ) {
        Ok(p) => p,
        Err(e) => return fail(row, RowStatus::NON_FINITE, e.to_string()),
    };
    row.rhs_evals += pss.rhs_evals;
    fill_orbit(row, gearbox, study, &pss);
}

/// The steady metrics of a periodic orbit.
pub(super) fn fill_orbit(
    row: &mut VariantRow,
    gearbox: &Gearbox,
    study: &Study,
    pss: &PeriodicSteadyState,
) {
    let options = study.simulation.options();
    row.amplitudes = CharacteristicFrequencies::of(gearbox)
        .named(options.harmonics)
        .iter()
        .map(|c| pss.amplitude_at(c.freq_hz))
        .collect();
    row.windowed_amplitudes.clone_from(&row.amplitudes);
    let top = pss.signal_harmonics[1..]
        .iter()
        .copied()
        .fold(0.0, f64::max);
    row.present = row
        .amplitudes
        .iter()
        .map(|a| Some(*a > PERIODIC_PRESENCE * top))
        .collect();
    row.signal_rms = pss.signal_rms;
    row.dynamic_factor = pss.dynamic_factor;
    row.mesh_force_min = pss.mesh_force_min;
    row.contact.get_or_insert(ContactShare::IN_CONTACT);
    // The orbit is the steady state itself: no start-up transient remains.
    row.transient_residual = 0.0;
}
