//! The gearbox: parameters, the validated six-DOF model, its operating point and its
//! characteristic frequencies. No I/O.

mod cycles;
mod errors;
mod frequencies;
mod gearbox;
mod keys;
mod loads;
mod mesh_shape;
mod operating_point;
mod params;

pub use cycles::cos_cycles;
pub use errors::{GearErrors, MeshErrors};
pub use frequencies::{
    harmonic_name, CharacteristicFrequencies, FrequencyKind, NamedFrequency, SIDEBAND_ORDERS,
};
pub use gearbox::{
    gcd, DofMatrix, DofVector, Gearbox, Mesh, Shaft, State, StateMatrix, N_DOF, N_STATE,
};
pub use keys::{
    edit_distance, nearest, parse_assignment, parse_number, Dof, MeshIndex, ParamKey, ShaftIndex,
    ToothedGear,
};
pub use loads::{DriverModel, LoadModel, Loading, MeshPhase, TorqueProfile};
pub use mesh_shape::{contact_ratio, MeshShape};
pub use operating_point::StaticLoads;
pub use params::{
    GearErrorParams, GearboxParams, MeshParams, Preset, Requirement, ShaftParams, DEFAULT_KV_RATIO,
    MIN_TEETH,
};
