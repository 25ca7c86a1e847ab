//! The one-gearbox commands besides `simulate`: `keys`, `modes`, `intervals`, `response`.
//! Defaults are the library's (those of the command line's flags); `None` means the default.

use pyo3::prelude::*;
use pyo3::types::PyDict;

use gearsweep::campbell::{ExcitationOrders, SpeedRange, DEFAULT_MESH_HARMONICS};
use gearsweep::command::modes::{self as modes_cmd, ModesRequest};
use gearsweep::command::response::{self as response_cmd, ResponseRequest};
use gearsweep::command::{default_speed_range, intervals as intervals_cmd};
use gearsweep::intervals::{self as safe, IntervalSpec};
use gearsweep::model::{GearboxParams, ParamKey};
use gearsweep::study::DEFAULT_CRITICAL_ENERGY;

use crate::convert::to_python;
use crate::error::{bad, library};
use crate::gearbox::{params, Count, Pair, Real};
use crate::interrupt::interruptible;

/// Every parameter key: name, unit, the seed's value, its valid range and what it means.
#[pyfunction]
pub fn keys(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    to_python(py, &gearsweep::command::keys::keys())
}

/// `speed_range=(min, max)`, or the default multiples of the nominal speed.
fn speed_range(given: Option<Pair>, p: &GearboxParams, default: [f64; 2]) -> PyResult<SpeedRange> {
    match given {
        Some(Pair(lo, hi)) => {
            SpeedRange::new(lo, hi).map_err(|e| bad(format!("speed_range=: {e}")))
        }
        None => default_speed_range(p.speed_rpm, default).map_err(library),
    }
}

/// Mesh harmonics 1..`harmonics` of both meshes as the excitations.
fn orders(harmonics: Option<Count>) -> PyResult<ExcitationOrders> {
    ExcitationOrders::mesh(harmonics.map_or(DEFAULT_MESH_HARMONICS, Count::u32))
        .checked()
        .map_err(|e| bad(format!("harmonics=: {e}")))
}

/// Modes, Campbell crossings, the critical margin and a Floquet scan: `modes --json`.
#[pyfunction]
#[pyo3(signature = (preset="seed", set=None, speed_range=None, critical_energy=None, harmonics=None, stability_points=None, **models))]
#[allow(clippy::too_many_arguments)]
pub fn modes<'py>(
    py: Python<'py>,
    preset: &str,
    set: Option<&Bound<'py, PyDict>>,
    speed_range: Option<Pair>,
    critical_energy: Option<Real>,
    harmonics: Option<Count>,
    stability_points: Option<Count>,
    models: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let (_, p) = params(preset, set, models, "modes")?;
    let request = ModesRequest {
        range: self::speed_range(speed_range, &p, modes_cmd::DEFAULT_RANGE)?,
        orders: orders(harmonics)?,
        critical_energy: critical_energy.map_or(DEFAULT_CRITICAL_ENERGY, |r| r.0),
        stability_points: stability_points
            .map_or(modes_cmd::DEFAULT_STABILITY_POINTS, Count::usize),
    };
    let answer = interruptible(py, || modes_cmd::modes(&p, &request))?.map_err(library)?;
    to_python(py, &answer.to_json())
}

/// The safe intervals of the keys in `vary`: `intervals --json`.
#[pyfunction]
#[pyo3(signature = (vary, preset="seed", set=None, speed_range=None, harmonics=None, margin=None, critical_energy=None, tolerance=None, ranges=None, map_points=None, **models))]
#[allow(clippy::too_many_arguments)]
pub fn intervals<'py>(
    py: Python<'py>,
    vary: &Bound<'py, PyAny>,
    preset: &str,
    set: Option<&Bound<'py, PyDict>>,
    speed_range: Option<Pair>,
    harmonics: Option<Count>,
    margin: Option<Real>,
    critical_energy: Option<Real>,
    tolerance: Option<Real>,
    ranges: Option<std::collections::HashMap<String, Pair>>,
    map_points: Option<Count>,
    models: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let (preset, p) = params(preset, set, models, "intervals")?;
    // "a,b" as the command line's --vary, or a list of keys.
    let vary: Vec<String> = match vary.extract::<String>() {
        Ok(text) => text.split(',').map(|k| k.trim().to_string()).collect(),
        Err(_) => vary.extract().map_err(|_| {
            bad("vary=: give the keys as a list of names, e.g. [\"shaft1.stiffness\"]")
        })?,
    };
    let keys = vary
        .iter()
        .map(|k| ParamKey::parse(k).map_err(|e| bad(format!("vary=: {e}"))))
        .collect::<PyResult<Vec<_>>>()?;
    if keys.is_empty() {
        return Err(bad(
            "vary=: give at least one key, e.g. [\"shaft1.stiffness\"] (gearsweep.keys() lists them)",
        ));
    }
    let ranges = ranges
        .unwrap_or_default()
        .iter()
        .map(|(name, &Pair(lo, hi))| {
            let key = ParamKey::parse(name).map_err(|e| bad(format!("ranges[\"{name}\"]: {e}")))?;
            Ok((key, [lo, hi]))
        })
        .collect::<PyResult<Vec<_>>>()?;
    let spec = IntervalSpec {
        keys: intervals_cmd::varied_keys(&p, &keys, &ranges).map_err(library)?,
        speed_range: self::speed_range(speed_range, &p, modes_cmd::DEFAULT_RANGE)?,
        margin: margin.map_or(safe::DEFAULT_MARGIN, |r| r.0),
        orders: orders(harmonics)?,
        critical_energy: critical_energy.map_or(DEFAULT_CRITICAL_ENERGY, |r| r.0),
        tolerance: tolerance.map_or(safe::DEFAULT_TOLERANCE, |r| r.0),
        map_points: map_points.map_or(safe::DEFAULT_MAP_POINTS, Count::usize),
    };
    intervals_cmd::check(&spec).map_err(library)?;
    let found = interruptible(py, || safe::answer(&p, &spec))?.map_err(|e| bad(e.to_string()))?;
    to_python(
        py,
        &intervals_cmd::to_json(&format!("preset {preset}"), &found),
    )
}

/// The speed response: every branch, its bifurcations and the sweeps (`response --json`).
#[pyfunction]
#[pyo3(signature = (preset="seed", set=None, speed_range=None, points=None, sweep_time=None, max_period=None, search_points=None, **models))]
#[allow(clippy::too_many_arguments)]
pub fn response<'py>(
    py: Python<'py>,
    preset: &str,
    set: Option<&Bound<'py, PyDict>>,
    speed_range: Option<Pair>,
    points: Option<Count>,
    sweep_time: Option<Real>,
    max_period: Option<Count>,
    search_points: Option<Count>,
    models: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let (_, p) = params(preset, set, models, "response")?;
    let gearbox = p.validate().map_err(|e| bad(e.to_string()))?;
    let request = ResponseRequest {
        range: self::speed_range(speed_range, &p, response_cmd::DEFAULT_RANGE)?,
        points: points.map_or(response_cmd::DEFAULT_POINTS, Count::usize),
        sweep_time_s: sweep_time.map_or(response_cmd::DEFAULT_SWEEP_TIME, |r| r.0),
        max_period: max_period.map_or(response_cmd::DEFAULT_MAX_PERIOD, Count::usize),
        search_points: search_points.map_or(response_cmd::DEFAULT_SEARCH_POINTS, Count::usize),
    };
    request.validate().map_err(library)?;
    let found =
        interruptible(py, || response_cmd::response(&gearbox, &request))?.map_err(library)?;
    to_python(py, &found)
}
