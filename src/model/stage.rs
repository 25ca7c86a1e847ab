//! What validation derives for each stage from its tooth geometry: the contact ratios a
//! stiffness shape needs and the ISO 6336-1 stiffness, with the checks that make them sound.

use super::iso6336::{iso_stiffness, IsoStiffness, IsoStiffnessError, MeshStiffnessSource};
use super::mesh_shape::MeshShape;
use super::param_error::ParamError;
use super::params::GearboxParams;
use super::tooth_geometry::StageContact;

/// What validation derived for one stage: its contact (when a shape or the stiffness
/// source needs the geometry) and its ISO 6336 stiffness (when that is the source).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct StageData {
    pub contact: Option<StageContact>,
    pub iso: Option<IsoStiffness>,
}

impl GearboxParams {
    /// Checks stage `i`'s geometry for the shape and stiffness source in use and derives
    /// what they need from it.
    pub(crate) fn stage_data(&self, i: usize) -> Result<StageData, ParamError> {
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
        if self.models.mesh_shape == MeshShape::Rectangular && self.meshes[i].helix_angle_deg > 0.0
        {
            return Err(bad(format!("mesh {mesh}: the rectangular stiffness is for spur gears; with mesh{mesh}.helix_angle_deg > 0 use mesh_shape = contact_length")));
        }
        let helical = self.meshes[i].helix_angle_deg > 0.0;
        if (helical || self.models.mesh_stiffness == MeshStiffnessSource::Iso6336)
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
        if self.models.mesh_shape == MeshShape::Rectangular {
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
        let iso = match self.models.mesh_stiffness {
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
