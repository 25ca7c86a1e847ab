//! The gearbox: parameters and their declarations, the model policies, the validated six-DOF
//! model, its operating point and its characteristic frequencies. No I/O.
//!
//! Inside, arrows point one way: [`keys`] declares every parameter over [`params`] (the raw
//! values) and [`choices`] (the model policies); [`validate`] checks them and builds the
//! [`Gearbox`]; the physics files below know nothing of keys.

mod base;
mod chain;
mod choices;
mod contact;
mod cycles;
mod dof;
mod flank;
mod frequencies;
mod gear_errors;
mod gearbox;
mod iso6336;
mod keys;
pub mod lanes;
mod loads;
mod mesh_note;
mod mesh_shape;
mod operating_point;
mod param_error;
mod params;
mod preset;
mod requirement;
mod stage;
mod tooth_geometry;
mod validate;

pub(crate) use base::unused_by_all;
pub use base::{BaseError, BaseSpec};
pub use chain::ChainValue;
pub use choices::{ModelChoice, Models, Policy};
pub use contact::{ContactShare, ContactSystem, ContactTally, Impact};
pub use dof::{Dof, ToothedGear};
pub use flank::{Contact, ContactPattern, IN_CONTACT};
pub use frequencies::{
    harmonic_name, CharacteristicFrequencies, FrequencyKind, NamedFrequency, SIDEBAND_ORDERS,
};
pub use gear_errors::{GearErrors, MeshErrors};
pub use gearbox::{
    gcd, DofMatrix, DofVector, Gearbox, Mesh, Shaft, State, StateMatrix, N_DOF, N_STATE,
};
pub use iso6336::{iso_stiffness, IsoStiffness, MeshStiffnessSource, Q_COEFFICIENTS};
pub use keys::{parse_assignment, MeshIndex, ParamKey, ShaftIndex, DEFAULT_KV_RATIO};
pub use loads::{DriverModel, LoadModel, Loading, MeshPhase, TorqueProfile};
pub use mesh_shape::{contact_length_coefficient, MeshShape, ShapeContact, MAX_FOURIER_TERMS};
pub use operating_point::StaticLoads;
pub use param_error::ParamError;
pub use params::{GearErrorParams, GearboxParams, MeshParams, ShaftParams, TOOTH_GEOMETRY_USERS};
pub use preset::Preset;
pub use requirement::{Requirement, MIN_TEETH};
pub use tooth_geometry::{contact_ratio, inverse_involute, involute, StageContact, StageGeometry};
