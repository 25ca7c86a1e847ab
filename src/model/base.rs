//! The one builder of a base gearbox, for `simulate --set` and a study's `[base]` alike: a
//! preset, key overrides and model choices in, checked parameters out.

use thiserror::Error;

use super::choices::{model_combinations, ModelChoice, Models};
use super::keys::ParamKey;
use super::param_error::ParamError;
use super::params::GearboxParams;
use super::preset::Preset;

/// A base gearbox as a user describes it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BaseSpec {
    pub preset: Preset,
    /// Key overrides, in the order given.
    pub sets: Vec<(ParamKey, f64)>,
    /// Model choices, in the order given.
    pub models: Vec<ModelChoice>,
}

/// Why a base gearbox cannot be built; `index` points into [`BaseSpec::sets`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum BaseError {
    #[error("{key} has no effect here: {why}")]
    Unused {
        index: usize,
        key: ParamKey,
        why: String,
    },
    #[error("{first} and {second} both set the same value; give it once")]
    Conflict {
        index: usize,
        first: ParamKey,
        second: ParamKey,
    },
    #[error(transparent)]
    Invalid(#[from] ParamError),
}

impl BaseSpec {
    /// The preset with every override and model choice applied, validated. A key that no
    /// model of `base` combined with `model_axes` (a study's model axes) uses is refused,
    /// since it would change nothing.
    pub fn build(&self, model_axes: &[&[ModelChoice]]) -> Result<GearboxParams, BaseError> {
        let params = self.assemble(model_axes)?;
        params.validate()?;
        Ok(params)
    }

    /// [`Self::build`] without the final validation, for a caller that validates the base
    /// with more applied (a study: the first point of every axis).
    pub(crate) fn assemble(
        &self,
        model_axes: &[&[ModelChoice]],
    ) -> Result<GearboxParams, BaseError> {
        for (j, (second, _)) in self.sets.iter().enumerate() {
            if let Some((first, _)) = self.sets[..j].iter().find(|(k, _)| k.overlaps(*second)) {
                return Err(BaseError::Conflict {
                    index: j,
                    first: *first,
                    second: *second,
                });
            }
        }
        let mut params = self.preset.params();
        for (key, value) in &self.sets {
            params.set(*key, *value);
        }
        for choice in &self.models {
            params.models.set(*choice);
        }
        for (index, (key, _)) in self.sets.iter().enumerate() {
            if let Some(why) = unused_by_all(*key, params.models, model_axes) {
                return Err(BaseError::Unused {
                    index,
                    key: *key,
                    why,
                });
            }
        }
        Ok(params)
    }
}

/// Why `key` has no effect in any of the models `base` and `model_axes` make, or `None` when
/// one of them uses it.
pub(crate) fn unused_by_all(
    key: ParamKey,
    base: Models,
    model_axes: &[&[ModelChoice]],
) -> Option<String> {
    let mut reasons = model_combinations(base, model_axes)
        .into_iter()
        .map(|m| key.unused_because(&m));
    let first = reasons.next()??;
    reasons.all(|r| r.is_some()).then_some(first)
}
