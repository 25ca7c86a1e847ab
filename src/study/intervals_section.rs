//! Validation of the `[intervals]` section: the keys, ranges and settings of the safe
//! intervals (and, for two keys, the margin map) a study's run writes next to its dataset.

use crate::util::shown::Shown;
use toml::Spanned;

use super::error::StudyError;
use super::raw::RawIntervals;
use super::source::Source;
use super::AnalysisSettings;
use crate::campbell::SpeedRange;
use crate::intervals::MAX_MAP_POINTS;
use crate::intervals::{default_range, IntervalSpec, Monotonicity, DEFAULT_MAP_POINTS};
use crate::model::{GearboxParams, ParamKey};

/// Defaults of the required margin and of the relative tolerance of every end.
const DEFAULT_MARGIN: f64 = 0.05;
const DEFAULT_TOLERANCE: f64 = 1e-6;

/// `[intervals]` for the base gearbox `base`; the speed range, the excitation orders and the
/// critical energy come from `[analysis]` (the base speed alone without a speed range).
pub(super) fn intervals(
    src: &Source,
    raw: Option<&Spanned<RawIntervals>>,
    base: &GearboxParams,
    analysis: &AnalysisSettings,
) -> Result<Option<IntervalSpec>, StudyError> {
    let Some(raw) = raw else { return Ok(None) };
    let r = raw.get_ref();
    let err = |key: &str, message: String| src.err(Some(raw.span()), key, message);
    if r.vary.is_empty() {
        let why = "name at least one key, e.g. vary = [\"mesh1.stiffness\", \"mesh2.stiffness\"]";
        return Err(err("intervals.vary", why.into()));
    }
    let mut keys: Vec<(ParamKey, [f64; 2])> = Vec::new();
    for name in &r.vary {
        let at = |message: String| src.err(Some(name.span()), "intervals.vary", message);
        let key = ParamKey::parse(name.get_ref()).map_err(|e| at(e.to_string()))?;
        if Monotonicity::of(key).is_none() {
            return Err(at(format!("{key}: intervals are found for shaft and mesh stiffnesses and inertias, in which the natural frequencies are monotone")));
        }
        if keys.iter().any(|(k, _)| *k == key) {
            return Err(at(format!("{key} is named twice")));
        }
        if let Some((other, _)) = keys.iter().find(|(k, _)| k.overlaps(key)) {
            return Err(at(format!(
                "{key} overlaps {other} (an alias sets every mesh): one axis of the map would move the other; vary the meshes one by one or the alias alone"
            )));
        }
        keys.push((key, default_range(base, key)));
    }
    for (name, range) in &r.range {
        let key = ParamKey::parse(name).map_err(|e| err("intervals.range", e.to_string()))?;
        let Some(slot) = keys.iter_mut().find(|(k, _)| *k == key) else {
            return Err(err(
                "intervals.range",
                format!("{key} is not among intervals.vary"),
            ));
        };
        let [lo, hi] = *range;
        if !(lo > 0.0 && hi > lo && hi.is_finite()) {
            return Err(err(
                "intervals.range",
                format!(
                    "{key} = [{}, {}] is not an increasing range of positive values",
                    Shown(lo),
                    Shown(hi)
                ),
            ));
        }
        let (min, max) = key.value_key().range();
        if lo < min || hi > max {
            return Err(err(
                "intervals.range",
                format!("{key} = [{lo:e}, {hi:e}] leaves the key's physical range [{min:e}, {max:e}] ({})", key.unit()),
            ));
        }
        slot.1 = *range;
    }
    let margin = r.margin.unwrap_or(DEFAULT_MARGIN);
    if !(0.0..1.0).contains(&margin) {
        return Err(err(
            "intervals.margin",
            format!("{} must be in [0, 1): a relative distance", Shown(margin)),
        ));
    }
    let tolerance = r.tolerance.unwrap_or(DEFAULT_TOLERANCE);
    if !(tolerance > 0.0 && tolerance < 0.1) {
        return Err(err(
            "intervals.tolerance",
            format!("{} must be in (0, 0.1)", Shown(tolerance)),
        ));
    }
    let map_points = r.map_points.unwrap_or(DEFAULT_MAP_POINTS as u64);
    if !(3..=MAX_MAP_POINTS as u64).contains(&map_points) {
        return Err(err(
            "intervals.map_points",
            format!("{map_points} must be 3 to {MAX_MAP_POINTS}"),
        ));
    }
    let speed_range = match analysis.speed_range {
        Some(range) => range,
        None => SpeedRange::at(base.speed_rpm).map_err(|e| err("intervals", e.to_string()))?,
    };
    Ok(Some(IntervalSpec {
        keys,
        speed_range,
        margin,
        orders: analysis.orders,
        critical_energy: analysis.critical_energy,
        tolerance,
        map_points: map_points as usize,
    }))
}
