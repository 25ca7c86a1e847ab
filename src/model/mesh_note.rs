//! A one-line statement of how each mesh's stiffness is modelled, for reports and plots.

use super::gearbox::{Gearbox, Mesh};
use super::iso6336::IsoStiffness;
use super::mesh_shape::MeshShape;

impl Mesh {
    /// How this mesh's stiffness is modelled, `None` for the seed's own form (sinusoid, km as
    /// given), whose kv assumption is stated separately.
    pub(crate) fn model_note(&self, index: usize) -> Option<String> {
        let n = index + 1;
        let shape = match self.shape {
            MeshShape::Sinusoid if self.iso.is_none() => return None,
            MeshShape::Sinusoid => format!("sinusoid, kv = {:.3e} N/m", self.variation),
            MeshShape::Rectangular => format!(
                "rectangular, eps_alpha = {:.4}, kv = {:.3e} N/m",
                self.contact.profile_ratio, self.variation
            ),
            MeshShape::ContactLength => format!(
                "contact length, eps_alpha = {:.4}, eps_beta = {:.4}, {}",
                self.contact.profile_ratio,
                self.contact.overlap_ratio,
                match self.contact.fourier_terms {
                    0 => "exact".to_string(),
                    t => format!("{t}-term Fourier series"),
                }
            ),
        };
        let km = match &self.iso {
            None => format!("km = {:.4e} N/m as given", self.mean_stiffness),
            Some(iso) => iso_note(iso),
        };
        Some(format!("mesh {n}: {shape}; {km}"))
    }
}

fn iso_note(iso: &IsoStiffness) -> String {
    format!(
        "km = {:.4e} N/m from ISO 6336-1: z_n {:.1}/{:.1}, c'_th {:.2}, C_M 0.8, C_R 1 (solid), \
         C_B {:.3}, load factor {:.3} at {:.1} N/mm, c' {:.2}, c_gamma_alpha {:.2} N/(mm um), \
         times face width and cos^2 of the pressure angle",
        iso.km,
        iso.virtual_teeth[0],
        iso.virtual_teeth[1],
        iso.c_th,
        iso.c_b,
        iso.load_factor,
        iso.specific_load,
        iso.single,
        iso.mesh_alpha
    )
}

impl Gearbox {
    /// Notes on the mesh stiffness models in use (empty for the seed's form).
    pub(crate) fn mesh_model_notes(&self) -> Vec<String> {
        self.meshes
            .iter()
            .enumerate()
            .filter_map(|(i, m)| m.model_note(i))
            .collect()
    }
}
