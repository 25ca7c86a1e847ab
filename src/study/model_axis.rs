//! Axes over the model policies (stiffness shape and source, mesh phase, driver, load): a
//! study can compare models as it compares stiffnesses.

use std::str::FromStr;

use serde::Serialize;

use crate::model::{
    DriverModel, GearboxParams, LoadModel, MeshPhase, MeshShape, MeshStiffnessSource,
};

/// The policies an axis can vary, by the name used in `[base]` and in `[[axis]] model = ...`.
pub const MODEL_POLICIES: [&str; 5] = [
    "mesh_shape",
    "mesh_stiffness",
    "mesh_phase",
    "driver",
    "load",
];

/// One value of one model policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(tag = "policy", content = "value", rename_all = "snake_case")]
pub enum ModelChoice {
    MeshShape(MeshShape),
    MeshStiffness(MeshStiffnessSource),
    MeshPhase(MeshPhase),
    Driver(DriverModel),
    Load(LoadModel),
}

impl ModelChoice {
    /// Parses `value` of policy `policy` (one of [`MODEL_POLICIES`]).
    pub fn parse(policy: &str, value: &str) -> Result<ModelChoice, String> {
        Ok(match policy {
            "mesh_shape" => ModelChoice::MeshShape(MeshShape::from_str(value)?),
            "mesh_stiffness" => ModelChoice::MeshStiffness(MeshStiffnessSource::from_str(value)?),
            "mesh_phase" => ModelChoice::MeshPhase(MeshPhase::from_str(value)?),
            "driver" => ModelChoice::Driver(DriverModel::from_str(value)?),
            "load" => ModelChoice::Load(LoadModel::from_str(value)?),
            other => {
                return Err(format!(
                    "unknown model policy '{other}'; valid: {}",
                    MODEL_POLICIES.join(", ")
                ))
            }
        })
    }

    /// The policy's name, e.g. `mesh_shape`.
    pub fn policy(&self) -> &'static str {
        match self {
            ModelChoice::MeshShape(_) => "mesh_shape",
            ModelChoice::MeshStiffness(_) => "mesh_stiffness",
            ModelChoice::MeshPhase(_) => "mesh_phase",
            ModelChoice::Driver(_) => "driver",
            ModelChoice::Load(_) => "load",
        }
    }

    /// The value's name, e.g. `contact_length`.
    pub fn value(&self) -> &'static str {
        match self {
            ModelChoice::MeshShape(m) => m.name(),
            ModelChoice::MeshStiffness(m) => m.name(),
            ModelChoice::MeshPhase(m) => m.name(),
            ModelChoice::Driver(m) => m.name(),
            ModelChoice::Load(m) => m.name(),
        }
    }

    /// Sets this policy in `params`.
    pub fn apply(&self, params: &mut GearboxParams) {
        match *self {
            ModelChoice::MeshShape(m) => params.mesh_shape = m,
            ModelChoice::MeshStiffness(m) => params.mesh_stiffness = m,
            ModelChoice::MeshPhase(m) => params.mesh_phase = m,
            ModelChoice::Driver(m) => params.driver_model = m,
            ModelChoice::Load(m) => params.load_model = m,
        }
    }
}

/// Every combination of the model axes' choices applied to `base` (just `base` without model
/// axes): the models a study's variants can have, for checking that a key is used by some.
pub fn model_combinations(base: &GearboxParams, axes: &[&[ModelChoice]]) -> Vec<GearboxParams> {
    let mut out = vec![base.clone()];
    for choices in axes {
        out = out
            .iter()
            .flat_map(|p| {
                choices.iter().map(move |c| {
                    let mut q = p.clone();
                    c.apply(&mut q);
                    q
                })
            })
            .collect();
    }
    out
}
