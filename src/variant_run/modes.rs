//! The modes of a variant: natural frequencies, strain-energy shares, resonance margins,
//! API 684, and the Floquet verdict.

use crate::campbell::{api684, critical_margin, excitations, resonance_margin, SpeedRange};
use crate::floquet::FloquetAnalysis;
use crate::modal::{self, StrainEnergy};
use crate::model::Gearbox;
use crate::row::{TrackedColumns, VariantRow, MODES};
use crate::study::Study;

pub(super) fn set_floquet(row: &mut VariantRow, f: &FloquetAnalysis) {
    row.floquet_max_modulus = f.max_modulus;
    row.stable = Some(f.stable);
}

/// The modes and resonance margin of a variant whose steady state is shot (no run report to
/// take them from), or why the eigen-analysis failed.
pub(super) fn shot_modes(
    row: &mut VariantRow,
    gearbox: &Gearbox,
    study: &Study,
    range: SpeedRange,
) -> Result<(), String> {
    let modal = modal::analyse(gearbox).map_err(|e| e.to_string())?;
    fill_modes(row, &modal, gearbox, study, range);
    Ok(())
}

pub(super) fn fill_modes(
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
