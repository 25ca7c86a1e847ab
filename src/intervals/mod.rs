//! Safe intervals of one design parameter: the values of a stiffness or inertia, the others
//! held, for which every critical mode keeps the requested margin from every excitation
//! (mesh harmonics, and the shaft orders, sidebands and tooth repeat asked for) over the
//! speed range.
//!
//! Exact, not sampled: adding stiffness adds a positive semi-definite term to K, so every
//! natural frequency (in rank order) is non-decreasing in a stiffness, and adding inertia
//! makes every one non-increasing (Rayleigh's theorem of constraint / the min-max
//! characterisation of the eigenvalues). The values where mode j enters or leaves a
//! forbidden band of frequencies are therefore single crossings, found by bisection on the
//! frequency curve to a stated relative tolerance. Whether the mode is critical (its mesh
//! strain-energy share at least the threshold) is then checked along each forbidden piece
//! (sampled, with bisection at each change), since the share is not monotone.

use crate::util::shown::Shown;
use serde::Serialize;

use crate::campbell::{
    critical_margin, excitations, forbidden_band, ExcitationOrders, ResonanceMargin, SpeedRange,
};
use crate::modal::{self, ModalAnalysis};
use crate::model::{GearboxParams, ParamKey};

/// Samples of the mesh strain-energy share along each forbidden piece (the share is
/// smooth; a change of criticality between samples closer than this is not resolved).
const SHARE_SAMPLES: usize = 32;
/// Bisection steps cap (the interval halves each step in log space).
const MAX_BISECTIONS: usize = 200;

pub mod map;

pub use map::{margin_map, Limit, MapRequest, MarginMap, DEFAULT_MAP_POINTS, MAX_MAP_POINTS};

/// How the natural frequencies move with the varied key.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Monotonicity {
    /// A stiffness: every frequency non-decreasing.
    Increasing,
    /// An inertia: every frequency non-increasing.
    Decreasing,
}

impl Monotonicity {
    /// The direction for `key`, or `None` when the frequencies are not monotone in it.
    pub fn of(key: ParamKey) -> Option<Monotonicity> {
        match key {
            ParamKey::ShaftStiffness(_)
            | ParamKey::MeshStiffness(_)
            | ParamKey::MeshStiffnessBoth => Some(Monotonicity::Increasing),
            ParamKey::Inertia(_) => Some(Monotonicity::Decreasing),
            _ => None,
        }
    }
}

/// What to find the intervals of.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IntervalRequest {
    pub key: ParamKey,
    /// Values searched, [min, max] in the key's unit.
    pub range: [f64; 2],
    pub speed_range: SpeedRange,
    /// Required relative margin between a natural frequency and an excitation, 0-1.
    pub margin: f64,
    /// The excitations (mesh harmonics, shaft orders, sidebands, tooth repeat).
    pub orders: ExcitationOrders,
    /// Mesh strain-energy share from which a mode counts (0: every mode).
    pub critical_energy: f64,
    /// Relative tolerance of every interval end (on the key's value).
    pub tolerance: f64,
}

/// Values of the key where one mode sits in one excitation's forbidden band.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ForbiddenInterval {
    pub from: f64,
    pub to: f64,
    /// The mode (1-based, ascending frequency) and the excitation that forbid it.
    pub mode: usize,
    pub order: String,
}

/// The answer for one key.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KeyIntervals {
    pub request: IntervalRequest,
    pub monotonicity: Monotonicity,
    /// The base design's value of the key and its critical margin.
    pub base_value: f64,
    pub base_margin: ResonanceMargin,
    /// Disjoint, ascending intervals of the key where the margin holds.
    pub safe: Vec<[f64; 2]>,
    /// Every (mode, excitation) piece, ascending by start; they may overlap.
    pub forbidden: Vec<ForbiddenInterval>,
}

/// Why the intervals could not be found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IntervalError {
    #[error("{key}: the natural frequencies are not monotone in this key; intervals are found for shaft and mesh stiffnesses and inertias")]
    NotMonotone { key: String },
    #[error("{key}: the range {}:{} is not an increasing range of positive values", Shown(*min), Shown(*max))]
    BadRange { key: String, min: f64, max: f64 },
    #[error("{key} is given twice: a margin map needs two different keys")]
    SameKeys { key: String },
    #[error("{} and {} overlap (an alias sets every mesh, its own mesh among them): one axis of the map would move the other; vary the meshes one by one (mesh1.stiffness,mesh2.stiffness) or the alias alone", keys[0], keys[1])]
    Overlapping { keys: [String; 2] },
    #[error("{key} = {}: {reason}", Shown(*value))]
    Model {
        key: String,
        value: f64,
        reason: String,
    },
}

/// The modal model at `key = value`.
fn modes_at(
    base: &GearboxParams,
    key: ParamKey,
    value: f64,
) -> Result<ModalAnalysis, IntervalError> {
    let mut p = base.clone();
    p.set(key, value);
    let fail = |reason: String| IntervalError::Model {
        key: key.name(),
        value,
        reason,
    };
    let g = p.validate().map_err(|e| fail(e.to_string()))?;
    modal::analyse(&g).map_err(|e| fail(e.to_string()))
}

/// The base value of `key` (an alias reads its first target).
fn base_value(base: &GearboxParams, key: ParamKey) -> f64 {
    let target = key.targets().first().copied().unwrap_or(key);
    target
        .get(base)
        .expect("a stiffness or inertia key has a value")
}

/// How the frequencies move with `key`, when it is a key intervals are found for and `range`
/// is an increasing range of positive values.
fn check_key(key: ParamKey, [lo, hi]: [f64; 2]) -> Result<Monotonicity, IntervalError> {
    let monotonicity =
        Monotonicity::of(key).ok_or_else(|| IntervalError::NotMonotone { key: key.name() })?;
    if !(lo > 0.0 && hi > lo && hi.is_finite()) {
        return Err(IntervalError::BadRange {
            key: key.name(),
            min: lo,
            max: hi,
        });
    }
    Ok(monotonicity)
}

/// The safe and forbidden intervals of `request.key` for the gearbox `base`.
pub fn intervals(
    base: &GearboxParams,
    request: &IntervalRequest,
) -> Result<KeyIntervals, IntervalError> {
    let key = request.key;
    let monotonicity = check_key(key, request.range)?;
    let [lo, hi] = request.range;
    let gearbox = base.validate().map_err(|e| IntervalError::Model {
        key: key.name(),
        value: base_value(base, key),
        reason: e.to_string(),
    })?;
    let rays = excitations(&gearbox, &request.orders);
    let bands: Vec<(String, f64, f64)> = rays
        .iter()
        .map(|e| {
            let [lo, hi] = forbidden_band(e, request.speed_range, request.margin);
            (e.order.clone(), lo, hi)
        })
        .collect();
    let frequency = |v: f64, j: usize| -> Result<f64, IntervalError> {
        Ok(modes_at(base, key, v)?.modes[j].natural_frequency_hz)
    };
    let mut forbidden = Vec::new();
    for j in 0..modal::MODE_COUNT {
        for (order, f_lo, f_hi) in &bands {
            // Where f_j is inside (f_lo, f_hi): one interval of the key, by monotonicity.
            let at = |target: f64| {
                let f = |v| frequency(v, j);
                crossing(f, target, [lo, hi], monotonicity, request.tolerance)
            };
            let (enter, leave) = (at(*f_lo)?, at(*f_hi)?);
            let (a, b) = match monotonicity {
                Monotonicity::Increasing => (enter, leave),
                Monotonicity::Decreasing => (leave, enter),
            };
            if b <= a {
                continue;
            }
            for [from, to] in critical_pieces(base, key, j, [a, b], request)? {
                forbidden.push(ForbiddenInterval {
                    from,
                    to,
                    mode: j + 1,
                    order: order.clone(),
                });
            }
        }
    }
    forbidden.sort_by(|x, y| x.from.total_cmp(&y.from));
    let safe = complement(&forbidden, [lo, hi]);
    let value = base_value(base, key);
    let base_modes = modal::analyse(&gearbox).map_err(|e| IntervalError::Model {
        key: key.name(),
        value,
        reason: e.to_string(),
    })?;
    let base_margin = critical_margin(
        &base_modes,
        &rays,
        request.speed_range,
        request.critical_energy,
    );
    Ok(KeyIntervals {
        request: request.clone(),
        monotonicity,
        base_value: value,
        base_margin,
        safe,
        forbidden,
    })
}

/// The key value in `[lo, hi]` where the monotone `f(v)` crosses `target`, by bisection in
/// log(v) to relative `tolerance`; an end of the range when the crossing lies beyond it.
fn crossing(
    f: impl Fn(f64) -> Result<f64, IntervalError>,
    target: f64,
    [lo, hi]: [f64; 2],
    monotonicity: Monotonicity,
    tolerance: f64,
) -> Result<f64, IntervalError> {
    // Oriented so that g rises with v: g(v) = f(v) - target (or its negative).
    let sign = match monotonicity {
        Monotonicity::Increasing => 1.0,
        Monotonicity::Decreasing => -1.0,
    };
    let g = |v: f64| -> Result<f64, IntervalError> { Ok(sign * (f(v)? - target)) };
    if g(lo)? >= 0.0 {
        return Ok(lo);
    }
    if g(hi)? <= 0.0 {
        return Ok(hi);
    }
    let (mut a, mut b) = (lo, hi);
    for _ in 0..MAX_BISECTIONS {
        if b / a - 1.0 <= tolerance {
            break;
        }
        let mid = (a * b).sqrt();
        if g(mid)? < 0.0 {
            a = mid;
        } else {
            b = mid;
        }
    }
    Ok((a * b).sqrt())
}

/// The parts of `[a, b]` where mode `j` is critical (mesh share at least the threshold).
fn critical_pieces(
    base: &GearboxParams,
    key: ParamKey,
    j: usize,
    [a, b]: [f64; 2],
    r: &IntervalRequest,
) -> Result<Vec<[f64; 2]>, IntervalError> {
    let excess = |v: f64| -> Result<f64, IntervalError> {
        Ok(modes_at(base, key, v)?.modes[j].strain_energy.mesh_total() - r.critical_energy)
    };
    let points: Vec<f64> = (0..=SHARE_SAMPLES)
        .map(|i| a * (b / a).powf(i as f64 / SHARE_SAMPLES as f64))
        .collect();
    let values: Vec<f64> = points
        .iter()
        .map(|&v| excess(v))
        .collect::<Result<_, _>>()?;
    let mut pieces = Vec::new();
    let mut start = (values[0] >= 0.0).then_some(a);
    for i in 1..points.len() {
        let (was, is) = (values[i - 1] >= 0.0, values[i] >= 0.0);
        if was == is {
            continue;
        }
        let at = bisect_sign(&excess, points[i - 1], points[i], r.tolerance)?;
        if is {
            start = Some(at);
        } else if let Some(s) = start.take() {
            pieces.push([s, at]);
        }
    }
    if let Some(s) = start {
        pieces.push([s, b]);
    }
    Ok(pieces)
}

/// A sign change of `f` between `a` and `b` (signs differ there), by bisection in log space.
fn bisect_sign(
    f: &impl Fn(f64) -> Result<f64, IntervalError>,
    mut a: f64,
    mut b: f64,
    tolerance: f64,
) -> Result<f64, IntervalError> {
    let positive_at_a = f(a)? >= 0.0;
    for _ in 0..MAX_BISECTIONS {
        if b / a - 1.0 <= tolerance {
            break;
        }
        let mid = (a * b).sqrt();
        if (f(mid)? >= 0.0) == positive_at_a {
            a = mid;
        } else {
            b = mid;
        }
    }
    Ok((a * b).sqrt())
}

/// `[lo, hi]` less the union of the pieces (sorted by start).
fn complement(pieces: &[ForbiddenInterval], [lo, hi]: [f64; 2]) -> Vec<[f64; 2]> {
    let mut safe = Vec::new();
    let mut cursor = lo;
    for p in pieces {
        if p.from > cursor {
            safe.push([cursor, p.from.min(hi)]);
        }
        cursor = cursor.max(p.to);
    }
    if cursor < hi {
        safe.push([cursor, hi]);
    }
    safe
}

/// The default search range of a key: this factor below and above its base value.
pub const DEFAULT_SPAN: f64 = 4.0;
/// Default required relative margin between a natural frequency and an excitation.
pub const DEFAULT_MARGIN: f64 = 0.05;
/// Default relative tolerance of every interval end and map boundary point.
pub const DEFAULT_TOLERANCE: f64 = 1e-6;

/// The default search range of `key` around `base`: base / [`DEFAULT_SPAN`] to base x it.
pub fn default_range(base: &GearboxParams, key: ParamKey) -> [f64; 2] {
    let v = base_value(base, key);
    [v / DEFAULT_SPAN, v * DEFAULT_SPAN]
}

/// A whole question: the intervals of one or more keys, each with the others held, and for
/// exactly two keys the margin map over the pair. Made by `gearsweep intervals` or a study's
/// `[intervals]` section.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IntervalSpec {
    /// The keys and their searched ranges, in their units.
    pub keys: Vec<(ParamKey, [f64; 2])>,
    pub speed_range: SpeedRange,
    /// Required relative margin, 0-1.
    pub margin: f64,
    pub orders: ExcitationOrders,
    /// Mesh strain-energy share from which a mode counts (0: every mode).
    pub critical_energy: f64,
    /// Relative tolerance of every interval end and boundary point.
    pub tolerance: f64,
    /// Grid points per axis of the two-key map.
    pub map_points: usize,
}

/// The answer to an [`IntervalSpec`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IntervalAnswer {
    pub intervals: Vec<KeyIntervals>,
    /// The margin map, for exactly two keys.
    pub map: Option<MarginMap>,
}

/// Answers `spec` for the gearbox `base`.
pub fn answer(base: &GearboxParams, spec: &IntervalSpec) -> Result<IntervalAnswer, IntervalError> {
    let intervals = spec
        .keys
        .iter()
        .map(|&(key, range)| {
            let request = IntervalRequest {
                key,
                range,
                speed_range: spec.speed_range,
                margin: spec.margin,
                orders: spec.orders,
                critical_energy: spec.critical_energy,
                tolerance: spec.tolerance,
            };
            self::intervals(base, &request)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let map = match spec.keys.as_slice() {
        [(kx, rx), (ky, ry)] => Some(margin_map(
            base,
            &MapRequest {
                keys: [*kx, *ky],
                ranges: [*rx, *ry],
                points: spec.map_points,
                speed_range: spec.speed_range,
                margin: spec.margin,
                orders: spec.orders,
                critical_energy: spec.critical_energy,
                tolerance: spec.tolerance,
            },
        )?),
        _ => None,
    };
    Ok(IntervalAnswer { intervals, map })
}
