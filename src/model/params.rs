//! Raw gearbox parameters (what a user wrote) and the presets they start from.

use std::fmt;
use std::str::FromStr;

use serde::Serialize;

use super::gearbox::Gearbox;
use super::iso6336::{iso_stiffness, IsoStiffness, IsoStiffnessError, MeshStiffnessSource};
use super::keys::ParamKey;
use super::loads::{DriverModel, LoadModel, Loading, MeshPhase};
use super::mesh_shape::{MeshShape, MAX_FOURIER_TERMS};
use super::tooth_geometry::{StageContact, StageGeometry};
use crate::error::ParamError;

/// Smallest tooth count accepted. Below this a spur gear is not a gear any more; the model
/// itself would run, but its pitch-radius geometry would be meaningless.
pub const MIN_TEETH: f64 = 6.0;

/// Default mesh stiffness variation as a fraction of the mean (kv/km). The seed paper gives no
/// kv; 0.2 is this project's assumption, reported in every output.
pub const DEFAULT_KV_RATIO: f64 = 0.2;

/// Torsional stiffness and damping of one shaft.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ShaftParams {
    /// Torsional stiffness, N m/rad.
    pub stiffness: f64,
    /// Torsional viscous damping, N m s/rad.
    pub damping: f64,
}

/// Mesh stiffness of one stage: k(t) = km - kv cos(2 pi f_m t), kv = kv_ratio * km (seed eq. 3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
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
#[derive(Debug, Clone, PartialEq, Serialize)]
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
    /// Mesh stiffness phasing (default by time, as the seed).
    pub mesh_phase: MeshPhase,
    /// Gear errors (default none, as the seed).
    pub errors: GearErrorParams,
    /// What drives the input (default a constant torque, as the seed).
    pub driver_model: DriverModel,
    /// Rated slip of an induction-motor driver, dimensionless (default 0.01).
    pub rated_slip: f64,
    /// What the output drives (default a constant torque, as the seed).
    pub load_model: LoadModel,
    /// Speed exponent n of a fan load, T ~ w^n (default 2).
    pub speed_exponent: f64,
    /// Shape of the mesh stiffness over a cycle (default the seed's sinusoid).
    pub mesh_shape: MeshShape,
    /// Pressure angle of all gears, degrees (default 20); used by the rectangular shape.
    pub pressure_angle_deg: f64,
    /// Addendum coefficient h (addendum = h m) of all gears (default 1); used by the
    /// rectangular shape.
    pub addendum_coefficient: f64,
    /// Profile shift coefficients x [pinion 1, gear 1, pinion 2, gear 2] (default 0).
    pub profile_shift: [f64; 4],
    /// Harmonics of the truncated contact-length series; 0 = exact (default).
    pub fourier_terms: f64,
    /// Where km comes from (default as given, as the seed).
    pub mesh_stiffness: MeshStiffnessSource,
}

/// Named starting points for a gearbox.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// Table 1 of the seed paper (Diehl and Tang's test gearbox), kv/km = 0.2 assumed.
    Seed,
}

impl Preset {
    pub const ALL: [Preset; 1] = [Preset::Seed];

    pub fn name(self) -> &'static str {
        match self {
            Preset::Seed => "seed",
        }
    }

    /// The preset's parameters.
    pub fn params(self) -> GearboxParams {
        match self {
            // Seed paper, Table 1 and section 3.
            Preset::Seed => GearboxParams {
                module_mm: 1.59,
                teeth: [32.0, 80.0, 48.0, 64.0],
                inertia: [7.51e-3, 8.06e-5, 2.97e-3, 4.00e-4, 1.22e-3, 2.73e-5],
                shafts: [
                    ShaftParams {
                        stiffness: 8.20e3,
                        damping: 0.0926,
                    },
                    ShaftParams {
                        stiffness: 39.9e3,
                        damping: 1.41,
                    },
                    ShaftParams {
                        stiffness: 12.6e3,
                        damping: 0.517,
                    },
                ],
                meshes: [MeshParams {
                    stiffness: 4.62e6,
                    kv_ratio: DEFAULT_KV_RATIO,
                    damping_ratio: 0.0,
                    face_width: 0.0,
                    helix_angle_deg: 0.0,
                }; 2],
                speed_rpm: 820.0,
                power_w: 2.2e3,
                loading: Loading::default(),
                mesh_phase: MeshPhase::Time,
                errors: GearErrorParams::default(),
                driver_model: DriverModel::Torque,
                rated_slip: 0.01,
                load_model: LoadModel::Torque,
                speed_exponent: 2.0,
                mesh_shape: MeshShape::Sinusoid,
                pressure_angle_deg: 20.0,
                addendum_coefficient: 1.0,
                profile_shift: [0.0; 4],
                fourier_terms: 0.0,
                mesh_stiffness: MeshStiffnessSource::Given,
            },
        }
    }
}

impl FromStr for Preset {
    type Err = ParamError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Preset::ALL
            .into_iter()
            .find(|p| p.name() == s.trim())
            .ok_or_else(|| ParamError::UnknownPreset {
                name: s.to_string(),
                valid: Preset::ALL.map(|p| p.name()).join(", "),
            })
    }
}

impl fmt::Display for Preset {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// What a parameter value must satisfy to be physical.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Requirement {
    /// Strictly greater than zero.
    Positive,
    /// Zero or greater.
    NonNegative,
    /// A whole number of at least [`MIN_TEETH`].
    TeethCount,
    /// In [0, 1): kv >= km would make the mesh stiffness negative once per cycle.
    UnitInterval,
    /// Any finite number.
    Finite,
    /// In [0, 1].
    Fraction,
    /// A whole number, zero or greater.
    WholeNumber,
}

impl Requirement {
    pub fn holds(self, v: f64) -> bool {
        v.is_finite()
            && match self {
                Requirement::Positive => v > 0.0,
                Requirement::NonNegative => v >= 0.0,
                Requirement::TeethCount => v >= MIN_TEETH && v.fract() == 0.0,
                Requirement::UnitInterval => (0.0..1.0).contains(&v),
                Requirement::Finite => true,
                Requirement::Fraction => (0.0..=1.0).contains(&v),
                Requirement::WholeNumber => v >= 0.0 && v.fract() == 0.0,
            }
    }
}

impl fmt::Display for Requirement {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Requirement::Positive => f.write_str("must be greater than zero"),
            Requirement::NonNegative => f.write_str("must be zero or greater"),
            Requirement::TeethCount => {
                write!(f, "must be a whole number of teeth, at least {MIN_TEETH}")
            }
            Requirement::UnitInterval => {
                f.write_str("must be in [0, 1): kv >= km would make the mesh stiffness negative")
            }
            Requirement::Finite => f.write_str("must be a finite number"),
            Requirement::Fraction => f.write_str("must be in [0, 1]"),
            Requirement::WholeNumber => f.write_str("must be a whole number, zero or greater"),
        }
    }
}

impl GearboxParams {
    /// Applies `key = value` (no checking until [`validate`](Self::validate)).
    pub fn set(&mut self, key: ParamKey, value: f64) -> &mut Self {
        key.set(self, value);
        self
    }

    /// Every parameter column as (canonical key, value), aliases excluded.
    pub fn columns(&self) -> Vec<(String, f64)> {
        ParamKey::columns()
            .filter_map(|k| k.get(self).map(|v| (k.name(), v)))
            .collect()
    }

    /// Checks every value against its physical requirement and builds the typed model.
    pub fn validate(&self) -> Result<Gearbox, ParamError> {
        for key in ParamKey::columns() {
            let value = key.get(self).expect("non-alias keys have values");
            let requirement = key.requirement();
            if !requirement.holds(value) {
                return Err(ParamError::NonPhysical {
                    key: key.name(),
                    value,
                    requirement,
                });
            }
        }
        if self.driver_model == DriverModel::InductionMotor && self.rated_slip <= 0.0 {
            return Err(ParamError::NonPhysical {
                key: ParamKey::RatedSlip.name(),
                value: self.rated_slip,
                requirement: Requirement::Positive,
            });
        }
        if self.fourier_terms > f64::from(MAX_FOURIER_TERMS) {
            return Err(ParamError::Geometry {
                message: format!(
                    "mesh.fourier_terms = {} is more than {MAX_FOURIER_TERMS}; use 0 for the exact contact length",
                    self.fourier_terms
                ),
            });
        }
        let stages = [self.stage_data(0)?, self.stage_data(1)?];
        let mut resolved = self.clone();
        for (mesh, stage) in resolved.meshes.iter_mut().zip(&stages) {
            if let Some(iso) = stage.iso {
                mesh.stiffness = iso.km;
            }
        }
        Ok(Gearbox::from_valid_params(resolved, stages))
    }

    /// True when the shape or the stiffness source needs the tooth geometry (pressure angle,
    /// addendum, profile shifts); the seed's sinusoid with km as given does not.
    pub fn uses_tooth_geometry(&self) -> bool {
        self.mesh_shape != MeshShape::Sinusoid
            || self.mesh_stiffness == MeshStiffnessSource::Iso6336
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
    fn tangential_force(&self, i: usize) -> f64 {
        let driver_torque = self.power_w / (self.speed_rpm * std::f64::consts::TAU / 60.0);
        let pinion_torque = match i {
            0 => driver_torque,
            _ => driver_torque * self.teeth[1] / self.teeth[0],
        };
        pinion_torque / (self.module_mm * 1e-3 * self.teeth[2 * i] / 2.0)
    }

    /// Checks stage `i`'s geometry for the shape and stiffness source in use and derives
    /// what they need from it.
    fn stage_data(&self, i: usize) -> Result<StageData, ParamError> {
        let mesh = i + 1;
        let stage = self.stage_geometry(i);
        if !self.uses_tooth_geometry() {
            return Ok(StageData {
                contact: None,
                iso: None,
            });
        }
        let bad = |message: String| ParamError::Geometry { message };
        if !(self.pressure_angle_deg > 0.0 && self.pressure_angle_deg < 45.0) {
            return Err(bad(format!(
                "gear.pressure_angle_deg = {} must lie in (0, 45) degrees",
                self.pressure_angle_deg
            )));
        }
        if self.meshes[i].helix_angle_deg >= 45.0 {
            return Err(bad(format!(
                "mesh{mesh}.helix_angle_deg = {} must be below 45 degrees",
                self.meshes[i].helix_angle_deg
            )));
        }
        if self.mesh_shape == MeshShape::Rectangular && self.meshes[i].helix_angle_deg > 0.0 {
            return Err(bad(format!("mesh {mesh}: the rectangular stiffness is for spur gears; with mesh{mesh}.helix_angle_deg > 0 use mesh_shape = contact_length")));
        }
        let helical = self.meshes[i].helix_angle_deg > 0.0;
        if (helical || self.mesh_stiffness == MeshStiffnessSource::Iso6336)
            && self.meshes[i].face_width <= 0.0
        {
            let why = if helical {
                "a helical mesh's overlap ratio"
            } else {
                "the ISO 6336 stiffness"
            };
            return Err(bad(format!(
                "mesh {mesh}: {why} needs the face width; set mesh{mesh}.face_width (m)"
            )));
        }
        for (k, x) in stage.profile_shift.iter().enumerate() {
            // Below about -1 the tooth is undercut away, above 2 it is pointed: not a gear.
            if !(-1.0..=2.0).contains(x) {
                let gear = ["pinion", "gear"][k];
                return Err(bad(format!(
                    "mesh {mesh}: the {gear}'s profile shift {x} is outside [-1, 2]"
                )));
            }
        }
        let contact = stage.contact();
        let eps = contact.profile_ratio;
        let teeth_hint =
            "change the tooth counts, gear.addendum, gear.pressure_angle_deg or the profile shifts";
        if self.mesh_shape == MeshShape::Rectangular {
            if !(1.0..2.0).contains(&eps) {
                return Err(bad(format!("mesh {mesh}: contact ratio {eps:.3} is outside [1, 2): the rectangular stiffness needs one to two pairs in contact; {teeth_hint}, or use mesh_shape = contact_length")));
            }
            let kv = self.meshes[i].kv_ratio;
            if 2.0 * (eps - 1.0) * kv >= 1.0 {
                return Err(bad(format!("mesh {mesh}: with contact ratio {eps:.3} a rectangular stiffness of kv/km = {kv} goes negative in single contact; lower mesh{mesh}.kv_ratio below {:.3}", 0.5 / (eps - 1.0))));
            }
        }
        if eps.is_nan() || eps < 1.0 {
            return Err(bad(format!("mesh {mesh}: contact ratio {eps:.3} is below 1: a pair leaves contact before the next engages; {teeth_hint}")));
        }
        let iso = match self.mesh_stiffness {
            MeshStiffnessSource::Given => None,
            MeshStiffnessSource::Iso6336 => Some(
                iso_stiffness(&stage, self.tangential_force(i)).map_err(|e| match e {
                    IsoStiffnessError::NoFaceWidth => bad(format!(
                        "mesh {mesh}: the ISO 6336 stiffness needs mesh{mesh}.face_width (m)"
                    )),
                    IsoStiffnessError::ProfileShiftOutOfRange(sum) => bad(format!(
                        "mesh {mesh}: ISO 6336-1's c' regression holds for x1 + x2 in [-0.5, 2], not {sum}; change the profile shifts or give mesh{mesh}.stiffness with mesh_stiffness = given"
                    )),
                })?,
            ),
        };
        Ok(StageData {
            contact: Some(contact),
            iso,
        })
    }
}

/// What validation derived for one stage: its contact (when a shape or the stiffness
/// source needs the geometry) and its ISO 6336 stiffness (when that is the source).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct StageData {
    pub contact: Option<StageContact>,
    pub iso: Option<IsoStiffness>,
}
