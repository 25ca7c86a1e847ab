//! The safe intervals of stiffnesses and inertias, one key at a time, and the margin map of
//! two: the request checked, intervals.json and margin_map.png, and a study's base answer.

use crate::util::shown::Shown;
use std::path::Path;

use serde_json::json;

use crate::chart::margin_map::plot_margin_map;
use crate::chart::save;
use crate::dataset::shard::Shard;
use crate::dataset::{OutputFolder, OutputKind, Staging};
use crate::intervals::{answer, default_range, IntervalAnswer, IntervalSpec, MAX_MAP_POINTS};
use crate::model::{GearboxParams, ParamKey};
use crate::study::Study;

use super::{check_share, CommandError, RangeFault};

/// The subfolder of a study's dataset that holds the base design's intervals.
pub const STUDY_FOLDER: &str = "intervals";

/// The keys to vary, each with its range: the one in `given`, else the key's default about
/// the design `params` ([`default_range`]). A range for a key that is not varied, or a second
/// range for one key, is refused.
pub fn varied_keys(
    params: &GearboxParams,
    keys: &[ParamKey],
    given: &[(ParamKey, [f64; 2])],
) -> Result<Vec<(ParamKey, [f64; 2])>, CommandError> {
    for (i, (key, _)) in given.iter().enumerate() {
        let why = if !keys.contains(key) {
            RangeFault::NotVaried
        } else if given[..i].iter().any(|(k, _)| k == key) {
            RangeFault::Twice
        } else {
            continue;
        };
        return Err(CommandError::Range { key: *key, why });
    }
    Ok(keys
        .iter()
        .map(|&key| {
            let range = given.iter().find(|(k, _)| *k == key).map(|(_, r)| *r);
            (key, range.unwrap_or_else(|| default_range(params, key)))
        })
        .collect())
}

/// Checks the settings of `spec` that [`answer`] takes as given.
pub fn check(spec: &IntervalSpec) -> Result<(), CommandError> {
    if !(spec.margin >= 0.0 && spec.margin < 1.0) {
        return Err(CommandError::option(
            "margin",
            format!("{} must be in [0, 1)", Shown(spec.margin)),
        ));
    }
    check_share("critical_energy", spec.critical_energy)?;
    if !(3..=MAX_MAP_POINTS).contains(&spec.map_points) {
        return Err(CommandError::option(
            "map_points",
            format!("{} must be 3 to {MAX_MAP_POINTS}", spec.map_points),
        ));
    }
    if !(spec.tolerance > 0.0 && spec.tolerance < 0.1) {
        return Err(CommandError::option(
            "tolerance",
            format!("{} must be in (0, 0.1)", Shown(spec.tolerance)),
        ));
    }
    Ok(())
}

/// The answer as the JSON `intervals --json` prints; `design` names the gearbox.
pub fn to_json(design: &str, found: &IntervalAnswer) -> serde_json::Value {
    json!({
        "design": design,
        "intervals": found.intervals,
        "map": found.map,
    })
}

/// Writes intervals.json (and margin_map.png for a map) into `folder`, in place of its
/// earlier answer.
pub fn write(
    folder: &OutputFolder,
    design: &str,
    found: &IntervalAnswer,
) -> Result<(), CommandError> {
    folder.replace_whole(|out| write_set(out, design, found))
}

/// The set [`write`] swaps in.
fn write_set(out: &Staging, design: &str, found: &IntervalAnswer) -> Result<(), CommandError> {
    let body = serde_json::to_string_pretty(&to_json(design, found)).expect("serialisable");
    out.write("intervals.json", body.as_bytes())?;
    let Some(map) = &found.map else {
        return Ok(());
    };
    let r = &map.request;
    let title = format!(
        "Critical resonance margin over {} and {}, {design}",
        r.keys[0].name(),
        r.keys[1].name()
    );
    let foot = format!(
        "gearsweep intervals; white: margin at least {:.1} % over {:.0}-{:.0} rpm from {}; shaded: forbidden, by the mode ~ order that forbids it\nmodes with at least {:.0} % of their strain energy in the meshes; {} x {} log grid; black: the boundary, each point bisected to {:.0e} on its grid line; {} modal analyses",
        100.0 * r.margin,
        r.speed_range.min_rpm,
        r.speed_range.max_rpm,
        r.orders.describe(),
        100.0 * r.critical_energy,
        map.x.len(),
        map.y.len(),
        r.tolerance,
        map.evaluations
    );
    save(&out.path("margin_map.png"), |tmp| {
        plot_margin_map(tmp, map, &title, &foot)
    })?;
    Ok(())
}

/// A study's `[intervals]` answer for its base design, written into `root`/intervals by the
/// study's first shard (it is one answer per study); the folder written, if any.
pub(crate) fn write_study_intervals(
    study: &Study,
    root: &Path,
    shard: Option<Shard>,
) -> Result<Option<std::path::PathBuf>, CommandError> {
    let (Some(spec), None | Some(Shard { index: 0, .. })) = (&study.intervals, shard) else {
        return Ok(None);
    };
    let found = answer(&study.base, spec).map_err(CommandError::StudyIntervals)?;
    let design = format!("study '{}', base design", study.name);
    let dir = root.join(STUDY_FOLDER);
    let folder = OutputFolder::claim(&dir, OutputKind::Intervals, "--out")?;
    write(&folder, &design, &found)?;
    Ok(Some(dir))
}
