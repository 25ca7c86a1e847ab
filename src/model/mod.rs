//! The gearbox: parameters, the validated six-DOF model, its operating point and its
//! characteristic frequencies. No I/O.

mod cycles;
mod errors;
mod frequencies;
mod gearbox;
mod iso6336;
mod keys;
mod loads;
mod mesh_note;
mod mesh_shape;
mod operating_point;
mod params;
mod tooth_geometry;

pub use cycles::cos_cycles;
pub use errors::{GearErrors, MeshErrors};
pub use frequencies::{
    harmonic_name, CharacteristicFrequencies, FrequencyKind, NamedFrequency, SIDEBAND_ORDERS,
};
pub use gearbox::{
    gcd, DofMatrix, DofVector, Gearbox, Mesh, Shaft, State, StateMatrix, N_DOF, N_STATE,
};
pub use iso6336::{iso_stiffness, IsoStiffness, MeshStiffnessSource, Q_COEFFICIENTS};
pub use keys::{
    edit_distance, nearest, parse_assignment, parse_number, Dof, MeshIndex, ParamKey, ShaftIndex,
    ToothedGear,
};
pub use loads::{DriverModel, LoadModel, Loading, MeshPhase, TorqueProfile};
pub use mesh_shape::{contact_length_coefficient, MeshShape, ShapeContact, MAX_FOURIER_TERMS};
pub use operating_point::StaticLoads;
pub use params::{
    GearErrorParams, GearboxParams, MeshParams, Preset, Requirement, ShaftParams, DEFAULT_KV_RATIO,
    MIN_TEETH,
};
pub use tooth_geometry::{contact_ratio, inverse_involute, involute, StageContact, StageGeometry};
