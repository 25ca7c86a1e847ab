//! Parameter keys: the one vocabulary of `simulate --set`, study files and dataset columns.
//!
//! Every key is declared once, in the [`param_keys!`] table at the end of this file: its
//! spelling, unit, physical requirement, seed value, doc line, the model choices that use it,
//! the value that leaves it out of variant ids, and the field of [`GearboxParams`] it is.
//! Everything else derives from that entry: [`ParamKey`] itself, parsing with suggestions,
//! `gearsweep keys`, study validation, the dataset's parameter columns and their order,
//! variant ids, the "this model does not use that key" refusals and the seed preset.

use std::fmt;

use super::choices::{ModelChoice, Models, Policy};
use super::dof::{Dof, ToothedGear};
use super::iso6336::MeshStiffnessSource;
use super::loads::{DriverModel, LoadModel};
use super::mesh_shape::{MeshShape, MAX_FOURIER_TERMS};
use super::param_error::ParamError;
use super::params::{GearboxParams, TOOTH_GEOMETRY_USERS};
use super::requirement::Requirement;
use crate::util::spelling::nearest;

/// Index of a shaft (1-based in key names: `shaft1` couples driver and pinion 1, `shaft2`
/// gear 1 and pinion 2, `shaft3` gear 2 and the load).
pub type ShaftIndex = usize;
/// Index of a mesh (1-based in key names: `mesh1` is stage 1, `mesh2` stage 2).
pub type MeshIndex = usize;

/// Default mesh stiffness variation as a fraction of the mean (kv/km). The seed paper gives no
/// kv; 0.2 is this project's assumption, reported in every output.
pub const DEFAULT_KV_RATIO: f64 = 0.2;

/// The instances of a family of keys (the four gears, the six DOFs, ...) and their names.
pub trait InstanceSet {
    /// What a key of the family carries: `()` for a single key.
    type Value: Copy;
    const COUNT: usize;
    fn value(i: usize) -> Self::Value;
    fn index(v: Self::Value) -> usize;
    /// The instance's part of the key's name (`pinion1`, `2`, or nothing).
    fn label(i: usize) -> String;
}

/// A key with no instances (`speed_rpm`).
pub struct One;
/// One key per toothed gear (`teeth.pinion1`).
pub struct Gears;
/// One key per degree of freedom (`inertia.driver`).
pub struct Dofs;
/// One key per shaft, 1-based (`shaft2.stiffness`).
pub struct Shafts;
/// One key per mesh, 1-based (`mesh1.kv_ratio`).
pub struct Meshes;

impl InstanceSet for One {
    type Value = ();
    const COUNT: usize = 1;
    fn value(_: usize) {}
    fn index(_: ()) -> usize {
        0
    }
    fn label(_: usize) -> String {
        String::new()
    }
}

impl InstanceSet for Gears {
    type Value = ToothedGear;
    const COUNT: usize = 4;
    fn value(i: usize) -> ToothedGear {
        ToothedGear::ALL[i]
    }
    fn index(g: ToothedGear) -> usize {
        g as usize
    }
    fn label(i: usize) -> String {
        ToothedGear::ALL[i].name().to_string()
    }
}

impl InstanceSet for Dofs {
    type Value = Dof;
    const COUNT: usize = 6;
    fn value(i: usize) -> Dof {
        Dof::ALL[i]
    }
    fn index(d: Dof) -> usize {
        d.index()
    }
    fn label(i: usize) -> String {
        Dof::ALL[i].name().to_string()
    }
}

macro_rules! numbered_instances {
    ($set:ident, $count:literal) => {
        impl InstanceSet for $set {
            type Value = usize;
            const COUNT: usize = $count;
            fn value(i: usize) -> usize {
                i + 1
            }
            fn index(n: usize) -> usize {
                n - 1
            }
            fn label(i: usize) -> String {
                (i + 1).to_string()
            }
        }
    };
}
numbered_instances!(Shafts, 3);
numbered_instances!(Meshes, 2);

/// Reads and writes one instance of a key's field.
#[derive(Clone, Copy)]
pub struct Access {
    get: fn(&GearboxParams, usize) -> f64,
    set: fn(&mut GearboxParams, usize, f64),
}

/// Everything declared about a family of keys.
#[derive(Clone, Copy)]
pub struct KeyDecl {
    /// Spelling; `{}` stands for the instance (`shaft{}.stiffness`).
    pub name: &'static str,
    /// Physical unit of the value.
    pub unit: &'static str,
    /// What a value must satisfy to be physical.
    pub requirement: Requirement,
    /// One-line meaning.
    pub doc: &'static str,
    /// The seed preset's value: one for every instance, or one per instance.
    pub seed: &'static [f64],
    /// The model choices that use the key; empty: every model does.
    pub used_with: &'static [ModelChoice],
    /// What else to say when the key is not used.
    pub unused_note: &'static str,
    /// The value at which the key is left out of variant ids (so the ids of gearboxes that
    /// do not use a newer feature stay what they were before it existed).
    pub id_neutral: Option<f64>,
    /// The physical range [min, max] a value must lie in, in the key's unit: what a gearbox
    /// can be, so a typo of a few orders of magnitude is refused before anything runs.
    pub range: (f64, f64),
    /// For an alias key: the family whose every instance it sets (it has no value or column
    /// of its own).
    alias_of: Option<Family>,
    access: Option<Access>,
}

impl KeyDecl {
    const BLANK: KeyDecl = KeyDecl {
        name: "",
        unit: "",
        requirement: Requirement::Positive,
        doc: "",
        seed: &[],
        used_with: &[],
        unused_note: "",
        id_neutral: None,
        range: (f64::NEG_INFINITY, f64::INFINITY),
        alias_of: None,
        access: None,
    };
}

/// Declares every key family: the [`ParamKey`] enum, the declaration table, and the
/// mapping between them. Groups list families whose instances interleave in column order
/// (`shaft1.stiffness`, `shaft1.damping`, `shaft2.stiffness`, ...).
macro_rules! param_keys {
    (
        $(
            $set:ident {
                $(
                    $(#[doc = $doc:literal])*
                    $variant:ident $(($inst:ty))? {
                        $($field:ident: $value:expr),* $(,)?
                    } $(=> |$p:ident, $i:tt| $place:expr)?;
                )+
            }
        )+
    ) => {
        /// A canonical parameter key. The aliases (`MeshStiffnessBoth`, `MeshKvRatioBoth`, ...) set
        /// both meshes at once and have no value of their own.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum ParamKey {
            $($( $(#[doc = $doc])* $variant $(($inst))?, )+)+
        }

        /// A family of keys: a [`ParamKey`] variant without its instance.
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        enum Family {
            $($($variant,)+)+
        }

        const DECLS: &[KeyDecl] = &[
            $($(
                KeyDecl {
                    doc: concat!($($doc),*),
                    $($field: $value,)*
                    access: param_keys!(@access $(|$p, $i| $place)?),
                    ..KeyDecl::BLANK
                },
            )+)+
        ];

        impl ParamKey {
            /// The key's family and instance index.
            fn locate(self) -> (Family, usize, usize) {
                match self {
                    $($(
                        param_keys!(@pattern $variant $(($inst))?, x) =>
                            (Family::$variant, param_keys!(@index $set $(($inst))?, x), <$set as InstanceSet>::COUNT),
                    )+)+
                }
            }

            /// The key of `family` at instance `i`, and the instance's label.
            fn instance(family: Family, i: usize) -> (ParamKey, String) {
                match family {
                    $($(
                        Family::$variant => (
                            param_keys!(@make $set, $variant $(($inst))?, i),
                            <$set as InstanceSet>::label(i),
                        ),
                    )+)+
                }
            }

            /// Every key, in documentation and column order.
            fn build_all() -> Vec<ParamKey> {
                let mut keys = Vec::new();
                $(
                    for i in 0..<$set as InstanceSet>::COUNT {
                        $( keys.push(param_keys!(@make $set, $variant $(($inst))?, i)); )+
                    }
                )+
                keys
            }
        }
    };
    (@access) => { None };
    (@access |$p:ident, $i:tt| $place:expr) => {
        Some(Access {
            get: |$p: &GearboxParams, $i: usize| $place,
            set: |$p: &mut GearboxParams, $i: usize, value: f64| $place = value,
        })
    };
    (@pattern $variant:ident, $x:ident) => { ParamKey::$variant };
    (@pattern $variant:ident ($inst:ty), $x:ident) => { ParamKey::$variant($x) };
    (@index $set:ident, $x:ident) => { 0 };
    (@index $set:ident ($inst:ty), $x:ident) => { <$set as InstanceSet>::index($x) };
    (@make $set:ident, $variant:ident, $i:ident) => {{ let _ = $i; ParamKey::$variant }};
    (@make $set:ident, $variant:ident ($inst:ty), $i:ident) => {
        ParamKey::$variant(<$set as InstanceSet>::value($i))
    };
}

impl ParamKey {
    /// Every key, in documentation order (the parameter columns are these, aliases left out).
    pub fn all() -> &'static [ParamKey] {
        static ALL: std::sync::OnceLock<Vec<ParamKey>> = std::sync::OnceLock::new();
        ALL.get_or_init(ParamKey::build_all)
    }

    /// Every key that has a value of its own (the aliases excluded): the parameter columns.
    pub fn columns() -> impl Iterator<Item = ParamKey> {
        Self::all().iter().copied().filter(|k| !k.is_alias())
    }

    /// The declaration this key's facts come from (an alias's own: name and doc).
    fn decl(self) -> &'static KeyDecl {
        &DECLS[self.locate().0 as usize]
    }

    /// The declaration that holds the key's unit, requirement and use: its own, or for an
    /// alias the family it sets.
    fn value_decl(self) -> &'static KeyDecl {
        let own = self.decl();
        own.alias_of.map_or(own, |f| &DECLS[f as usize])
    }

    /// The canonical spelling, e.g. `shaft2.stiffness`.
    pub fn name(self) -> String {
        let (family, i, _) = self.locate();
        let label = ParamKey::instance(family, i).1;
        self.decl().name.replace("{}", &label)
    }

    /// Physical unit of the value.
    pub fn unit(self) -> &'static str {
        self.value_decl().unit
    }

    /// One-line meaning.
    pub fn description(self) -> &'static str {
        self.decl().doc.trim()
    }

    /// The physical requirement a value of this key must meet.
    pub(crate) fn requirement(self) -> Requirement {
        self.value_decl().requirement
    }

    /// True for the keys that set both meshes and have no column of their own.
    pub(crate) fn is_alias(self) -> bool {
        self.decl().alias_of.is_some()
    }

    /// The keys an alias sets (just itself for any other key).
    pub fn targets(self) -> Vec<ParamKey> {
        match self.decl().alias_of {
            None => vec![self],
            Some(family) => {
                let count = ParamKey::instance(family, 0).0.locate().2;
                (0..count)
                    .map(|i| ParamKey::instance(family, i).0)
                    .collect()
            }
        }
    }

    /// True when setting one key changes the other (an alias and a key it sets, or a key
    /// and itself).
    pub fn overlaps(self, other: ParamKey) -> bool {
        let (a, b) = (self.targets(), other.targets());
        a.iter().any(|k| b.contains(k))
    }

    /// The key that holds this key's value: itself, or mesh 1's for an alias (a variant set
    /// through an alias has both meshes equal).
    pub(crate) fn value_key(self) -> ParamKey {
        self.targets()[0]
    }

    /// The seed preset's value (`None` for the aliases).
    pub(crate) fn seed_value(self) -> Option<f64> {
        let (_, i, _) = self.locate();
        let seed = self.decl().seed;
        (!self.is_alias()).then(|| if seed.len() == 1 { seed[0] } else { seed[i] })
    }

    /// The physical range [min, max] of the key's values.
    pub fn range(self) -> (f64, f64) {
        self.value_decl().range
    }

    /// Checks a value against the key's requirement and physical range.
    pub fn check(self, value: f64) -> Result<(), ParamError> {
        let requirement = self.requirement();
        if !requirement.holds(value) {
            return Err(ParamError::NonPhysical {
                key: self.name(),
                value,
                requirement,
            });
        }
        let (min, max) = self.range();
        if !(min..=max).contains(&value) {
            return Err(ParamError::OutOfRange {
                key: self.name(),
                value,
                min,
                max,
                unit: self.unit(),
            });
        }
        Ok(())
    }

    /// The value at which the key is left out of variant ids.
    pub(crate) fn id_neutral(self) -> Option<f64> {
        self.value_decl().id_neutral
    }

    /// Why this key has no effect with `models`, or `None` when it is used.
    pub(crate) fn unused_because(self, models: &Models) -> Option<String> {
        let decl = self.value_decl();
        if decl.used_with.is_empty() || decl.used_with.iter().any(|c| models.has(*c)) {
            return None;
        }
        let mut groups: Vec<(Policy, Vec<&str>)> = Vec::new();
        for c in decl.used_with {
            match groups.iter_mut().find(|(p, _)| *p == c.policy()) {
                Some((_, names)) => names.push(c.value()),
                None => groups.push((c.policy(), vec![c.value()])),
            }
        }
        let uses: Vec<String> = groups
            .iter()
            .map(|(p, names)| format!("{} = {}", p.name(), names.join(" or ")))
            .collect();
        Some(format!(
            "it is only used with {}{}",
            uses.join(", or "),
            decl.unused_note
        ))
    }

    /// The value of this key in `params` (`None` for the aliases).
    pub fn get(self, p: &GearboxParams) -> Option<f64> {
        let access = self.decl().access?;
        Some((access.get)(p, self.locate().1))
    }

    /// The value this key would be set to in `params`: its own, or for an alias the value its
    /// targets share (`None` when they differ).
    pub fn value_in(self, p: &GearboxParams) -> Option<f64> {
        self.get(p).or_else(|| {
            let values: Vec<Option<f64>> = self.targets().iter().map(|k| k.get(p)).collect();
            let first = *values.first()?;
            values
                .iter()
                .all(|v| *v == first)
                .then_some(first)
                .flatten()
        })
    }

    /// Stores `value` under this key (every mesh for an alias). Values are checked later,
    /// when the gearbox is validated.
    pub fn set(self, p: &mut GearboxParams, value: f64) {
        match self.decl().access {
            Some(access) => (access.set)(p, self.locate().1, value),
            None => self.targets().into_iter().for_each(|k| k.set(p, value)),
        }
    }

    /// Parses a canonical key; an unknown key gets the nearest valid spelling and the list.
    pub fn parse(text: &str) -> Result<ParamKey, ParamError> {
        let wanted = text.trim();
        if let Some(k) = Self::all().iter().find(|k| k.name() == wanted) {
            return Ok(*k);
        }
        let names: Vec<String> = Self::all().iter().map(|k| k.name()).collect();
        Err(ParamError::UnknownKey {
            key: wanted.to_string(),
            suggestion: nearest(wanted, &names).map(str::to_string),
            valid: names.join(", "),
        })
    }
}

impl fmt::Display for ParamKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name())
    }
}

impl serde::Serialize for ParamKey {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.name())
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
pub(crate) fn parse_number(key: ParamKey, text: &str) -> Result<f64, ParamError> {
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(ParamError::NotANumber {
            key: key.name(),
            text: text.trim().to_string(),
        }),
    }
}

use ModelChoice as C;
use Requirement as R;

/// Models whose kv is a parameter (the contact length takes it from the geometry).
const KV_USERS: &[ModelChoice] = &[
    C::MeshShape(MeshShape::Sinusoid),
    C::MeshShape(MeshShape::Rectangular),
];
/// Models that take km as given.
const GIVEN_KM_USERS: &[ModelChoice] = &[C::MeshStiffness(MeshStiffnessSource::Given)];
/// Models that need face width and helix angle.
const HELICAL_USERS: &[ModelChoice] = &[
    C::MeshShape(MeshShape::ContactLength),
    C::MeshStiffness(MeshStiffnessSource::Iso6336),
];

param_keys! {
    One {
        /// transverse gear module (pitch radius = module * teeth / 2), all gears
        ModuleMm { name: "module_mm", unit: "mm", seed: &[1.59], range: (0.05, 100.0) } => |p, _| p.module_mm;
    }
    Gears {
        /// number of teeth (integer)
        Teeth(ToothedGear) {
            name: "teeth.{}", unit: "teeth", requirement: R::TeethCount,
            seed: &[32.0, 80.0, 48.0, 64.0], range: (6.0, 5000.0),
        } => |p, i| p.teeth[i];
    }
    Dofs {
        /// polar mass moment of inertia
        Inertia(Dof) {
            name: "inertia.{}", unit: "kg m^2",
            seed: &[7.51e-3, 8.06e-5, 2.97e-3, 4.00e-4, 1.22e-3, 2.73e-5], range: (1e-9, 1e6),
        } => |p, i| p.inertia[i];
    }
    Shafts {
        /// torsional stiffness of the shaft
        ShaftStiffness(ShaftIndex) {
            name: "shaft{}.stiffness", unit: "N m/rad", seed: &[8.20e3, 39.9e3, 12.6e3],
            range: (1e-3, 1e12),
        } => |p, i| p.shafts[i].stiffness;
        /// torsional viscous damping of the shaft
        ShaftDamping(ShaftIndex) {
            name: "shaft{}.damping", unit: "N m s/rad", requirement: R::NonNegative,
            seed: &[0.0926, 1.41, 0.517], range: (0.0, 1e9),
        } => |p, i| p.shafts[i].damping;
    }
    Meshes {
        /// mean mesh stiffness km at the pitch circle (seed eq. 1-2; ignored with mesh_stiffness = iso6336)
        MeshStiffness(MeshIndex) {
            name: "mesh{}.stiffness", unit: "N/m", seed: &[4.62e6], used_with: GIVEN_KM_USERS,
            range: (1e2, 1e13),
            unused_note: "; with mesh_stiffness = iso6336 km is computed from the geometry",
        } => |p, i| p.meshes[i].stiffness;
        /// mesh stiffness variation kv as a fraction of km (seed eq. 3)
        MeshKvRatio(MeshIndex) {
            name: "mesh{}.kv_ratio", unit: "1 (kv/km)", requirement: R::UnitInterval,
            seed: &[DEFAULT_KV_RATIO], used_with: KV_USERS,
            unused_note: "; with mesh_shape = contact_length the variation follows from the contact ratios",
        } => |p, i| p.meshes[i].kv_ratio;
        /// viscous mesh damping as a damping ratio of the mesh mode, c = 2 zeta sqrt(km m_e)
        MeshDampingRatio(MeshIndex) {
            name: "mesh{}.damping_ratio", unit: "1", requirement: R::NonNegative, seed: &[0.0],
            range: (0.0, 1.0),
            id_neutral: Some(0.0),
        } => |p, i| p.meshes[i].damping_ratio;
    }
    One {
        /// sets mesh1.stiffness and mesh2.stiffness
        MeshStiffnessBoth { name: "mesh.stiffness", alias_of: Some(Family::MeshStiffness) };
        /// sets mesh1.kv_ratio and mesh2.kv_ratio
        MeshKvRatioBoth { name: "mesh.kv_ratio", alias_of: Some(Family::MeshKvRatio) };
        /// sets mesh1.backlash and mesh2.backlash
        MeshBacklashBoth { name: "mesh.backlash", alias_of: Some(Family::MeshBacklash) };
        /// driver (input shaft) speed
        SpeedRpm { name: "speed_rpm", unit: "rpm", seed: &[820.0], range: (1e-2, 1e5) } => |p, _| p.speed_rpm;
        /// transmitted power; driver torque = power / speed
        PowerW { name: "power_w", unit: "W", seed: &[2.2e3], range: (1e-3, 1e9) } => |p, _| p.power_w;
    }
    Gears {
        /// eccentricity (runout) on the line of action: a once-per-revolution transmission error
        Eccentricity(ToothedGear) {
            name: "error.{}.eccentricity", unit: "m", requirement: R::NonNegative, seed: &[0.0],
            range: (0.0, 1e-2),
            id_neutral: Some(0.0),
        } => |p, i| p.errors.eccentricity[i];
        /// angular position of the eccentricity at t = 0
        EccentricityPhase(ToothedGear) {
            name: "error.{}.eccentricity_phase", unit: "rad", requirement: R::Finite,
            range: (-1e3, 1e3),
            seed: &[0.0], id_neutral: Some(0.0),
        } => |p, i| p.errors.eccentricity_phase[i];
        /// RMS of seeded random tooth-by-tooth pitch errors (zero mean), per gear
        PitchErrorRms(ToothedGear) {
            name: "error.{}.pitch_rms", unit: "m", requirement: R::NonNegative, seed: &[0.0],
            range: (0.0, 1e-3),
            id_neutral: Some(0.0),
        } => |p, i| p.errors.pitch_rms[i];
    }
    One {
        /// seed of the drawn pitch errors (a whole number)
        ErrorSeed {
            name: "error.seed", unit: "1", requirement: R::WholeNumber, seed: &[0.0],
            range: (0.0, 9.007_199_254_740_992e15),
            id_neutral: Some(0.0),
        } => |p, _| p.errors.seed;
    }
    Gears {
        /// local fault: mesh stiffness factor while tooth 0 is in contact (1 none, 0 missing contact)
        ToothFault(ToothedGear) {
            name: "fault.{}.stiffness_factor", unit: "1", requirement: R::Fraction, seed: &[1.0],
            id_neutral: Some(1.0),
        } => |p, i| p.errors.fault[i];
    }
    One {
        /// rated slip of an induction-motor driver (used with driver = induction_motor)
        RatedSlip {
            name: "driver.rated_slip", unit: "1", requirement: R::UnitInterval, seed: &[0.01],
            used_with: &[C::Driver(DriverModel::InductionMotor)],
        } => |p, _| p.rated_slip;
        /// n in fan torque ~ speed^n (used with load = fan)
        SpeedExponent {
            name: "load.speed_exponent", unit: "1", requirement: R::NonNegative, seed: &[2.0],
            range: (0.0, 10.0),
            used_with: &[C::Load(LoadModel::Fan)],
        } => |p, _| p.speed_exponent;
        /// transverse pressure angle of all gears (contact ratio, ISO 6336 stiffness)
        PressureAngleDeg {
            name: "gear.pressure_angle_deg", unit: "deg", seed: &[20.0], range: (1.0, 45.0),
            used_with: TOOTH_GEOMETRY_USERS,
        } => |p, _| p.pressure_angle_deg;
        /// addendum / module of all gears (contact ratio, ISO 6336 stiffness)
        AddendumCoefficient {
            name: "gear.addendum", unit: "1 (of m)", seed: &[1.0], used_with: TOOTH_GEOMETRY_USERS,
            range: (0.1, 3.0),
        } => |p, _| p.addendum_coefficient;
    }
    Gears {
        /// profile shift coefficient x (contact ratio, ISO 6336 stiffness)
        ProfileShift(ToothedGear) {
            name: "profile_shift.{}", unit: "1 (of m_n)", requirement: R::Finite, seed: &[0.0],
            range: (-1.0, 2.0),
            used_with: TOOTH_GEOMETRY_USERS, id_neutral: Some(0.0),
        } => |p, i| p.profile_shift[i];
    }
    Meshes {
        /// face width (overlap ratio of helical gears, ISO 6336 stiffness)
        FaceWidth(MeshIndex) {
            name: "mesh{}.face_width", unit: "m", requirement: R::NonNegative, seed: &[0.0],
            range: (0.0, 5.0),
            used_with: HELICAL_USERS, id_neutral: Some(0.0),
        } => |p, i| p.meshes[i].face_width;
        /// helix angle at the reference circle (contact length, ISO 6336); module and pressure angle stay transverse
        HelixAngleDeg(MeshIndex) {
            name: "mesh{}.helix_angle_deg", unit: "deg", requirement: R::NonNegative,
            range: (0.0, 45.0),
            seed: &[0.0], used_with: HELICAL_USERS, id_neutral: Some(0.0),
        } => |p, i| p.meshes[i].helix_angle_deg;
    }
    One {
        /// harmonics of the contact-length Fourier series (0: the exact contact length)
        FourierTerms {
            name: "mesh.fourier_terms", unit: "terms", requirement: R::WholeNumber, seed: &[0.0],
            range: (0.0, MAX_FOURIER_TERMS as f64),
            used_with: &[C::MeshShape(MeshShape::ContactLength)], id_neutral: Some(0.0),
        } => |p, _| p.fourier_terms;
    }
    Meshes {
        /// backlash along the line of action: teeth apart for -b < deflection < 0 (Kahraman and Singh 1990)
        MeshBacklash(MeshIndex) {
            name: "mesh{}.backlash", unit: "m", requirement: R::NonNegative, seed: &[0.0],
            range: (0.0, 1e-2),
            id_neutral: Some(0.0),
        } => |p, i| p.meshes[i].backlash;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_named_from_their_declaration() {
        assert_eq!(ParamKey::ShaftStiffness(2).name(), "shaft2.stiffness");
        assert_eq!(ParamKey::Teeth(ToothedGear::Gear2).name(), "teeth.gear2");
        assert_eq!(
            ParamKey::parse("mesh.kv_ratio"),
            Ok(ParamKey::MeshKvRatioBoth)
        );
        assert_eq!(ParamKey::all().len(), 60);
        assert_eq!(ParamKey::columns().count(), 57);
        for key in ParamKey::all() {
            assert_eq!(ParamKey::parse(&key.name()), Ok(*key), "{key}");
        }
    }

    #[test]
    fn aliases_set_every_mesh_and_take_their_targets_facts() {
        let mut p = GearboxParams::default();
        ParamKey::MeshKvRatioBoth.set(&mut p, 0.3);
        assert_eq!(p.meshes[0].kv_ratio, 0.3);
        assert_eq!(p.meshes[1].kv_ratio, 0.3);
        assert_eq!(ParamKey::MeshKvRatioBoth.get(&p), None);
        assert_eq!(ParamKey::MeshKvRatioBoth.requirement(), R::UnitInterval);
        assert!(ParamKey::MeshKvRatioBoth.overlaps(ParamKey::MeshKvRatio(2)));
        assert!(!ParamKey::MeshKvRatioBoth.overlaps(ParamKey::MeshStiffness(2)));
        assert_eq!(
            ParamKey::MeshStiffnessBoth.value_key(),
            ParamKey::MeshStiffness(1)
        );
    }

    #[test]
    fn unused_keys_name_the_models_that_use_them() {
        let mut m = Models::default();
        assert_eq!(
            ParamKey::FourierTerms.unused_because(&m).as_deref(),
            Some("it is only used with mesh_shape = contact_length")
        );
        assert_eq!(
            ParamKey::ProfileShift(ToothedGear::Gear1).unused_because(&m).as_deref(),
            Some("it is only used with mesh_shape = rectangular or contact_length, or mesh_stiffness = iso6336")
        );
        m.mesh_stiffness = MeshStiffnessSource::Iso6336;
        assert_eq!(
            ParamKey::ProfileShift(ToothedGear::Gear1).unused_because(&m),
            None
        );
        assert!(ParamKey::MeshStiffnessBoth
            .unused_because(&m)
            .unwrap()
            .contains("computed from the geometry"));
        assert_eq!(ParamKey::SpeedRpm.unused_because(&m), None);
    }
}
