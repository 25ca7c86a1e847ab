//! The row one variant of a study produces, and the dataset's columns declared once: their
//! names, types and order come from [`variant_columns`] alone, so the Parquet writer, the
//! optimizer and the docs cannot disagree. Pure: the runner at the edge writes the rows.

use serde::Serialize;

use crate::campbell::ResonanceMargin;
use crate::modal::{StrainEnergy, ELEMENTS};
use crate::model::{harmonic_name, ContactShare, Models, ParamKey, Policy, SIDEBAND_ORDERS};
use crate::simulation::RunStatus;
use crate::util::hash::Fnv1a;

/// Elastic modes of the six-DOF model.
pub const MODES: usize = crate::modal::MODE_COUNT;

crate::named_enum! {
/// Why a variant ended before any run could (so it has no run status).
pub enum SetupFailure ("setup failure") {
    /// The parameters are not physical (the reason names the key).
    Invalid = "invalid",
    /// An eigen-analysis did not converge.
    ModalFailure = "modal_failure",
}
}

/// How a variant's row ended: its run's own status (`ok`, `unstable`, `non_finite`, ...), or
/// a failure before any run. Written as the status's name in the `status` column.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RowStatus {
    Run(RunStatus),
    Setup(SetupFailure),
}

impl RowStatus {
    /// Completed; every metric is valid.
    pub const OK: RowStatus = RowStatus::Run(RunStatus::Ok);
    /// The response grew without bound, or the largest Floquet multiplier exceeds 1.
    pub const UNSTABLE: RowStatus = RowStatus::Run(RunStatus::Unstable);
    /// The response or the solver produced NaN or infinity.
    pub const NON_FINITE: RowStatus = RowStatus::Run(RunStatus::NonFinite);
    pub const INVALID: RowStatus = RowStatus::Setup(SetupFailure::Invalid);
    pub const MODAL_FAILURE: RowStatus = RowStatus::Setup(SetupFailure::ModalFailure);

    /// The name in the `status` column.
    pub fn name(self) -> &'static str {
        match self {
            RowStatus::Run(s) => s.name(),
            RowStatus::Setup(f) => f.name(),
        }
    }
}

impl From<RunStatus> for RowStatus {
    fn from(s: RunStatus) -> RowStatus {
        RowStatus::Run(s)
    }
}

impl std::str::FromStr for RowStatus {
    type Err = crate::util::named::UnknownName;

    /// A `status` column's value: a run status, else a setup failure.
    fn from_str(text: &str) -> Result<RowStatus, Self::Err> {
        text.parse::<RunStatus>()
            .map(RowStatus::Run)
            .or_else(|_| text.parse::<SetupFailure>().map(RowStatus::Setup))
    }
}

impl Serialize for RowStatus {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl std::fmt::Display for RowStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

crate::named_enum! {
/// How a variant's steady state is found (the study's `analysis.steady_state`).
pub enum SteadyState ("steady-state method") {
    /// Integrate `[simulation]`'s t_end and analyse the window's spectrum (default; every
    /// variant).
    Integrate = "integrate",
    /// Solve for the periodic orbit by shooting (constant torques and time-phased meshes;
    /// other variants are integrated). Exact harmonics, no transient, no spectra table.
    Periodic = "periodic",
}
}

/// A stable id: FNV-1a over the parameter columns a gearbox uses (names and exact bits), its
/// torque histories when not constant and its non-default models, so the same gearbox gets
/// the same id in any run, shard or study ordering.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub struct VariantId(pub u64);

impl VariantId {
    /// One rule: a key is hashed unless its model does not use it or it holds its declared
    /// neutral value (so ids from before a feature existed stay what they were).
    pub fn of(params: &crate::model::GearboxParams) -> VariantId {
        let mut h = Fnv1a::new();
        for key in ParamKey::columns() {
            let value = key.get(params).expect("column");
            if key.unused_because(&params.models).is_some() || key.id_neutral() == Some(value) {
                continue;
            }
            h.feed(key.name().as_bytes());
            h.feed(&value.to_bits().to_le_bytes());
        }
        let l = &params.loading;
        if !(l.driver.is_constant() && l.load.is_constant()) {
            h.feed(format!("driver={};load={}", l.driver, l.load).as_bytes());
        }
        for tag in params.models.id_tags() {
            h.feed(tag.as_bytes());
        }
        VariantId(h.finish())
    }
}

impl std::fmt::Display for VariantId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:016x}", self.0)
    }
}

/// One row of the variants table. Metrics of a variant that did not complete are NaN.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VariantRow {
    pub index: u64,
    pub id: VariantId,
    pub status: RowStatus,
    pub status_reason: String,
    /// Parameter values in [`ParamKey::columns`] order (km resolved where validation derived
    /// it).
    pub params: Vec<f64>,
    /// Driver and load torque profiles, as text (`constant`, `sinusoid(a=0.1,f=2Hz,...)`).
    pub driver_torque_profile: String,
    pub load_torque_profile: String,
    pub models: Models,
    pub natural_hz: [f64; MODES],
    pub damping: [f64; MODES],
    /// The variant's modes matched to the study's base modes by shape (MAC), in base-mode
    /// order; NaN where the match is ambiguous or no modes were computed.
    pub tracked: [TrackedColumns; MODES],
    /// Resonance margin over the study's speed range (the variant's own speed by default).
    pub resonance: ResonanceMargin,
    /// The same over only the modes with at least `analysis.critical_energy` of their strain
    /// energy in the meshes (infinite, mode 0, when none is).
    pub critical: ResonanceMargin,
    /// How the steady state was found (`None` when the variant never ran).
    pub steady_method: Option<SteadyState>,
    /// Largest Floquet multiplier modulus apart from the rigid-body pair (NaN when not
    /// computed: non-periodic variants, or stability = "none").
    pub floquet_max_modulus: f64,
    /// floquet_max_modulus < 1 (None when not computed).
    pub stable: Option<bool>,
    /// Amplitudes at the characteristic frequencies, in [`amplitude_names`] order: each
    /// line's own (fitted with its neighbours over the window, or the periodic orbit's exact
    /// harmonic), signal units.
    pub amplitudes: Vec<f64>,
    /// The windowed transform's amplitude at each, neighbours' leakage included (the
    /// periodic orbit's exact harmonic again: it has no window).
    pub windowed_amplitudes: Vec<f64>,
    /// Whether each stands above the local noise floor by the presence factor (None when the
    /// run did not complete). For a periodic orbit, whether it is nonzero.
    pub present: Vec<Option<bool>>,
    pub signal_rms: f64,
    pub dynamic_factor: [f64; 2],
    pub mesh_force_min: [f64; 2],
    /// Contact shares of the steady state (None when it was not reached).
    pub contact: Option<ContactShare>,
    /// Periodic orbits shooting found (0 when shooting was not used or found none).
    pub periodic_orbits: u32,
    /// More than one orbit found (None when shooting was not used).
    pub coexisting: Option<bool>,
    /// Stable attractors found: the stable periodic orbits of period 1 to 4 mesh periods and
    /// the distinct motions that are not periodic (0 when no search applies: integrated
    /// runs that are not of the periodic form; 1 for a stable linear orbit).
    pub attractors: u32,
    /// The largest dynamic factor over every stable attractor found, either mesh (NaN when
    /// no search applies): what the gearbox can settle in at its worst.
    pub dynamic_factor_worst: f64,
    /// API 684's torsional separation of the critical modes from the mesh harmonics and the
    /// shafts' 1x and 2x over the speed range (infinite when no mode counts; NaN before the
    /// modal analysis); the rule passes at 0.10 ([`crate::campbell::api684`]).
    pub api684_separation: f64,
    /// Over the speed range, by continuation (NaN without `analysis.response_points`): the
    /// largest dynamic factor of a stable orbit on any branch traced, its speed (rpm), and the
    /// width of the primary branch's coexistence intervals between folds (rpm, 0 when none).
    pub dynamic_factor_peak: f64,
    pub speed_at_peak_rpm: f64,
    pub hysteresis_rpm: f64,
    /// Period of the branch `dynamic_factor_peak` lies on, in mesh periods (0 when none).
    pub peak_period_multiple: u32,
    /// Branches the speed response traced (0 without one).
    pub response_branches: u32,
    pub transient_residual: f64,
    pub steps: u64,
    pub rejected_steps: u64,
    pub rhs_evals: u64,
    /// Contact changes located by the integration.
    pub events: u64,
    /// Wall time of the integration, s (the one column that differs between runs).
    pub wall_s: f64,
}

/// One base mode followed through a sweep: the columns `mode{j}_hz`, `mode{j}_mac` and
/// `mode{j}_energy_{element}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrackedColumns {
    /// Natural frequency of the variant mode that matches base mode j, Hz (NaN when the best
    /// match's MAC is below [`crate::modal::MAC_THRESHOLD`]).
    pub hz: f64,
    /// The MAC of that best match, 0-1 (reported even when ambiguous; NaN without modes).
    pub mac: f64,
    /// Its strain-energy shares (NaN when ambiguous).
    pub energy: StrainEnergy,
}

impl TrackedColumns {
    /// No modes computed.
    pub const UNKNOWN: TrackedColumns = TrackedColumns {
        hz: f64::NAN,
        mac: f64::NAN,
        energy: StrainEnergy::UNKNOWN,
    };
}

impl VariantRow {
    /// max(dynamic_factor_1, dynamic_factor_2).
    pub fn dynamic_factor_max(&self) -> f64 {
        self.dynamic_factor[0].max(self.dynamic_factor[1])
    }
}

/// A variant's spectrum rows (long format), as the study's spectra policy keeps them.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct SpectrumRows {
    pub freq_hz: Vec<f64>,
    pub amplitude: Vec<f64>,
    /// Peak labels (peaks policy only).
    pub label: Vec<Option<String>>,
}

/// Result of one variant.
#[derive(Debug, Clone, PartialEq)]
pub struct VariantResult {
    pub row: VariantRow,
    pub spectrum: Option<SpectrumRows>,
}

/// Names of the characteristic frequencies with mesh harmonics 1..=`harmonics`, in the order
/// of [`crate::model::CharacteristicFrequencies::named`]: the `amp_` and `present_` columns.
pub fn amplitude_names(harmonics: u32) -> Vec<String> {
    let mut names: Vec<String> = (1..=3).map(|i| format!("f_r{i}")).collect();
    for i in 1..=2 {
        names.extend((1..=harmonics.max(1)).map(|h| harmonic_name(h, &format!("f_m{i}"))));
    }
    names.extend(["f_ap1", "f_ap2", "f_tr1", "f_tr2"].map(String::from));
    for i in 1..=2 {
        for s in [i, i + 1] {
            for k in 1..=SIDEBAND_ORDERS {
                let shaft = harmonic_name(k, &format!("f_r{s}"));
                names.push(format!("f_m{i}-{shaft}"));
                names.push(format!("f_m{i}+{shaft}"));
            }
        }
    }
    names
}

/// One column's values, typed.
#[derive(Debug, Clone, PartialEq)]
pub enum ColumnValues {
    F64(Vec<f64>),
    /// Whole-number parameters (teeth, seeds, term counts).
    I64(Vec<i64>),
    U64(Vec<u64>),
    U32(Vec<u32>),
    Text(Vec<String>),
    Flag(Vec<Option<bool>>),
}

/// A named column of the variants table.
#[derive(Debug, Clone, PartialEq)]
pub struct TableColumn {
    pub name: String,
    pub values: ColumnValues,
}

struct Columns<'a> {
    rows: &'a [&'a VariantRow],
    out: Vec<TableColumn>,
}

impl Columns<'_> {
    fn push(&mut self, name: impl Into<String>, values: ColumnValues) {
        self.out.push(TableColumn {
            name: name.into(),
            values,
        });
    }
    fn f64(&mut self, name: impl Into<String>, get: impl Fn(&VariantRow) -> f64) {
        let v = self.rows.iter().map(|r| get(r)).collect();
        self.push(name, ColumnValues::F64(v));
    }
    fn u64(&mut self, name: &str, get: impl Fn(&VariantRow) -> u64) {
        let v = self.rows.iter().map(|r| get(r)).collect();
        self.push(name, ColumnValues::U64(v));
    }
    fn text(&mut self, name: &str, get: impl Fn(&VariantRow) -> String) {
        let v = self.rows.iter().map(|r| get(r)).collect();
        self.push(name, ColumnValues::Text(v));
    }
    fn flag(&mut self, name: impl Into<String>, get: impl Fn(&VariantRow) -> Option<bool>) {
        let v = self.rows.iter().map(|r| get(r)).collect();
        self.push(name, ColumnValues::Flag(v));
    }
}

/// The variants table of `rows`: every column, in dataset order. The one declaration of the
/// dataset's metric columns. `aliases` are alias keys a study's axes vary (`mesh.kv_ratio`):
/// each gets a column of its own after the parameters, so every axis is queryable under the
/// name the study gave it.
pub fn variant_columns(
    rows: &[&VariantRow],
    amplitude_names: &[String],
    aliases: &[ParamKey],
) -> Vec<TableColumn> {
    let mut c = Columns {
        rows,
        out: Vec::new(),
    };
    c.u64("variant_index", |r| r.index);
    c.text("variant_id", |r| r.id.to_string());
    c.text("status", |r| r.status.name().to_string());
    c.text("status_reason", |r| r.status_reason.clone());
    let columns: Vec<ParamKey> = ParamKey::columns().collect();
    for (j, key) in columns.iter().enumerate() {
        if key.requirement().is_whole() {
            let v = rows.iter().map(|r| r.params[j] as i64).collect();
            c.push(key.name(), ColumnValues::I64(v));
        } else {
            c.f64(key.name(), |r| r.params[j]);
        }
    }
    for alias in aliases {
        let j = columns
            .iter()
            .position(|k| *k == alias.value_key())
            .expect("an alias sets a column");
        c.f64(alias.name(), |r| r.params[j]);
    }
    c.text("driver_torque_profile", |r| r.driver_torque_profile.clone());
    c.text("load_torque_profile", |r| r.load_torque_profile.clone());
    for policy in Policy::ALL {
        c.text(policy.column(), |r| {
            r.models.get(*policy).value().to_string()
        });
    }
    for m in 0..MODES {
        c.f64(format!("f_n{}_hz", m + 1), |r| r.natural_hz[m]);
    }
    for m in 0..MODES {
        c.f64(format!("zeta_{}", m + 1), |r| r.damping[m]);
    }
    for m in 0..MODES {
        c.f64(format!("mode{}_hz", m + 1), |r| r.tracked[m].hz);
        c.f64(format!("mode{}_mac", m + 1), |r| r.tracked[m].mac);
        for (e, element) in ELEMENTS.iter().enumerate() {
            c.f64(format!("mode{}_energy_{element}", m + 1), |r| {
                r.tracked[m].energy.shares()[e]
            });
        }
    }
    c.f64("resonance_margin", |r| r.resonance.margin);
    let modes = rows.iter().map(|r| r.resonance.mode as u32).collect();
    c.push("resonance_mode", ColumnValues::U32(modes));
    c.text("resonance_order", |r| r.resonance.order.clone());
    c.f64("critical_margin", |r| r.critical.margin);
    c.f64("api684_separation", |r| r.api684_separation);
    c.flag("api684_pass", |r| {
        (!r.api684_separation.is_nan())
            .then_some(r.api684_separation >= crate::campbell::api684::REQUIRED_SEPARATION)
    });
    let modes = rows.iter().map(|r| r.critical.mode as u32).collect();
    c.push("critical_mode", ColumnValues::U32(modes));
    c.text("critical_order", |r| r.critical.order.clone());
    c.text("steady_method", |r| {
        r.steady_method.map_or("", |s| s.name()).to_string()
    });
    c.f64("floquet_max_modulus", |r| r.floquet_max_modulus);
    c.flag("stable", |r| r.stable);
    for (a, name) in amplitude_names.iter().enumerate() {
        c.f64(format!("amp_{name}"), |r| r.amplitudes[a]);
    }
    for (a, name) in amplitude_names.iter().enumerate() {
        c.f64(format!("windowed_amp_{name}"), |r| r.windowed_amplitudes[a]);
    }
    for (a, name) in amplitude_names.iter().enumerate() {
        c.flag(format!("present_{name}"), |r| r.present[a]);
    }
    c.f64("signal_rms", |r| r.signal_rms);
    c.f64("dynamic_factor_max", VariantRow::dynamic_factor_max);
    for i in 0..2 {
        c.f64(format!("dynamic_factor_{}", i + 1), |r| r.dynamic_factor[i]);
        c.f64(format!("mesh_force_min_{}_n", i + 1), |r| {
            r.mesh_force_min[i]
        });
    }
    for i in 0..2 {
        let share =
            |r: &VariantRow, f: fn(&ContactShare) -> f64| r.contact.as_ref().map_or(f64::NAN, f);
        c.f64(format!("contact_loss_fraction_{}", i + 1), |r| {
            share(
                r,
                if i == 0 {
                    |s| s.apart_fraction[0]
                } else {
                    |s| s.apart_fraction[1]
                },
            )
        });
        c.f64(format!("back_contact_fraction_{}", i + 1), |r| {
            share(
                r,
                if i == 0 {
                    |s| s.back_fraction[0]
                } else {
                    |s| s.back_fraction[1]
                },
            )
        });
        c.text(&format!("impact_{}", i + 1), |r| {
            r.contact.map_or("", |s| s.impact[i].name()).to_string()
        });
    }
    let orbits = rows.iter().map(|r| r.periodic_orbits).collect();
    c.push("periodic_orbits", ColumnValues::U32(orbits));
    c.flag("coexisting_orbits", |r| r.coexisting);
    let attractors = rows.iter().map(|r| r.attractors).collect();
    c.push("attractors", ColumnValues::U32(attractors));
    c.f64("dynamic_factor_worst", |r| r.dynamic_factor_worst);
    c.f64("dynamic_factor_peak", |r| r.dynamic_factor_peak);
    c.f64("speed_at_peak_rpm", |r| r.speed_at_peak_rpm);
    c.f64("hysteresis_rpm", |r| r.hysteresis_rpm);
    let periods = rows.iter().map(|r| r.peak_period_multiple).collect();
    c.push("peak_period_multiple", ColumnValues::U32(periods));
    let branches = rows.iter().map(|r| r.response_branches).collect();
    c.push("response_branches", ColumnValues::U32(branches));
    c.f64("transient_residual", |r| r.transient_residual);
    c.u64("steps", |r| r.steps);
    c.u64("rejected_steps", |r| r.rejected_steps);
    c.u64("rhs_evals", |r| r.rhs_evals);
    c.u64("events", |r| r.events);
    c.f64("wall_s", |r| r.wall_s);
    c.out
}

#[cfg(test)]
mod tests {
    use super::{RowStatus, SetupFailure};
    use crate::simulation::RunStatus;

    #[test]
    fn every_row_status_reads_back_from_its_column_name() {
        let all: Vec<RowStatus> = RunStatus::ALL
            .iter()
            .map(|&s| RowStatus::Run(s))
            .chain(SetupFailure::ALL.iter().map(|&f| RowStatus::Setup(f)))
            .collect();
        for s in &all {
            assert_eq!(s.name().parse::<RowStatus>().unwrap(), *s);
        }
        assert_eq!(RowStatus::OK.name(), "ok");
        assert_eq!(RowStatus::MODAL_FAILURE.name(), "modal_failure");
        assert!("finished".parse::<RowStatus>().is_err());
    }
}
