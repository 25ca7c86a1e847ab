//! Raw gearbox parameters: what a user wrote, every value a plain number, not yet checked.
//! [`GearboxParams::validate`] (in [`super::validate`]) turns them into a [`super::Gearbox`].

use serde::Serialize;

use super::choices::{ModelChoice, Models};
use super::iso6336::MeshStiffnessSource;
use super::loads::Loading;
use super::mesh_shape::MeshShape;
use super::tooth_geometry::StageGeometry;

/// The model choices that need the tooth geometry (pressure angle, addendum, profile
/// shifts); the seed's sinusoid with km as given does not.
pub const TOOTH_GEOMETRY_USERS: &[ModelChoice] = &[
    ModelChoice::MeshShape(MeshShape::Rectangular),
    ModelChoice::MeshShape(MeshShape::ContactLength),
    ModelChoice::MeshStiffness(MeshStiffnessSource::Iso6336),
];

/// Torsional stiffness and damping of one shaft.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct ShaftParams {
    /// Torsional stiffness, N m/rad.
    pub stiffness: f64,
    /// Torsional viscous damping, N m s/rad.
    pub damping: f64,
}

/// Mesh stiffness of one stage: k(t) = km - kv cos(2 pi f_m t), kv = kv_ratio * km (seed eq. 3).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct MeshParams {
    /// Mean mesh stiffness km along the line of action, N/m.
    pub stiffness: f64,
    /// Stiffness variation kv as a fraction of km, dimensionless, in [0, 1).
    pub kv_ratio: f64,
    /// Viscous mesh damping as a damping ratio of the mesh's own mode (the two gears on the
    /// mean mesh stiffness), dimensionless (default 0, as the seed).
    pub damping_ratio: f64,
    /// Face width, m (default 0: not given; needed by helical contact lengths and ISO 6336).
    pub face_width: f64,
    /// Helix angle at the reference circle, degrees (default 0: spur, as the seed).
    pub helix_angle_deg: f64,
    /// Backlash b along the line of action, m (default 0: both flanks always in contact, the
    /// seed's linear mesh). With b > 0 the teeth separate when the deflection falls below 0
    /// and the back flanks touch below -b.
    pub backlash: f64,
}

/// Manufacturing errors of the four gears [pinion 1, gear 1, pinion 2, gear 2], along the
/// line of action; all zero by default (the seed's perfect gears).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GearErrorParams {
    /// Eccentricity (runout) amplitude, m.
    pub eccentricity: [f64; 4],
    /// Its angular position at t = 0, rad.
    pub eccentricity_phase: [f64; 4],
    /// RMS of the tooth-by-tooth pitch errors, m (drawn with `seed`, zero mean).
    pub pitch_rms: [f64; 4],
    /// Seed of the pitch errors (a whole number).
    pub seed: f64,
    /// Local tooth fault: stiffness factor while tooth 0 of the gear is in contact, in [0, 1]
    /// (1: none, 0: missing contact).
    pub fault: [f64; 4],
}

impl Default for GearErrorParams {
    fn default() -> Self {
        GearErrorParams {
            eccentricity: [0.0; 4],
            eccentricity_phase: [0.0; 4],
            pitch_rms: [0.0; 4],
            seed: 0.0,
            fault: [1.0; 4],
        }
    }
}

/// A gearbox as written by a user: every value a plain number, not yet checked. Turn it into a
/// [`Gearbox`] with [`GearboxParams::validate`]; the numerical core only accepts the latter.
///
/// Every numeric field is a parameter key (its unit, requirement and seed value are declared
/// in [`super::keys`]). `Default` is all zeros, not a gearbox: start from a [`super::Preset`].
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct GearboxParams {
    /// Gear module, mm (all four gears).
    pub module_mm: f64,
    /// Tooth counts [pinion 1, gear 1, pinion 2, gear 2]; must be whole numbers.
    pub teeth: [f64; 4],
    /// Inertias [driver, pinion 1, gear 1, pinion 2, gear 2, load], kg m^2.
    pub inertia: [f64; 6],
    /// Shafts: 1 driver-pinion 1, 2 gear 1-pinion 2, 3 gear 2-load.
    pub shafts: [ShaftParams; 3],
    /// Meshes: 1 pinion 1-gear 1, 2 pinion 2-gear 2.
    pub meshes: [MeshParams; 2],
    /// Driver speed, rpm.
    pub speed_rpm: f64,
    /// Transmitted power, W.
    pub power_w: f64,
    /// Driver and load torque histories (default constant, as the seed).
    pub loading: Loading,
    /// Stiffness shape and source, mesh phasing, driver and load (default the seed's).
    pub models: Models,
    /// Gear errors (default none, as the seed).
    pub errors: GearErrorParams,
    /// Rated slip of an induction-motor driver, dimensionless (default 0.01).
    pub rated_slip: f64,
    /// Speed exponent n of a fan load, T ~ w^n (default 2).
    pub speed_exponent: f64,
    /// Pressure angle of all gears, degrees (default 20); used by the rectangular shape.
    pub pressure_angle_deg: f64,
    /// Addendum coefficient h (addendum = h m) of all gears (default 1); used by the
    /// rectangular shape.
    pub addendum_coefficient: f64,
    /// Profile shift coefficients x [pinion 1, gear 1, pinion 2, gear 2] (default 0).
    pub profile_shift: [f64; 4],
    /// Harmonics of the truncated contact-length series; 0 = exact (default).
    pub fourier_terms: f64,
}

impl GearboxParams {
    /// True when the shape or the stiffness source needs the tooth geometry (pressure angle,
    /// addendum, profile shifts); the seed's sinusoid with km as given does not.
    pub(crate) fn uses_tooth_geometry(&self) -> bool {
        TOOTH_GEOMETRY_USERS.iter().any(|c| self.models.has(*c))
    }

    /// The tooth geometry of stage `i` (0 or 1) as given.
    pub fn stage_geometry(&self, i: usize) -> StageGeometry {
        StageGeometry {
            module: self.module_mm * 1e-3,
            teeth: [self.teeth[2 * i] as u32, self.teeth[2 * i + 1] as u32],
            pressure_angle: self.pressure_angle_deg.to_radians(),
            addendum: self.addendum_coefficient,
            profile_shift: [self.profile_shift[2 * i], self.profile_shift[2 * i + 1]],
            helix_angle: self.meshes[i].helix_angle_deg.to_radians(),
            face_width: self.meshes[i].face_width,
        }
    }

    /// Tangential force at the reference circle of stage `i`'s pinion, N.
    pub(crate) fn tangential_force(&self, i: usize) -> f64 {
        let driver_torque = self.power_w / (self.speed_rpm * std::f64::consts::TAU / 60.0);
        let pinion_torque = match i {
            0 => driver_torque,
            _ => driver_torque * self.teeth[1] / self.teeth[0],
        };
        pinion_torque / (self.module_mm * 1e-3 * self.teeth[2 * i] / 2.0)
    }
}
