//! The gearbox a call is about, from the keyword arguments every command takes: `preset`,
//! `set` (a dict of parameter key to value) and the model keywords named as the command
//! line's flags (`mesh_shape="contact_length"`), built by the library's
//! [`gearbox_params`], the one place the command line's `--set` goes through too.

use pyo3::prelude::*;
use pyo3::types::PyDict;

use gearsweep::command::gearbox_params;
use gearsweep::model::{GearboxParams, ParamError, ParamKey, Policy, Preset};
use gearsweep::util::named::Named;

use gearsweep::util::spelling::{did_you_mean, nearest};

use crate::error::{bad, library};

/// What a value given for a number is instead, if it is not one: a bool (an int to Python,
/// and so a number to a plain extraction) or a string.
pub fn not_a_number(v: &Bound<'_, PyAny>) -> Option<&'static str> {
    use pyo3::types::{PyBool, PyString};
    if v.is_instance_of::<PyBool>() {
        Some("a bool")
    } else if v.is_instance_of::<PyString>() {
        Some("a string")
    } else {
        None
    }
}

/// A number argument (`t_end=`, `margin=`): a float or an int, not a bool or a string, which
/// a plain `f64` would take (`True` as 1.0).
#[derive(Debug, Clone, Copy)]
pub struct Real(pub f64);

impl<'py> FromPyObject<'_, 'py> for Real {
    type Error = PyErr;

    fn extract(v: pyo3::Borrowed<'_, 'py, PyAny>) -> PyResult<Real> {
        if let Some(kind) = not_a_number(&v) {
            return Err(pyo3::exceptions::PyTypeError::new_err(format!(
                "{} is {kind}, not a number",
                v.repr().map(|s| s.to_string()).unwrap_or_default()
            )));
        }
        Ok(Real(v.extract::<f64>()?))
    }
}

/// A whole-number argument (`harmonics=`, `points=`): an int of 0 or more, not a bool.
#[derive(Debug, Clone, Copy)]
pub struct Count(pub u64);

impl<'py> FromPyObject<'_, 'py> for Count {
    type Error = PyErr;

    fn extract(v: pyo3::Borrowed<'_, 'py, PyAny>) -> PyResult<Count> {
        let refuse = |why: String| pyo3::exceptions::PyTypeError::new_err(why);
        let shown = v.repr().map(|s| s.to_string()).unwrap_or_default();
        if let Some(kind) = not_a_number(&v) {
            return Err(refuse(format!("{shown} is {kind}, not a whole number")));
        }
        let n: i128 = v
            .extract()
            .map_err(|_| refuse(format!("{shown} is not a whole number")))?;
        u64::try_from(n).map(Count).map_err(|_| {
            refuse(format!(
                "{shown} is negative; give a whole number of 0 or more"
            ))
        })
    }
}

impl Count {
    /// The count as a `usize`; one past it is out of every command's range, which the command
    /// then refuses by name.
    pub fn usize(self) -> usize {
        usize::try_from(self.0).unwrap_or(usize::MAX)
    }

    /// The count as a `u32`, likewise.
    pub fn u32(self) -> u32 {
        u32::try_from(self.0).unwrap_or(u32::MAX)
    }
}

/// A pair of numbers (`speed_range=(600, 1000)`): any sequence of two, a tuple, a list or a
/// numpy array.
#[derive(Debug, Clone, Copy)]
pub struct Pair(pub f64, pub f64);

impl<'py> FromPyObject<'_, 'py> for Pair {
    type Error = PyErr;

    fn extract(v: pyo3::Borrowed<'_, 'py, PyAny>) -> PyResult<Pair> {
        let shown = v.repr().map(|s| s.to_string()).unwrap_or_default();
        let refuse = || {
            pyo3::exceptions::PyTypeError::new_err(format!(
                "{shown} is not a pair of numbers; give (min, max)"
            ))
        };
        if not_a_number(&v).is_some() {
            return Err(refuse());
        }
        let items: Vec<Real> = v
            .try_iter()
            .map_err(|_| refuse())?
            .map(|item| item.and_then(|i| i.extract::<Real>()))
            .collect::<PyResult<_>>()
            .map_err(|_| refuse())?;
        match items[..] {
            [a, b] => Ok(Pair(a.0, b.0)),
            _ => Err(refuse()),
        }
    }
}

/// `preset`, `set` and the model keywords `models` as validated parameters; `keywords` are
/// the calling function's own keyword arguments (`function`, its name in this module),
/// suggested beside the model keywords when a keyword is neither.
pub fn params(
    preset: &str,
    set: Option<&Bound<'_, PyDict>>,
    models: Option<&Bound<'_, PyDict>>,
    function: &str,
) -> PyResult<(Preset, GearboxParams)> {
    let preset = Preset::parse_name(preset).map_err(|e| bad(format!("preset=: {e}")))?;
    let mut sets = Vec::new();
    for (k, v) in set.into_iter().flat_map(|d| d.iter()) {
        let name: String = k.extract().map_err(|_| {
            bad("set: its keys are parameter names, e.g. {\"shaft1.stiffness\": 9000}; see gearsweep.keys()")
        })?;
        let key = ParamKey::parse(&name).map_err(|e| bad(format!("set[\"{name}\"]: {e}")))?;
        if let Some(kind) = not_a_number(&v) {
            return Err(bad(format!(
                "set[\"{name}\"]: {} is {kind}, not a number; give the value in {} as a number",
                v.repr().map(|s| s.to_string()).unwrap_or_default(),
                key.unit()
            )));
        }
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
            let every: Vec<String> = own_keywords(k.py(), function)
                .into_iter()
                .chain(Policy::names().iter().map(|p| p.to_string()))
                .collect();
            let suggestion = nearest(&name, &every).map(|k| format!("{k}="));
            bad(format!(
                "unexpected keyword argument {name}={}; the model keywords are {}",
                did_you_mean(suggestion.as_deref()),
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
    let params = gearbox_params(preset, sets, choices).map_err(library)?;
    Ok((preset, params))
}

/// The keyword arguments of `function`, one of this module's, read from the signature PyO3
/// derives from its `#[pyo3(signature = ...)]`: the one place they are written (none when it
/// cannot be read).
fn own_keywords(py: Python<'_>, function: &str) -> Vec<String> {
    let signature = py
        .import("gearsweep._gearsweep")
        .and_then(|m| m.getattr(function))
        .and_then(|f| f.getattr("__text_signature__"))
        .and_then(|s| s.extract::<String>());
    let Ok(signature) = signature else {
        return Vec::new();
    };
    signature
        .trim_start_matches('(')
        .trim_end_matches(')')
        .split(',')
        .map(|p| p.split('=').next().unwrap_or("").trim())
        .filter(|p| !p.is_empty() && !p.starts_with(['*', '/', '$']))
        .map(str::to_string)
        .collect()
}
