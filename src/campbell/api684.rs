//! The torsional separation rule of API 684 (2nd ed., 2005, section 3.3, "Torsional
//! analysis"; the same 10 % rule API 613 section 2.8 and API 617 set for the train): every
//! torsional natural frequency keeps at least 10 % from every excitation frequency over the
//! operating speed range, or a forced response analysis shows the resonance harmless.
//!
//! Where the standard leaves the choice, gearsweep assumes:
//! - the modes that count are those holding at least the study's critical share of their
//!   strain energy in the meshes (a mode living in a shaft alone barely loads the teeth);
//! - the excitations are the mesh harmonics 1..H of both meshes and the 1x and 2x orders of
//!   all three shafts (unbalance and misalignment), swept over the operating range;
//! - the separation is the resonance margin's own: |f_n - f_e| / f_e at the band's nearer
//!   end, so 10 % means f_n <= 0.9 f_e(min rpm) or f_n >= 1.1 f_e(max rpm);
//! - the amplification factor of a mode is 1 / (2 zeta) from its modal damping ratio (the
//!   peak of a single-degree-of-freedom resonance; API 684 defines AF by the half-power
//!   bandwidth, which is the same for light damping).

use serde::Serialize;

use super::{
    excitations, margin_of, swept, Excitation, ExcitationOrders, ResonanceMargin, SpeedRange,
};
use crate::modal::ModalAnalysis;
use crate::model::Gearbox;

/// The separation API 684 requires, as a share of the excitation frequency.
pub const REQUIRED_SEPARATION: f64 = 0.10;
/// Shaft orders among the excitations: 1x and 2x running speed.
pub const SHAFT_ORDERS: u32 = 2;

/// The excitation orders the check uses with `mesh_harmonics` mesh harmonics.
pub fn orders(mesh_harmonics: u32) -> ExcitationOrders {
    ExcitationOrders {
        shaft_orders: SHAFT_ORDERS,
        ..ExcitationOrders::mesh(mesh_harmonics)
    }
}

/// One mode against the rule.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModeCheck {
    /// 1-based.
    pub mode: usize,
    pub natural_frequency_hz: f64,
    pub damping_ratio: f64,
    /// 1 / (2 zeta).
    pub amplification_factor: f64,
    /// Share of its strain energy in the meshes, 0-1.
    pub mesh_energy_share: f64,
    /// Whether it counts (its mesh share reaches the critical share).
    pub critical: bool,
    /// Its separation from the nearest excitation over the range, and that excitation.
    pub separation: ResonanceMargin,
    /// Separation of at least [`REQUIRED_SEPARATION`] (a mode that does not count passes).
    pub pass: bool,
    /// For a critical mode that fails: the driver speed in the range where the nearest
    /// excitation meets it, or comes closest, rpm.
    pub resonance_rpm: Option<f64>,
    /// The dynamic factors of the linear steady state at that speed [mesh 1, 2], when the
    /// caller computed the forced response there.
    pub forced_dynamic_factor: Option<[f64; 2]>,
}

/// The rule applied to every mode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TorsionalCheck {
    pub standard: &'static str,
    pub required_separation: f64,
    pub range: SpeedRange,
    pub orders: ExcitationOrders,
    pub critical_energy: f64,
    pub modes: Vec<ModeCheck>,
    /// Every critical mode passes.
    pub pass: bool,
    /// The smallest separation of a critical mode (infinite when none counts).
    #[serde(serialize_with = "crate::util::json_float::serialize")]
    pub separation: f64,
}

/// Applies the rule to `modal` with the excitations `rays` (from [`orders`]) over `range`.
pub fn check(
    modal: &ModalAnalysis,
    rays: &[Excitation],
    orders: ExcitationOrders,
    range: SpeedRange,
    critical_energy: f64,
) -> TorsionalCheck {
    let modes: Vec<ModeCheck> = modal
        .modes
        .iter()
        .enumerate()
        .map(|(j, m)| {
            let share = m.strain_energy.mesh_total();
            let critical = share >= critical_energy;
            let separation = margin_of(std::iter::once((j, m.natural_frequency_hz)), rays, range);
            let pass = !critical || separation.margin >= REQUIRED_SEPARATION;
            let resonance_rpm = (!pass)
                .then(|| rays.iter().find(|e| e.order == separation.order))
                .flatten()
                .map(|e| meeting_speed(e, m.natural_frequency_hz, range));
            ModeCheck {
                mode: j + 1,
                natural_frequency_hz: m.natural_frequency_hz,
                damping_ratio: m.damping_ratio,
                amplification_factor: 1.0 / (2.0 * m.damping_ratio),
                mesh_energy_share: share,
                critical,
                separation,
                pass,
                resonance_rpm,
                forced_dynamic_factor: None,
            }
        })
        .collect();
    let separation = modes
        .iter()
        .filter(|m| m.critical)
        .map(|m| m.separation.margin)
        .fold(f64::INFINITY, f64::min);
    TorsionalCheck {
        standard: "API 684 (2005) section 3.3: torsional natural frequencies at least 10 % from every excitation over the operating range",
        required_separation: REQUIRED_SEPARATION,
        range,
        orders,
        critical_energy,
        pass: modes.iter().all(|m| m.pass),
        modes,
        separation,
    }
}

/// The rule for `gearbox` with `mesh_harmonics` mesh harmonics among its excitations: the
/// one entry the commands, the report and the study rows use.
pub(crate) fn check_gearbox(
    gearbox: &Gearbox,
    modal: &ModalAnalysis,
    mesh_harmonics: u32,
    range: SpeedRange,
    critical_energy: f64,
) -> TorsionalCheck {
    let orders = orders(mesh_harmonics);
    check(
        modal,
        &excitations(gearbox, &orders),
        orders,
        range,
        critical_energy,
    )
}

/// The driver speed in `range` where excitation `e` meets `f_n`, or comes closest, rpm.
fn meeting_speed(e: &Excitation, f_n: f64, range: SpeedRange) -> f64 {
    let [lo, hi] = swept(e, range);
    if f_n <= lo {
        range.min_rpm
    } else if f_n >= hi {
        range.max_rpm
    } else {
        f_n / e.hz_per_rpm
    }
}
