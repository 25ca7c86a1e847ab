//! The model flags (`--preset`, `--set`, `--mesh-shape`, ...) as a validated gearbox.

use gearsweep::command::gearbox_params;
use gearsweep::model::{parse_assignment, GearboxParams, Preset};

use super::{CliError, ModelArgs};

impl ModelArgs {
    /// The preset with every `--set` and model flag applied ([`gearbox_params`]).
    pub fn params(&self) -> Result<(Preset, GearboxParams), CliError> {
        let sets = self
            .set
            .iter()
            .map(|text| parse_assignment(text).map_err(CliError::input))
            .collect::<Result<Vec<_>, _>>()?;
        let params = gearbox_params(self.preset, sets, self.models.0.clone())?;
        Ok((self.preset, params))
    }
}
