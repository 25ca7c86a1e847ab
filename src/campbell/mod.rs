//! Resonance over an operating speed range: the excitations (mesh harmonics, shaft orders,
//! sidebands, tooth repeat), the Campbell diagram, its crossing speeds, the
//! resonance margin, and the resonance-free frequency bands a natural frequency may sit in.
//!
//! In this torsional model the natural frequencies do not depend on speed (no gyroscopic
//! terms), while every mesh harmonic h f_mi grows in proportion to it: the Campbell diagram is
//! horizontal mode lines crossed by rays from the origin. A direct resonance is a crossing
//! f_n = h f_mi; parametric ones sit where f_mi = 2 f_n / k or f_mi = f_nj + f_nk (Lin and
//! Parker, J. Vib. Acoust. 124, 2002).

use serde::Serialize;

pub mod api684;
pub mod excitation;

pub use excitation::{
    excitations, Excitation, ExcitationOrders, OrdersError, DEFAULT_MESH_HARMONICS, MAX_ORDERS,
};

use crate::modal::ModalAnalysis;
use crate::model::{CharacteristicFrequencies, Gearbox};

/// The driver's operating speed range, rpm. A single speed is `min_rpm == max_rpm`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SpeedRange {
    pub min_rpm: f64,
    pub max_rpm: f64,
}

/// Why a speed range cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "speed range [{min_rpm}, {max_rpm}] rpm is not usable: it needs 1e-2 <= min <= max <= 1e5 rpm (the range of speed_rpm)"
)]
pub struct SpeedRangeError {
    pub min_rpm: f64,
    pub max_rpm: f64,
}

impl SpeedRange {
    pub fn new(min_rpm: f64, max_rpm: f64) -> Result<SpeedRange, SpeedRangeError> {
        let (lo, hi) = crate::model::ParamKey::SpeedRpm.range();
        if min_rpm >= lo && min_rpm <= max_rpm && max_rpm <= hi {
            Ok(SpeedRange { min_rpm, max_rpm })
        } else {
            Err(SpeedRangeError { min_rpm, max_rpm })
        }
    }

    /// One speed.
    pub fn at(rpm: f64) -> Result<SpeedRange, SpeedRangeError> {
        SpeedRange::new(rpm, rpm)
    }
}

/// Mesh frequencies per driver rpm [f_m1, f_m2], Hz/rpm: the slopes of the Campbell rays.
pub fn mesh_hz_per_rpm(gearbox: &Gearbox) -> [f64; 2] {
    let cf = CharacteristicFrequencies::of(gearbox);
    let rpm = gearbox.driver_speed() * 60.0 / std::f64::consts::TAU;
    [cf.mesh_hz[0] / rpm, cf.mesh_hz[1] / rpm]
}

/// The smallest relative distance between a natural frequency and an excitation's sweep
/// [f(min_rpm), f(max_rpm)] (0 when the excitation crosses the mode in the range):
/// |f_n - f| / f to the nearer end. At a single speed, |f_n - f| / f.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResonanceMargin {
    /// Infinite when no mode counts; JSON has no infinity, so it is written "inf".
    #[serde(serialize_with = "crate::util::json_float::serialize")]
    pub margin: f64,
    /// The mode (1-based, 0 when no mode counts) and the excitation order it is to.
    pub mode: usize,
    pub order: String,
}

impl ResonanceMargin {
    /// No mode counted: an infinite margin.
    pub fn none() -> ResonanceMargin {
        ResonanceMargin {
            margin: f64::INFINITY,
            mode: 0,
            order: String::new(),
        }
    }

    /// Not computed (a failed variant): NaN.
    pub fn missing() -> ResonanceMargin {
        ResonanceMargin {
            margin: f64::NAN,
            mode: 0,
            order: String::new(),
        }
    }
}

/// The resonance margin of `natural_hz` over `range` from every excitation.
pub fn resonance_margin(
    natural_hz: &[f64],
    excitations: &[Excitation],
    range: SpeedRange,
) -> ResonanceMargin {
    margin_of(natural_hz.iter().copied().enumerate(), excitations, range)
}

/// The critical resonance margin: [`resonance_margin`] over only the modes that hold at
/// least `critical_energy` of their strain energy in the meshes (the modes a mesh's
/// stiffness fluctuation excites and whose resonance loads the teeth; a mode that barely
/// strains a mesh, like the seed's 3458 Hz load-inertia mode, does not count). Infinite,
/// with mode 0, when no mode is critical; `critical_energy = 0` gives the plain margin.
pub fn critical_margin(
    modal: &ModalAnalysis,
    excitations: &[Excitation],
    range: SpeedRange,
    critical_energy: f64,
) -> ResonanceMargin {
    let critical = modal
        .modes
        .iter()
        .enumerate()
        .filter(|(_, m)| m.strain_energy.mesh_total() >= critical_energy)
        .map(|(j, m)| (j, m.natural_frequency_hz));
    margin_of(critical, excitations, range)
}

/// A critical-energy value that is no share of the strain energy.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("{} is not a share of the strain energy: give a value in [0, 1] (0 counts every mode)", crate::util::shown::Shown(*.0))]
pub struct NotAShare(pub f64);

/// `critical_energy` when it is a share of the strain energy, [0, 1].
pub(crate) fn check_critical_energy(share: f64) -> Result<f64, NotAShare> {
    if (0.0..=1.0).contains(&share) {
        Ok(share)
    } else {
        Err(NotAShare(share))
    }
}

/// The frequencies [lo, hi] an excitation sweeps over `range`, Hz.
pub(crate) fn swept(excitation: &Excitation, range: SpeedRange) -> [f64; 2] {
    [
        excitation.hz_per_rpm * range.min_rpm,
        excitation.hz_per_rpm * range.max_rpm,
    ]
}

/// The margin over (0-based mode index, natural frequency) pairs.
pub fn margin_of(
    modes: impl Iterator<Item = (usize, f64)>,
    excitations: &[Excitation],
    range: SpeedRange,
) -> ResonanceMargin {
    let mut best = ResonanceMargin::none();
    for (j, f_n) in modes {
        for e in excitations {
            let [lo, hi] = swept(e, range);
            let margin = if f_n < lo {
                (lo - f_n) / lo
            } else if f_n > hi {
                (f_n - hi) / hi
            } else {
                0.0
            };
            if margin < best.margin {
                best = ResonanceMargin {
                    margin,
                    mode: j + 1,
                    order: e.order.clone(),
                };
            }
        }
    }
    best
}

/// The frequencies (Hz) a natural frequency must stay out of to keep `margin` from an
/// excitation over `range`: ((1 - margin) f(min rpm), (1 + margin) f(max rpm)), the margin's
/// own definition.
pub(crate) fn forbidden_band(excitation: &Excitation, range: SpeedRange, margin: f64) -> [f64; 2] {
    let [lo, hi] = swept(excitation, range);
    [((1.0 - margin) * lo).max(0.0), (1.0 + margin) * hi]
}

/// Frequency intervals [lo, hi] (Hz) inside [0, f_max] where a natural frequency keeps at
/// least `margin` from every excitation over `range`: the complement of the union of the
/// [`forbidden_band`]s. Ascending, disjoint; the last ends at `f_max`.
pub fn resonance_free_bands(
    excitations: &[Excitation],
    range: SpeedRange,
    margin: f64,
    f_max: f64,
) -> Vec<[f64; 2]> {
    let mut forbidden: Vec<[f64; 2]> = excitations
        .iter()
        .map(|e| forbidden_band(e, range, margin))
        .collect();
    forbidden.sort_by(|a, b| a[0].total_cmp(&b[0]));
    let mut bands = Vec::new();
    let mut start = 0.0;
    for [lo, hi] in forbidden {
        if lo > start {
            bands.push([start, lo.min(f_max)]);
        }
        start = f64::max(start, hi);
        if start >= f_max {
            break;
        }
    }
    if start < f_max {
        bands.push([start, f_max]);
    }
    bands.retain(|b| b[1] > b[0]);
    bands
}

/// What a crossing in the Campbell diagram excites.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CrossingKind {
    /// h f_mi = f_n: forced resonance.
    Direct,
    /// f_mi = 2 f_n: primary parametric instability.
    Parametric,
    /// f_mi = f_nj + f_nk: combination parametric instability.
    Combination,
}

/// A speed in the range where an excitation meets a mode (or a pair of modes).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Crossing {
    pub kind: CrossingKind,
    /// e.g. `2f_m1 = f_n3`, `f_m2 = 2f_n1`, `f_m1 = f_n1 + f_n2`.
    pub description: String,
    /// Modes concerned (1-based).
    pub modes: Vec<usize>,
    /// Driver speed of the crossing, rpm.
    pub speed_rpm: f64,
    /// Excitation frequency there, Hz.
    pub freq_hz: f64,
}

/// The Campbell diagram of a gearbox over a speed range.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CampbellDiagram {
    pub range: SpeedRange,
    /// The gearbox's own operating speed, rpm.
    pub nominal_rpm: f64,
    /// Elastic natural frequencies (speed-independent), Hz.
    pub natural_hz: Vec<f64>,
    /// Slopes of the mesh rays [f_m1, f_m2], Hz/rpm (the parametric crossings' excitations).
    pub mesh_hz_per_rpm: [f64; 2],
    pub orders: ExcitationOrders,
    /// Every ray: the excitations of `orders`.
    pub excitations: Vec<Excitation>,
    /// Crossings inside the range, by speed.
    pub crossings: Vec<Crossing>,
    /// Resonance margin over the range, every mode counted.
    pub margin: ResonanceMargin,
}

/// The Campbell diagram of `gearbox` (natural frequencies `natural_hz`) over `range`: direct
/// crossings with every excitation of `orders`, parametric ones with the mesh frequencies.
pub fn campbell(
    gearbox: &Gearbox,
    natural_hz: &[f64],
    range: SpeedRange,
    orders: ExcitationOrders,
) -> CampbellDiagram {
    let slopes = mesh_hz_per_rpm(gearbox);
    let rays = excitations(gearbox, &orders);
    let mut crossings = Vec::new();
    let mut push = |kind, description: String, modes: Vec<usize>, freq_hz: f64, per_rpm: f64| {
        let speed_rpm = freq_hz / per_rpm;
        if speed_rpm >= range.min_rpm && speed_rpm <= range.max_rpm {
            crossings.push(Crossing {
                kind,
                description,
                modes,
                speed_rpm,
                freq_hz,
            });
        }
    };
    for (j, &f_n) in natural_hz.iter().enumerate() {
        for e in &rays {
            let d = format!("{} = f_n{}", e.order, j + 1);
            push(CrossingKind::Direct, d, vec![j + 1], f_n, e.hz_per_rpm);
        }
    }
    for (i, &slope) in slopes.iter().enumerate() {
        let fm = format!("f_m{}", i + 1);
        for (j, &f_n) in natural_hz.iter().enumerate() {
            let d = format!("{fm} = 2f_n{}", j + 1);
            push(CrossingKind::Parametric, d, vec![j + 1], 2.0 * f_n, slope);
            for (k, &f_k) in natural_hz.iter().enumerate().skip(j + 1) {
                let d = format!("{fm} = f_n{} + f_n{}", j + 1, k + 1);
                push(
                    CrossingKind::Combination,
                    d,
                    vec![j + 1, k + 1],
                    f_n + f_k,
                    slope,
                );
            }
        }
    }
    crossings.sort_by(|a, b| a.speed_rpm.total_cmp(&b.speed_rpm));
    CampbellDiagram {
        range,
        nominal_rpm: gearbox.driver_speed() * 60.0 / std::f64::consts::TAU,
        natural_hz: natural_hz.to_vec(),
        mesh_hz_per_rpm: slopes,
        orders,
        margin: resonance_margin(natural_hz, &rays, range),
        excitations: rays,
        crossings,
    }
}
