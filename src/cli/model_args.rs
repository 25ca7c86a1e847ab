//! The model flags (`--preset`, `--set`, `--mesh-shape`, ...) as a validated gearbox.

use gearsweep::model::{parse_assignment, BaseError, BaseSpec, GearboxParams, Preset};

use super::{CliError, ModelArgs};

impl ModelArgs {
    /// The preset with every `--set` and model flag applied, built and validated by the same
    /// [`BaseSpec`] as a study's `[base]`; a `--set` of a key the chosen models do not use is
    /// refused, since it would change nothing.
    pub fn params(&self) -> Result<(Preset, GearboxParams), CliError> {
        let mut spec = BaseSpec {
            preset: self.preset,
            models: self.models.0.clone(),
            ..BaseSpec::default()
        };
        for text in &self.set {
            spec.sets
                .push(parse_assignment(text).map_err(CliError::input)?);
        }
        let params = spec.build(&[]).map_err(|e| match e {
            BaseError::Unused { key, why, .. } => CliError::Input(format!(
                "--set {key}: it has no effect here: {why}; remove it or choose the model that uses it"
            )),
            BaseError::Conflict { first, second, .. } => CliError::Input(format!(
                "--set {first} and --set {second} both set the same value; give it once"
            )),
            BaseError::Invalid(e) => CliError::input(e),
        })?;
        Ok((self.preset, params))
    }
}
