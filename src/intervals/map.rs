//! The critical margin over two keys at once: sampled on a log grid, with the boundary of
//! the region where the margin holds traced exactly (marching squares whose crossing points
//! are bisected on the modal model to the requested tolerance, not interpolated).

use std::collections::HashMap;

use serde::Serialize;

use super::{base_value, check_key, IntervalError, MAX_BISECTIONS};
use crate::campbell::{critical_margin, excitations, Excitation, ExcitationOrders};
use crate::campbell::{ResonanceMargin, SpeedRange};
use crate::modal;
use crate::model::{GearboxParams, ParamKey};

/// Grid points per axis by default, and the most allowed.
pub const DEFAULT_MAP_POINTS: usize = 41;
pub const MAX_MAP_POINTS: usize = 401;

/// What to map.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MapRequest {
    /// The key on the x axis, then the one on the y axis.
    pub keys: [ParamKey; 2],
    /// Their ranges [min, max], in their units.
    pub ranges: [[f64; 2]; 2],
    /// Grid points per axis, log-spaced (3 to [`MAX_MAP_POINTS`]).
    pub points: usize,
    pub speed_range: SpeedRange,
    /// Required relative margin, 0-1.
    pub margin: f64,
    pub orders: ExcitationOrders,
    /// Mesh strain-energy share from which a mode counts (0: every mode).
    pub critical_energy: f64,
    /// Relative tolerance of every boundary point along its grid line.
    pub tolerance: f64,
}

/// A mode and the excitation order that set the margin somewhere on the map.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize)]
pub struct Limit {
    /// 1-based, ascending frequency (0: no critical mode).
    pub mode: usize,
    pub order: String,
}

/// The map.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MarginMap {
    pub request: MapRequest,
    /// Grid values of the two keys.
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// `margin[j][i]`: the critical margin at (x[i], y[j]); NaN where the design is not
    /// physical.
    pub margin: Vec<Vec<f64>>,
    /// `limit[j][i]`: index into `limits` of what sets the margin there.
    pub limit: Vec<Vec<usize>>,
    pub limits: Vec<Limit>,
    /// The boundary of the region where the margin holds, as segments [[x, y], [x, y]]:
    /// each end lies on a grid line, located there to `tolerance`.
    pub boundary: Vec<[[f64; 2]; 2]>,
    /// The base design and its margin.
    pub base: [f64; 2],
    pub base_margin: ResonanceMargin,
    /// Modal analyses made.
    pub evaluations: usize,
}

/// The margin field: the critical margin of the base gearbox with the two keys set.
struct Field<'a> {
    base: &'a GearboxParams,
    request: &'a MapRequest,
    rays: Vec<Excitation>,
    evaluations: std::cell::Cell<usize>,
}

impl Field<'_> {
    fn at(&self, x: f64, y: f64) -> ResonanceMargin {
        self.evaluations.set(self.evaluations.get() + 1);
        let mut p = self.base.clone();
        p.set(self.request.keys[0], x);
        p.set(self.request.keys[1], y);
        let Some(modes) = p.validate().ok().and_then(|g| modal::analyse(&g).ok()) else {
            return ResonanceMargin::missing();
        };
        let r = self.request;
        critical_margin(&modes, &self.rays, r.speed_range, r.critical_energy)
    }

    /// Whether the margin holds (NaN: it does not).
    fn holds(&self, x: f64, y: f64) -> bool {
        self.at(x, y).margin >= self.request.margin
    }
}

/// `points` log-spaced values over `[lo, hi]`.
fn log_grid([lo, hi]: [f64; 2], points: usize) -> Vec<f64> {
    (0..points)
        .map(|i| lo * (hi / lo).powf(i as f64 / (points - 1) as f64))
        .collect()
}

/// The map of `request` around the gearbox `base`.
pub fn margin_map(base: &GearboxParams, request: &MapRequest) -> Result<MarginMap, IntervalError> {
    for (key, range) in request.keys.iter().zip(&request.ranges) {
        check_key(*key, *range)?;
    }
    if request.keys[0] == request.keys[1] {
        return Err(IntervalError::SameKeys {
            key: request.keys[0].name(),
        });
    }
    if request.keys[0].overlaps(request.keys[1]) {
        return Err(IntervalError::Overlapping {
            keys: [request.keys[0].name(), request.keys[1].name()],
        });
    }
    let gearbox = base.validate().map_err(|e| IntervalError::Model {
        key: request.keys[0].name(),
        value: base_value(base, request.keys[0]),
        reason: e.to_string(),
    })?;
    let field = Field {
        base,
        request,
        rays: excitations(&gearbox, &request.orders),
        evaluations: std::cell::Cell::new(0),
    };
    let points = request.points.clamp(3, MAX_MAP_POINTS);
    let x = log_grid(request.ranges[0], points);
    let y = log_grid(request.ranges[1], points);
    let mut limits: Vec<Limit> = Vec::new();
    let mut index: HashMap<Limit, usize> = HashMap::new();
    let mut margin = vec![vec![f64::NAN; points]; points];
    let mut limit = vec![vec![0; points]; points];
    for (j, &yj) in y.iter().enumerate() {
        for (i, &xi) in x.iter().enumerate() {
            let m = field.at(xi, yj);
            margin[j][i] = m.margin;
            let key = Limit {
                mode: m.mode,
                order: m.order,
            };
            let next = limits.len();
            let k = *index.entry(key.clone()).or_insert(next);
            if k == next {
                limits.push(key);
            }
            limit[j][i] = k;
        }
    }
    let boundary = trace(&field, &x, &y, &margin);
    let base_point = [
        base_value(base, request.keys[0]),
        base_value(base, request.keys[1]),
    ];
    let base_margin = field.at(base_point[0], base_point[1]);
    Ok(MarginMap {
        request: request.clone(),
        evaluations: field.evaluations.get(),
        x,
        y,
        margin,
        limit,
        limits,
        boundary,
        base: base_point,
        base_margin,
    })
}

/// A grid edge: its lower-left node and whether it runs along x (else along y).
type Edge = (usize, usize, bool);

/// Marching squares on "the margin holds" with exact crossing points.
fn trace(field: &Field, x: &[f64], y: &[f64], margin: &[Vec<f64>]) -> Vec<[[f64; 2]; 2]> {
    let required = field.request.margin;
    let holds = |i: usize, j: usize| margin[j][i] >= required;
    let mut crossings: HashMap<Edge, [f64; 2]> = HashMap::new();
    let mut crossing = |edge: Edge| -> [f64; 2] {
        *crossings.entry(edge).or_insert_with(|| {
            let (i, j, along_x) = edge;
            if along_x {
                let at = bisect(|v| field.holds(v, y[j]), x[i], x[i + 1], field);
                [at, y[j]]
            } else {
                let at = bisect(|v| field.holds(x[i], v), y[j], y[j + 1], field);
                [x[i], at]
            }
        })
    };
    let mut segments = Vec::new();
    for j in 0..y.len() - 1 {
        for i in 0..x.len() - 1 {
            let corners = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
            if corners.iter().any(|&(a, b)| margin[b][a].is_nan()) {
                continue;
            }
            let s: Vec<bool> = corners.iter().map(|&(a, b)| holds(a, b)).collect();
            // Edges in order bottom, right, top, left, between corners k and k + 1.
            let edges: [Edge; 4] = [
                (i, j, true),
                (i + 1, j, false),
                (i, j + 1, true),
                (i, j, false),
            ];
            let cut: Vec<usize> = (0..4).filter(|&k| s[k] != s[(k + 1) % 4]).collect();
            match cut.len() {
                2 => segments.push([crossing(edges[cut[0]]), crossing(edges[cut[1]])]),
                4 => {
                    // A saddle: the centre decides which corners connect.
                    let centre = field.holds((x[i] * x[i + 1]).sqrt(), (y[j] * y[j + 1]).sqrt());
                    let pairs = if centre == s[0] {
                        [(0, 1), (2, 3)]
                    } else {
                        [(3, 0), (1, 2)]
                    };
                    for (a, b) in pairs {
                        segments.push([crossing(edges[a]), crossing(edges[b])]);
                    }
                }
                _ => {}
            }
        }
    }
    segments
}

/// Where `holds` changes between `a` and `b` (it differs at the two), by bisection in log
/// space to the request's relative tolerance.
fn bisect(holds: impl Fn(f64) -> bool, mut a: f64, mut b: f64, field: &Field) -> f64 {
    let at_a = holds(a);
    for _ in 0..MAX_BISECTIONS {
        if b / a - 1.0 <= field.request.tolerance {
            break;
        }
        let mid = (a * b).sqrt();
        if holds(mid) == at_a {
            a = mid;
        } else {
            b = mid;
        }
    }
    (a * b).sqrt()
}
