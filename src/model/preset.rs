//! Named starting points for a gearbox. The seed preset's values are declared with the keys
//! ([`super::keys`]), so each number lives in one place.

use super::keys::ParamKey;
use super::params::GearboxParams;

crate::named_enum! {
/// Named starting points for a gearbox.
pub enum Preset ("preset") {
    /// Table 1 of the seed paper (Diehl and Tang's test gearbox), kv/km = 0.2 assumed.
    Seed = "seed",
}
}

impl Preset {
    /// The preset's parameters: every key at its declared seed value, the seed's models
    /// (sinusoidal, time-phased, given km, constant torques) and no gear errors.
    pub fn params(self) -> GearboxParams {
        match self {
            Preset::Seed => {
                let mut p = GearboxParams::default();
                for key in ParamKey::columns() {
                    key.set(
                        &mut p,
                        key.seed_value().expect("every column has a seed value"),
                    );
                }
                p
            }
        }
    }
}
