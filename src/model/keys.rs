//! Canonical parameter keys: the one vocabulary shared by `simulate --set`, study files and
//! result columns.

use std::fmt;

use super::iso6336::MeshStiffnessSource;
use super::loads::{DriverModel, LoadModel};
use super::mesh_shape::MeshShape;
use super::params::{GearboxParams, Requirement};
use crate::error::ParamError;

/// Index of a shaft (1-based in key names: `shaft1` couples driver and pinion 1, `shaft2`
/// gear 1 and pinion 2, `shaft3` gear 2 and the load).
pub type ShaftIndex = usize;
/// Index of a mesh (1-based in key names: `mesh1` is stage 1, `mesh2` stage 2).
pub type MeshIndex = usize;

/// A degree of freedom of the six-DOF model (seed Fig. 3), in state-vector order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Dof {
    Driver = 0,
    Pinion1 = 1,
    Gear1 = 2,
    Pinion2 = 3,
    Gear2 = 4,
    Load = 5,
}

impl Dof {
    pub const ALL: [Dof; 6] = [
        Dof::Driver,
        Dof::Pinion1,
        Dof::Gear1,
        Dof::Pinion2,
        Dof::Gear2,
        Dof::Load,
    ];

    /// Name used in keys and outputs (`driver`, `pinion1`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Dof::Driver => "driver",
            Dof::Pinion1 => "pinion1",
            Dof::Gear1 => "gear1",
            Dof::Pinion2 => "pinion2",
            Dof::Gear2 => "gear2",
            Dof::Load => "load",
        }
    }

    pub fn index(self) -> usize {
        self as usize
    }
}

/// One gear whose tooth count is a parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ToothedGear {
    Pinion1,
    Gear1,
    Pinion2,
    Gear2,
}

impl ToothedGear {
    /// Name used in keys (`pinion1`, `gear1`, ...).
    pub fn name(self) -> &'static str {
        match self {
            ToothedGear::Pinion1 => "pinion1",
            ToothedGear::Gear1 => "gear1",
            ToothedGear::Pinion2 => "pinion2",
            ToothedGear::Gear2 => "gear2",
        }
    }
}

/// A canonical parameter key. `MeshStiffnessBoth` and `MeshKvRatioBoth` are aliases that set
/// both meshes at once; they have no value of their own.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ParamKey {
    ModuleMm,
    Teeth(ToothedGear),
    Inertia(Dof),
    ShaftStiffness(ShaftIndex),
    ShaftDamping(ShaftIndex),
    MeshStiffness(MeshIndex),
    MeshKvRatio(MeshIndex),
    MeshStiffnessBoth,
    MeshKvRatioBoth,
    SpeedRpm,
    PowerW,
    /// Eccentricity (runout) of a gear projected on the line of action, m.
    Eccentricity(ToothedGear),
    /// Angular position of that eccentricity at t = 0, rad.
    EccentricityPhase(ToothedGear),
    /// RMS of a gear's tooth-by-tooth pitch errors along the line of action, m.
    PitchErrorRms(ToothedGear),
    /// Seed of the drawn pitch errors.
    ErrorSeed,
    /// Local tooth fault of a gear: stiffness factor while its tooth 0 is in contact.
    ToothFault(ToothedGear),
    /// Viscous mesh damping ratio of a mesh.
    MeshDampingRatio(MeshIndex),
    /// Rated slip of an induction-motor driver.
    RatedSlip,
    /// Speed exponent of a fan load.
    SpeedExponent,
    /// Pressure angle of all gears, degrees.
    PressureAngleDeg,
    /// Addendum coefficient of all gears.
    AddendumCoefficient,
    /// Profile shift coefficient x of a gear.
    ProfileShift(ToothedGear),
    /// Face width of a mesh, m.
    FaceWidth(MeshIndex),
    /// Helix angle of a mesh, degrees.
    HelixAngleDeg(MeshIndex),
    /// Harmonics of the truncated contact-length series (0: exact).
    FourierTerms,
}

impl ParamKey {
    /// Every key, in documentation order.
    pub const ALL: [ParamKey; 57] = [
        ParamKey::ModuleMm,
        ParamKey::Teeth(ToothedGear::Pinion1),
        ParamKey::Teeth(ToothedGear::Gear1),
        ParamKey::Teeth(ToothedGear::Pinion2),
        ParamKey::Teeth(ToothedGear::Gear2),
        ParamKey::Inertia(Dof::Driver),
        ParamKey::Inertia(Dof::Pinion1),
        ParamKey::Inertia(Dof::Gear1),
        ParamKey::Inertia(Dof::Pinion2),
        ParamKey::Inertia(Dof::Gear2),
        ParamKey::Inertia(Dof::Load),
        ParamKey::ShaftStiffness(1),
        ParamKey::ShaftDamping(1),
        ParamKey::ShaftStiffness(2),
        ParamKey::ShaftDamping(2),
        ParamKey::ShaftStiffness(3),
        ParamKey::ShaftDamping(3),
        ParamKey::MeshStiffness(1),
        ParamKey::MeshKvRatio(1),
        ParamKey::MeshDampingRatio(1),
        ParamKey::MeshStiffness(2),
        ParamKey::MeshKvRatio(2),
        ParamKey::MeshDampingRatio(2),
        ParamKey::MeshStiffnessBoth,
        ParamKey::MeshKvRatioBoth,
        ParamKey::SpeedRpm,
        ParamKey::PowerW,
        ParamKey::Eccentricity(ToothedGear::Pinion1),
        ParamKey::EccentricityPhase(ToothedGear::Pinion1),
        ParamKey::PitchErrorRms(ToothedGear::Pinion1),
        ParamKey::Eccentricity(ToothedGear::Gear1),
        ParamKey::EccentricityPhase(ToothedGear::Gear1),
        ParamKey::PitchErrorRms(ToothedGear::Gear1),
        ParamKey::Eccentricity(ToothedGear::Pinion2),
        ParamKey::EccentricityPhase(ToothedGear::Pinion2),
        ParamKey::PitchErrorRms(ToothedGear::Pinion2),
        ParamKey::Eccentricity(ToothedGear::Gear2),
        ParamKey::EccentricityPhase(ToothedGear::Gear2),
        ParamKey::PitchErrorRms(ToothedGear::Gear2),
        ParamKey::ErrorSeed,
        ParamKey::ToothFault(ToothedGear::Pinion1),
        ParamKey::ToothFault(ToothedGear::Gear1),
        ParamKey::ToothFault(ToothedGear::Pinion2),
        ParamKey::ToothFault(ToothedGear::Gear2),
        ParamKey::RatedSlip,
        ParamKey::SpeedExponent,
        ParamKey::PressureAngleDeg,
        ParamKey::AddendumCoefficient,
        ParamKey::ProfileShift(ToothedGear::Pinion1),
        ParamKey::ProfileShift(ToothedGear::Gear1),
        ParamKey::ProfileShift(ToothedGear::Pinion2),
        ParamKey::ProfileShift(ToothedGear::Gear2),
        ParamKey::FaceWidth(1),
        ParamKey::HelixAngleDeg(1),
        ParamKey::FaceWidth(2),
        ParamKey::HelixAngleDeg(2),
        ParamKey::FourierTerms,
    ];

    /// The canonical spelling, e.g. `shaft2.stiffness`.
    pub fn name(self) -> String {
        match self {
            ParamKey::ModuleMm => "module_mm".into(),
            ParamKey::Teeth(g) => format!(
                "teeth.{}",
                match g {
                    ToothedGear::Pinion1 => "pinion1",
                    ToothedGear::Gear1 => "gear1",
                    ToothedGear::Pinion2 => "pinion2",
                    ToothedGear::Gear2 => "gear2",
                }
            ),
            ParamKey::Inertia(d) => format!("inertia.{}", d.name()),
            ParamKey::ShaftStiffness(i) => format!("shaft{i}.stiffness"),
            ParamKey::ShaftDamping(i) => format!("shaft{i}.damping"),
            ParamKey::MeshStiffness(i) => format!("mesh{i}.stiffness"),
            ParamKey::MeshKvRatio(i) => format!("mesh{i}.kv_ratio"),
            ParamKey::MeshStiffnessBoth => "mesh.stiffness".into(),
            ParamKey::MeshKvRatioBoth => "mesh.kv_ratio".into(),
            ParamKey::SpeedRpm => "speed_rpm".into(),
            ParamKey::PowerW => "power_w".into(),
            ParamKey::Eccentricity(g) => format!("error.{}.eccentricity", g.name()),
            ParamKey::EccentricityPhase(g) => format!("error.{}.eccentricity_phase", g.name()),
            ParamKey::PitchErrorRms(g) => format!("error.{}.pitch_rms", g.name()),
            ParamKey::ErrorSeed => "error.seed".into(),
            ParamKey::ToothFault(g) => format!("fault.{}.stiffness_factor", g.name()),
            ParamKey::MeshDampingRatio(i) => format!("mesh{i}.damping_ratio"),
            ParamKey::RatedSlip => "driver.rated_slip".into(),
            ParamKey::SpeedExponent => "load.speed_exponent".into(),
            ParamKey::PressureAngleDeg => "gear.pressure_angle_deg".into(),
            ParamKey::AddendumCoefficient => "gear.addendum".into(),
            ParamKey::ProfileShift(g) => format!("profile_shift.{}", g.name()),
            ParamKey::FaceWidth(i) => format!("mesh{i}.face_width"),
            ParamKey::HelixAngleDeg(i) => format!("mesh{i}.helix_angle_deg"),
            ParamKey::FourierTerms => "mesh.fourier_terms".into(),
        }
    }

    /// Physical unit of the value.
    pub fn unit(self) -> &'static str {
        match self {
            ParamKey::ModuleMm => "mm",
            ParamKey::Teeth(_) => "teeth",
            ParamKey::Inertia(_) => "kg m^2",
            ParamKey::ShaftStiffness(_) => "N m/rad",
            ParamKey::ShaftDamping(_) => "N m s/rad",
            ParamKey::MeshStiffness(_) | ParamKey::MeshStiffnessBoth => "N/m",
            ParamKey::MeshKvRatio(_) | ParamKey::MeshKvRatioBoth => "1 (kv/km)",
            ParamKey::SpeedRpm => "rpm",
            ParamKey::PowerW => "W",
            ParamKey::Eccentricity(_) | ParamKey::PitchErrorRms(_) => "m",
            ParamKey::EccentricityPhase(_) => "rad",
            ParamKey::PressureAngleDeg | ParamKey::HelixAngleDeg(_) => "deg",
            ParamKey::ProfileShift(_) => "1 (of m_n)",
            ParamKey::FaceWidth(_) => "m",
            ParamKey::FourierTerms => "terms",
            ParamKey::AddendumCoefficient => "1 (of m)",
            ParamKey::ErrorSeed
            | ParamKey::ToothFault(_)
            | ParamKey::RatedSlip
            | ParamKey::SpeedExponent
            | ParamKey::MeshDampingRatio(_) => "1",
        }
    }

    /// One-line meaning.
    pub fn description(self) -> &'static str {
        match self {
            ParamKey::ModuleMm => {
                "transverse gear module (pitch radius = module * teeth / 2), all gears"
            }
            ParamKey::Teeth(_) => "number of teeth (integer)",
            ParamKey::Inertia(_) => "polar mass moment of inertia",
            ParamKey::ShaftStiffness(_) => "torsional stiffness of the shaft",
            ParamKey::ShaftDamping(_) => "torsional viscous damping of the shaft",
            ParamKey::MeshStiffness(_) => {
                "mean mesh stiffness km at the pitch circle (seed eq. 1-2; ignored with mesh_stiffness = iso6336)"
            }
            ParamKey::MeshKvRatio(_) => {
                "mesh stiffness variation kv as a fraction of km (seed eq. 3)"
            }
            ParamKey::MeshStiffnessBoth => "sets mesh1.stiffness and mesh2.stiffness",
            ParamKey::MeshKvRatioBoth => "sets mesh1.kv_ratio and mesh2.kv_ratio",
            ParamKey::SpeedRpm => "driver (input shaft) speed",
            ParamKey::PowerW => "transmitted power; driver torque = power / speed",
            ParamKey::Eccentricity(_) => {
                "eccentricity (runout) on the line of action: a once-per-revolution transmission error"
            }
            ParamKey::EccentricityPhase(_) => "angular position of the eccentricity at t = 0",
            ParamKey::PitchErrorRms(_) => {
                "RMS of seeded random tooth-by-tooth pitch errors (zero mean), per gear"
            }
            ParamKey::ErrorSeed => "seed of the drawn pitch errors (a whole number)",
            ParamKey::ToothFault(_) => {
                "local fault: mesh stiffness factor while tooth 0 is in contact (1 none, 0 missing contact)"
            }
            ParamKey::MeshDampingRatio(_) => {
                "viscous mesh damping as a damping ratio of the mesh mode, c = 2 zeta sqrt(km m_e)"
            }
            ParamKey::RatedSlip => {
                "rated slip of an induction-motor driver (used with driver = induction_motor)"
            }
            ParamKey::SpeedExponent => "n in fan torque ~ speed^n (used with load = fan)",
            ParamKey::PressureAngleDeg => {
                "transverse pressure angle of all gears (contact ratio, ISO 6336 stiffness)"
            }
            ParamKey::AddendumCoefficient => {
                "addendum / module of all gears (contact ratio, ISO 6336 stiffness)"
            }
            ParamKey::ProfileShift(_) => {
                "profile shift coefficient x (contact ratio, ISO 6336 stiffness)"
            }
            ParamKey::FaceWidth(_) => {
                "face width (overlap ratio of helical gears, ISO 6336 stiffness)"
            }
            ParamKey::HelixAngleDeg(_) => {
                "helix angle at the reference circle (contact length, ISO 6336); module and pressure angle stay transverse"
            }
            ParamKey::FourierTerms => {
                "harmonics of the contact-length Fourier series (0: the exact contact length)"
            }
        }
    }

    /// True for the gear-error keys (left out of variant ids while zero, so error-free ids stay
    /// what they were).
    pub fn is_error(self) -> bool {
        matches!(
            self,
            ParamKey::Eccentricity(_)
                | ParamKey::EccentricityPhase(_)
                | ParamKey::PitchErrorRms(_)
                | ParamKey::ErrorSeed
                | ParamKey::ToothFault(_)
        )
    }

    /// Why this key has no effect on `p`'s model, or `None` when it is used: a parameter of a
    /// driver, load, shape or stiffness source that is not selected.
    pub fn unused_because(self, p: &GearboxParams) -> Option<&'static str> {
        let geometric = p.uses_tooth_geometry();
        let helical_or_iso = p.mesh_shape == MeshShape::ContactLength
            || p.mesh_stiffness == MeshStiffnessSource::Iso6336;
        match self {
            ParamKey::RatedSlip if p.driver_model != DriverModel::InductionMotor => {
                Some("it is only used with driver = induction_motor")
            }
            ParamKey::SpeedExponent if p.load_model != LoadModel::Fan => {
                Some("it is only used with load = fan")
            }
            ParamKey::MeshKvRatio(_) | ParamKey::MeshKvRatioBoth if !p.mesh_shape.uses_kv() => {
                Some("with mesh_shape = contact_length the variation follows from the contact ratios")
            }
            ParamKey::MeshStiffness(_) | ParamKey::MeshStiffnessBoth
                if p.mesh_stiffness == MeshStiffnessSource::Iso6336 =>
            {
                Some("with mesh_stiffness = iso6336 km is computed from the geometry")
            }
            ParamKey::PressureAngleDeg | ParamKey::AddendumCoefficient | ParamKey::ProfileShift(_)
                if !geometric =>
            {
                Some("tooth geometry is only used by mesh_shape = rectangular or contact_length, or mesh_stiffness = iso6336")
            }
            ParamKey::FaceWidth(_) | ParamKey::HelixAngleDeg(_) if !helical_or_iso => {
                Some("it is only used by mesh_shape = contact_length or mesh_stiffness = iso6336")
            }
            ParamKey::FourierTerms if p.mesh_shape != MeshShape::ContactLength => {
                Some("it is only used by mesh_shape = contact_length")
            }
            _ => None,
        }
    }

    /// True for the keys that set both meshes and have no column of their own.
    pub fn is_alias(self) -> bool {
        matches!(
            self,
            ParamKey::MeshStiffnessBoth | ParamKey::MeshKvRatioBoth
        )
    }

    /// The physical requirement a value of this key must meet.
    pub fn requirement(self) -> Requirement {
        match self {
            ParamKey::Teeth(_) => Requirement::TeethCount,
            ParamKey::ShaftDamping(_)
            | ParamKey::Eccentricity(_)
            | ParamKey::PitchErrorRms(_)
            | ParamKey::FaceWidth(_)
            | ParamKey::HelixAngleDeg(_) => Requirement::NonNegative,
            ParamKey::ErrorSeed | ParamKey::FourierTerms => Requirement::WholeNumber,
            ParamKey::ProfileShift(_) => Requirement::Finite,
            ParamKey::EccentricityPhase(_) => Requirement::Finite,
            ParamKey::ToothFault(_) => Requirement::Fraction,
            ParamKey::RatedSlip => Requirement::UnitInterval,
            ParamKey::MeshDampingRatio(_) => Requirement::NonNegative,
            ParamKey::PressureAngleDeg | ParamKey::AddendumCoefficient => Requirement::Positive,
            ParamKey::SpeedExponent => Requirement::NonNegative,
            ParamKey::MeshKvRatio(_) | ParamKey::MeshKvRatioBoth => Requirement::UnitInterval,
            _ => Requirement::Positive,
        }
    }

    /// Every key that has a value of its own (the aliases excluded): the parameter columns.
    pub fn columns() -> impl Iterator<Item = ParamKey> {
        Self::ALL.into_iter().filter(|k| !k.is_alias())
    }

    /// Parses a canonical key; an unknown key gets the nearest valid spelling and the list.
    pub fn parse(text: &str) -> Result<ParamKey, ParamError> {
        let wanted = text.trim();
        if let Some(k) = Self::ALL.into_iter().find(|k| k.name() == wanted) {
            return Ok(k);
        }
        let names: Vec<String> = Self::ALL.iter().map(|k| k.name()).collect();
        let suggestion = nearest(wanted, &names).map(str::to_string);
        Err(ParamError::UnknownKey {
            key: wanted.to_string(),
            suggestion,
            valid: names.join(", "),
        })
    }

    /// The key that holds this key's value: itself, or mesh 1's for an alias (a variant set
    /// through an alias has both meshes equal).
    pub fn value_key(self) -> ParamKey {
        match self {
            ParamKey::MeshStiffnessBoth => ParamKey::MeshStiffness(1),
            ParamKey::MeshKvRatioBoth => ParamKey::MeshKvRatio(1),
            k => k,
        }
    }

    /// The value of this key in `params` (`None` for the aliases).
    pub fn get(self, p: &GearboxParams) -> Option<f64> {
        Some(match self {
            ParamKey::ModuleMm => p.module_mm,
            ParamKey::Teeth(g) => p.teeth[g as usize],
            ParamKey::Inertia(d) => p.inertia[d.index()],
            ParamKey::ShaftStiffness(i) => p.shafts[i - 1].stiffness,
            ParamKey::ShaftDamping(i) => p.shafts[i - 1].damping,
            ParamKey::MeshStiffness(i) => p.meshes[i - 1].stiffness,
            ParamKey::MeshKvRatio(i) => p.meshes[i - 1].kv_ratio,
            ParamKey::MeshStiffnessBoth | ParamKey::MeshKvRatioBoth => return None,
            ParamKey::SpeedRpm => p.speed_rpm,
            ParamKey::PowerW => p.power_w,
            ParamKey::Eccentricity(g) => p.errors.eccentricity[g as usize],
            ParamKey::EccentricityPhase(g) => p.errors.eccentricity_phase[g as usize],
            ParamKey::PitchErrorRms(g) => p.errors.pitch_rms[g as usize],
            ParamKey::ErrorSeed => p.errors.seed,
            ParamKey::ToothFault(g) => p.errors.fault[g as usize],
            ParamKey::MeshDampingRatio(i) => p.meshes[i - 1].damping_ratio,
            ParamKey::RatedSlip => p.rated_slip,
            ParamKey::SpeedExponent => p.speed_exponent,
            ParamKey::PressureAngleDeg => p.pressure_angle_deg,
            ParamKey::AddendumCoefficient => p.addendum_coefficient,
            ParamKey::ProfileShift(g) => p.profile_shift[g as usize],
            ParamKey::FaceWidth(i) => p.meshes[i - 1].face_width,
            ParamKey::HelixAngleDeg(i) => p.meshes[i - 1].helix_angle_deg,
            ParamKey::FourierTerms => p.fourier_terms,
        })
    }

    /// Stores `value` under this key. Values are checked later, by [`GearboxParams::validate`].
    pub fn set(self, p: &mut GearboxParams, value: f64) {
        match self {
            ParamKey::ModuleMm => p.module_mm = value,
            ParamKey::Teeth(g) => p.teeth[g as usize] = value,
            ParamKey::Inertia(d) => p.inertia[d.index()] = value,
            ParamKey::ShaftStiffness(i) => p.shafts[i - 1].stiffness = value,
            ParamKey::ShaftDamping(i) => p.shafts[i - 1].damping = value,
            ParamKey::MeshStiffness(i) => p.meshes[i - 1].stiffness = value,
            ParamKey::MeshKvRatio(i) => p.meshes[i - 1].kv_ratio = value,
            ParamKey::MeshStiffnessBoth => p.meshes.iter_mut().for_each(|m| m.stiffness = value),
            ParamKey::MeshKvRatioBoth => p.meshes.iter_mut().for_each(|m| m.kv_ratio = value),
            ParamKey::SpeedRpm => p.speed_rpm = value,
            ParamKey::PowerW => p.power_w = value,
            ParamKey::Eccentricity(g) => p.errors.eccentricity[g as usize] = value,
            ParamKey::EccentricityPhase(g) => p.errors.eccentricity_phase[g as usize] = value,
            ParamKey::PitchErrorRms(g) => p.errors.pitch_rms[g as usize] = value,
            ParamKey::ErrorSeed => p.errors.seed = value,
            ParamKey::ToothFault(g) => p.errors.fault[g as usize] = value,
            ParamKey::MeshDampingRatio(i) => p.meshes[i - 1].damping_ratio = value,
            ParamKey::RatedSlip => p.rated_slip = value,
            ParamKey::SpeedExponent => p.speed_exponent = value,
            ParamKey::PressureAngleDeg => p.pressure_angle_deg = value,
            ParamKey::AddendumCoefficient => p.addendum_coefficient = value,
            ParamKey::ProfileShift(g) => p.profile_shift[g as usize] = value,
            ParamKey::FaceWidth(i) => p.meshes[i - 1].face_width = value,
            ParamKey::HelixAngleDeg(i) => p.meshes[i - 1].helix_angle_deg = value,
            ParamKey::FourierTerms => p.fourier_terms = value,
        }
    }
}

impl fmt::Display for ParamKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name())
    }
}

/// Parses `KEY=VALUE` (the `--set` syntax) into a key and a finite number.
pub fn parse_assignment(text: &str) -> Result<(ParamKey, f64), ParamError> {
    let Some((key, value)) = text.split_once('=') else {
        return Err(ParamError::BadAssignment {
            text: text.to_string(),
        });
    };
    let key = ParamKey::parse(key)?;
    let value = parse_number(key, value)?;
    Ok((key, value))
}

/// Parses a number for `key`, rejecting text, NaN and infinities.
pub fn parse_number(key: ParamKey, text: &str) -> Result<f64, ParamError> {
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(ParamError::NotANumber {
            key: key.name(),
            text: text.trim().to_string(),
        }),
    }
}

/// The candidate closest to `word` by edit distance, if it is close enough to be a typo.
pub fn nearest<'a>(word: &str, candidates: &'a [String]) -> Option<&'a str> {
    let best = candidates
        .iter()
        .map(|c| (edit_distance(word, c), c))
        .min_by_key(|(d, _)| *d)?;
    // A suggestion further away than a third of the word is noise, not help.
    let limit = (word.chars().count() / 3).max(2);
    (best.0 <= limit).then_some(best.1.as_str())
}

/// Levenshtein distance between two strings (characters, not bytes).
pub fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let above = row[j + 1];
            row[j + 1] = (above + 1)
                .min(row[j] + 1)
                .min(diagonal + usize::from(ca != cb));
            diagonal = above;
        }
    }
    row[b.len()]
}

impl serde::Serialize for ParamKey {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.name())
    }
}
