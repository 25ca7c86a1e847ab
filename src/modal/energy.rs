//! Where a mode's strain energy sits. A mode's share of strain energy in a mesh measures how
//! strongly the mesh's stiffness fluctuation excites it and how much of the dynamic tooth
//! load it carries (Velex and Ajmi, "On the modelling of excitations in geared systems by
//! transmission errors", J. Sound Vib. 290, 2006; the mesh strain-energy criterion for
//! critical modes).

use serde::Serialize;

use crate::model::{Gearbox, N_DOF};

/// Shares of a mode's strain energy 1/2 phi^T K phi (mean mesh stiffness) in each element,
/// dimensionless, summing to 1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StrainEnergy {
    /// Shafts 1 (driver-pinion 1), 2 (gear 1-pinion 2), 3 (gear 2-load).
    pub shaft: [f64; 3],
    /// Meshes 1 and 2.
    pub mesh: [f64; 2],
}

impl StrainEnergy {
    /// The share in both meshes together.
    pub fn mesh_total(&self) -> f64 {
        self.mesh[0] + self.mesh[1]
    }

    /// NaN everywhere: a mode that could not be matched.
    pub const UNKNOWN: StrainEnergy = StrainEnergy {
        shaft: [f64::NAN; 3],
        mesh: [f64::NAN; 2],
    };

    /// The shares in column order: shaft1, shaft2, shaft3, mesh1, mesh2.
    pub fn shares(&self) -> [f64; 5] {
        let [a, b, c] = self.shaft;
        let [d, e] = self.mesh;
        [a, b, c, d, e]
    }
}

/// Names of the elements, in [`StrainEnergy::shares`] order.
pub const ELEMENTS: [&str; 5] = ["shaft1", "shaft2", "shaft3", "mesh1", "mesh2"];

/// The strain-energy shares of the undamped mode `shape` (any scaling) of `gearbox` at its
/// mean mesh stiffness: shaft i stores k_i (phi_a - phi_b)^2 / 2, mesh m stores
/// k_m (g_m . phi)^2 / 2 with g_m the unit-deflection vector.
pub fn strain_energy(gearbox: &Gearbox, shape: &[f64; N_DOF]) -> StrainEnergy {
    let shaft = gearbox.shafts().map(|s| {
        let d = shape[s.from.index()] - shape[s.to.index()];
        s.stiffness * d * d
    });
    let mesh = gearbox.meshes().map(|m| {
        let d = m.deflection(shape);
        m.mean_stiffness * d * d
    });
    let total: f64 = shaft.iter().chain(&mesh).sum();
    StrainEnergy {
        shaft: shaft.map(|e| e / total),
        mesh: mesh.map(|e| e / total),
    }
}
