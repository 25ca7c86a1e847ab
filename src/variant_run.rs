//! One variant of a study, run and reduced to a row of metrics (and optionally its spectrum).
//! Pure: the runner at the edge writes the rows.

use std::time::Instant;

use crate::campbell::{
    api684, critical_margin, excitations, resonance_margin, ResonanceMargin, SpeedRange,
};
use crate::floquet::{self, FloquetAnalysis, PeriodicSteadyState};
use crate::modal;
use crate::modal::{ModalError, StrainEnergy};
use crate::model::{
    CharacteristicFrequencies, ContactShare, Gearbox, GearboxParams, ParamError, ParamKey,
};
use crate::nonlinear::{attractors, speed_response, AttractorOptions, ResponseOptions};
use crate::orbit::{BranchEnd, ShootingOptions};
use crate::row::{
    RowStatus, SpectrumRows, SteadyState, TrackedColumns, VariantId, VariantResult, VariantRow,
    MODES,
};
use crate::simulation::{simulate, simulate_lanes, SimulationReport};
use crate::solver::lanes::LANES;
use crate::study::{SpectraPolicy, Stability, Study};

/// Samples per period of each speed-response orbit (its dynamic factor needs the peak, not
/// the harmonics).
const RESPONSE_SAMPLES: usize = 128;

/// A periodic orbit's harmonic is present when above this fraction of its largest (the
/// orbit has no noise floor: what is not a harmonic is exactly zero).
const PERIODIC_PRESENCE: f64 = 1e-9;

/// Runs variant `index` of `study`.
pub fn run_variant(study: &Study, index: u64) -> VariantResult {
    let variant = study.variant(index);
    run_params(study, index, variant.id, &variant.params)
}

/// Runs variants `indices` of `study`, in their order: those integrated by RK45 four at a
/// time in SIMD lanes (`simulation::simulate_lanes`), with the rows each gives alone.
pub fn run_variants(study: &Study, indices: &[u64]) -> Vec<VariantResult> {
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

/// A simulation already run for a variant (or its failure).
type Integrated = Result<SimulationReport, ModalError>;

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

/// The steady state of a gearbox with backlash by shooting from several starts: the orbit a
/// run from rest settles on when one is stable, else time integration.
fn contact_variant(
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
fn response_metrics(row: &mut VariantRow, gearbox: &Gearbox, study: &Study, range: SpeedRange) {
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

/// Appends `text` to a row's reason, after a separator when it already holds one.
fn append_reason(reason: &mut String, text: &str) {
    if !reason.is_empty() {
        reason.push_str("; ");
    }
    reason.push_str(text);
}

/// A row with the variant's parameters and models, every metric NaN or absent.
fn blank_row(index: u64, id: VariantId, params: &GearboxParams, amplitudes: usize) -> VariantRow {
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
fn failed(mut row: VariantRow, status: RowStatus, reason: String) -> VariantResult {
    row.status = status;
    row.status_reason = reason;
    VariantResult {
        row,
        spectrum: None,
    }
}

/// The steady state by shooting: modes, Floquet multipliers and the periodic orbit.
fn periodic_variant(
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

/// The steady state by time integration, with Floquet stability when it applies.
fn integrated_variant(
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

fn set_floquet(row: &mut VariantRow, f: &FloquetAnalysis) {
    row.floquet_max_modulus = f.max_modulus;
    row.stable = Some(f.stable);
}

/// The modes and resonance margin of a variant whose steady state is shot (no run report to
/// take them from), or why the eigen-analysis failed.
fn shot_modes(
    row: &mut VariantRow,
    gearbox: &Gearbox,
    study: &Study,
    range: SpeedRange,
) -> Result<(), String> {
    let modal = modal::analyse(gearbox).map_err(|e| e.to_string())?;
    fill_modes(row, &modal, gearbox, study, range);
    Ok(())
}

fn fill_modes(
    row: &mut VariantRow,
    modal: &modal::ModalAnalysis,
    gearbox: &Gearbox,
    study: &Study,
    range: SpeedRange,
) {
    for (j, m) in modal.modes.iter().enumerate().take(MODES) {
        row.natural_hz[j] = m.natural_frequency_hz;
        row.damping[j] = m.damping_ratio;
    }
    if let Some(reference) = &study.base_modes {
        let matches = modal::track(reference, modal, gearbox.inertia());
        for (t, m) in row.tracked.iter_mut().zip(matches) {
            let mode = &modal.modes[m.index];
            *t = TrackedColumns {
                hz: if m.is_clear() {
                    mode.natural_frequency_hz
                } else {
                    f64::NAN
                },
                mac: m.mac,
                energy: if m.is_clear() {
                    mode.strain_energy
                } else {
                    StrainEnergy::UNKNOWN
                },
            };
        }
    }
    let rays = excitations(gearbox, &study.analysis.orders);
    row.resonance = resonance_margin(&modal.natural_frequencies_hz(), &rays, range);
    row.critical = critical_margin(modal, &rays, range, study.analysis.critical_energy);
    let check = api684::check_gearbox(
        gearbox,
        modal,
        study.analysis.orders.mesh_harmonics,
        range,
        study.analysis.critical_energy,
    );
    row.api684_separation = check.separation;
}

/// The steady metrics from the periodic orbit (stability from the same monodromy matrix).
fn periodic_row(row: &mut VariantRow, gearbox: &Gearbox, study: &Study) {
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
fn fill_orbit(row: &mut VariantRow, gearbox: &Gearbox, study: &Study, pss: &PeriodicSteadyState) {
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

fn fill_row(row: &mut VariantRow, r: &SimulationReport) {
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

#[cfg(test)]
mod tests {
    use super::append_reason;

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
