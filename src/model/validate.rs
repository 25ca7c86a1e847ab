//! Validation: every parameter checked once against its declared requirement and the models'
//! needs, then the typed [`Gearbox`] built. The numerical core only accepts the latter.

use super::gearbox::Gearbox;
use super::keys::ParamKey;
use super::loads::DriverModel;
use super::param_error::ParamError;
use super::params::GearboxParams;
use super::requirement::Requirement;

impl GearboxParams {
    /// Applies `key = value` (no checking until [`validate`](Self::validate)).
    pub fn set(&mut self, key: ParamKey, value: f64) -> &mut Self {
        key.set(self, value);
        self
    }

    /// Every parameter column as (canonical key, value), aliases excluded.
    pub fn columns(&self) -> Vec<(String, f64)> {
        ParamKey::columns()
            .filter_map(|k| k.get(self).map(|v| (k.name(), v)))
            .collect()
    }

    /// Checks every value against its physical requirement and builds the typed model.
    pub fn validate(&self) -> Result<Gearbox, ParamError> {
        for key in ParamKey::columns() {
            key.check(key.get(self).expect("non-alias keys have values"))?;
        }
        if self.models.driver == DriverModel::InductionMotor && self.rated_slip <= 0.0 {
            return Err(ParamError::NonPhysical {
                key: ParamKey::RatedSlip.name(),
                value: self.rated_slip,
                requirement: Requirement::Positive,
            });
        }
        let stages = [self.stage_data(0)?, self.stage_data(1)?];
        let mut resolved = self.clone();
        for (mesh, stage) in resolved.meshes.iter_mut().zip(&stages) {
            if let Some(iso) = stage.iso {
                mesh.stiffness = iso.km;
            }
        }
        Ok(Gearbox::from_valid_params(resolved, stages))
    }
}
