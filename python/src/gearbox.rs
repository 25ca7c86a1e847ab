//! The gearbox a call is about, from the keyword arguments every command takes: `preset`,
//! `set` (a dict of parameter key to value) and the model keywords named as the command
//! line's flags (`mesh_shape="contact_length"`), built by the library's
//! [`gearbox_params`], the one place the command line's `--set` goes through too.

use pyo3::prelude::*;
use pyo3::types::PyDict;

use gearsweep::command::gearbox_params;
use gearsweep::model::{GearboxParams, ParamError, ParamKey, Policy, Preset};
use gearsweep::util::named::Named;

use crate::error::{bad, command};

/// `preset`, `set` and the model keywords `models` as validated parameters.
pub fn params(
    preset: &str,
    set: Option<&Bound<'_, PyDict>>,
    models: Option<&Bound<'_, PyDict>>,
) -> PyResult<(Preset, GearboxParams)> {
    let preset = Preset::parse_name(preset).map_err(|e| bad(format!("preset=: {e}")))?;
    let mut sets = Vec::new();
    for (k, v) in set.into_iter().flat_map(|d| d.iter()) {
        let name: String = k.extract().map_err(|_| {
            bad("set: its keys are parameter names, e.g. {\"shaft1.stiffness\": 9000}; see gearsweep.keys()")
        })?;
        let key = ParamKey::parse(&name).map_err(|e| bad(format!("set[\"{name}\"]: {e}")))?;
        let value = v
            .extract::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| {
                let text = v.str().map(|s| s.to_string()).unwrap_or_default();
                let e = ParamError::NotANumber {
                    key: key.name(),
                    text,
                };
                bad(format!("set[\"{name}\"]: {e}"))
            })?;
        sets.push((key, value));
    }
    let mut choices = Vec::new();
    for (k, v) in models.into_iter().flat_map(|d| d.iter()) {
        let name: String = k.extract()?;
        let policy = Policy::parse_name(&name).map_err(|_| {
            bad(format!(
                "unexpected keyword argument {name}=; the model keywords are {}",
                Policy::names().join(", ")
            ))
        })?;
        let text: String = v
            .extract()
            .map_err(|_| bad(format!("{name}=: give the model's name as a string")))?;
        choices.push(
            policy
                .parse_value(&text)
                .map_err(|e| bad(format!("{name}=: {e}")))?,
        );
    }
    let params = gearbox_params(preset, sets, choices).map_err(command)?;
    Ok((preset, params))
}
