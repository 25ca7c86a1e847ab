//! Minimising a convex surrogate over the resonance-free design set.
//!
//! "Every critical natural frequency at least a margin from every excitation" is a union of
//! pieces: each critical mode sits in one of the resonance-free frequency bands
//! ([`crate::campbell::resonance_free_bands`]); a mode that is not critical is free.
//! Fixing a band for every critical mode makes the set
//! (nearly) convex, since the natural frequencies vary smoothly and monotonically with
//! stiffness. Each such piece is solved by sequential linear constraints: the frequencies are
//! linearised at the iterate (exact modal analysis, central differences), the convex QP is
//! solved inside a trust region with Clarabel, and the step is accepted only when the exact
//! frequencies confirm it. The pieces' minima are the ranked candidates.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::qp::QuadraticProgram;
use super::surrogate::Quadratic;

/// Most band assignments examined; beyond it the study should narrow its ranges.
pub const MAX_BAND_COMBINATIONS: usize = 4096;
/// Iteration cap of one piece's sequential solve.
pub const SLP_MAX_ITERATIONS: usize = 40;
/// Central-difference step of the frequency Jacobian, scaled units.
const JACOBIAN_STEP: f64 = 1e-5;
/// The iteration ends when the step (infinity norm, scaled units) is below this.
const STEP_TOLERANCE: f64 = 1e-8;
/// The "band" of a mode the resonance constraint does not hold: every frequency.
const FREE: [f64; 2] = [0.0, f64::INFINITY];
/// Band edges are tightened by this relative amount in the linearised problem, so that the
/// exact frequencies of its solution sit inside the band.
const BAND_INSET: f64 = 1e-7;
/// Most design variables whose box corners are enumerated to bound the frequency ranges.
pub const MAX_CORNER_DIM: usize = 10;

/// The natural frequencies (ascending, Hz) at a scaled design point, or None where the
/// design is not physical or its modal analysis fails.
pub type FrequencyModel<'a> = dyn Fn(&[f64]) -> Option<Vec<f64>> + 'a;

/// One convex piece's problem.
pub struct Piece<'a> {
    pub surrogate: &'a Quadratic,
    /// The search box, scaled units.
    pub lower: &'a [f64],
    pub upper: &'a [f64],
    /// Linear rows a . u <= b.
    pub linear: &'a [(Vec<f64>, f64)],
    /// Frequency interval [lo, hi] of each mode, Hz.
    pub bands: Vec<[f64; 2]>,
}

/// A local minimum of the surrogate in one piece, checked with exact frequencies.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Candidate {
    pub u: Vec<f64>,
    pub predicted: f64,
    /// Band index of each mode (`None`: not critical, free).
    pub band_of_mode: Vec<Option<usize>>,
    pub natural_hz: Vec<f64>,
    pub iterations: usize,
}

/// Relative violation of the bands by the frequencies f (0: inside every band).
fn violation(f: &[f64], bands: &[[f64; 2]]) -> f64 {
    f.iter()
        .zip(bands)
        .map(|(v, [lo, hi])| ((lo - v).max(v - hi)).max(0.0) / v.abs().max(1.0))
        .sum()
}

/// Minimises the surrogate in one piece from `start`; None when no point of the piece is found.
pub(crate) fn solve_piece(
    piece: &Piece,
    start: &[f64],
    freq: &FrequencyModel,
) -> Option<Candidate> {
    let mut u = start.to_vec();
    let mut f = freq(&u)?;
    let mut viol = violation(&f, &piece.bands);
    let mut obj = piece.surrogate.eval(&u);
    let width = piece
        .upper
        .iter()
        .zip(piece.lower)
        .map(|(hi, lo)| hi - lo)
        .fold(0.0, f64::max);
    let mut radius = width;
    let h = piece.surrogate.hessian_matrix();
    let g = DVector::from_vec(piece.surrogate.gradient.clone());
    let mut iterations = 0;
    while iterations < SLP_MAX_ITERATIONS && radius > STEP_TOLERANCE {
        iterations += 1;
        let jac = frequency_jacobian(&u, &f, piece, freq)?;
        let mut qp = QuadraticProgram::new(h.clone(), g.clone());
        for (j, x) in u.iter().enumerate() {
            qp.bound(
                j,
                piece.lower[j].max(x - radius),
                piece.upper[j].min(x + radius),
            );
        }
        for (row, b) in piece.linear {
            qp.push_le(row, *b);
        }
        for (m, [lo, hi]) in piece.bands.iter().enumerate() {
            if *lo <= 0.0 && hi.is_infinite() {
                continue;
            }
            // lo <= f_m + J_m (x - u) <= hi, edges inset.
            let row: Vec<f64> = jac.row(m).iter().copied().collect();
            let ju: f64 = row.iter().zip(&u).map(|(a, b)| a * b).sum();
            qp.push_le(&row, hi * (1.0 - BAND_INSET) - f[m] + ju);
            let neg: Vec<f64> = row.iter().map(|a| -a).collect();
            qp.push_le(&neg, -(lo * (1.0 + BAND_INSET)) + f[m] - ju);
        }
        let Ok(sol) = qp.solve() else {
            if radius < width {
                // The linearisation may only be infeasible nearby: widen once, then give up.
                radius = width;
                continue;
            }
            break;
        };
        let step = sol
            .x
            .iter()
            .zip(&u)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let Some(f_new) = freq(&sol.x) else {
            radius = 0.5 * step;
            continue;
        };
        let viol_new = violation(&f_new, &piece.bands);
        let obj_new = piece.surrogate.eval(&sol.x);
        let better = if viol > 0.0 {
            viol_new < viol
        } else {
            viol_new == 0.0 && obj_new <= obj + 1e-12 * obj.abs().max(1.0)
        };
        if better {
            u = sol.x;
            f = f_new;
            viol = viol_new;
            obj = obj_new;
            if step < STEP_TOLERANCE {
                break;
            }
            radius = radius.max(2.0 * step).min(width);
        } else {
            radius = 0.5 * step;
        }
    }
    (viol == 0.0).then(|| Candidate {
        predicted: obj,
        u,
        band_of_mode: Vec::new(),
        natural_hz: f,
        iterations,
    })
}

fn frequency_jacobian(
    u: &[f64],
    f: &[f64],
    piece: &Piece,
    freq: &FrequencyModel,
) -> Option<DMatrix<f64>> {
    let d = u.len();
    let mut jac = DMatrix::zeros(f.len(), d);
    for j in 0..d {
        // One-sided at a box face, central inside.
        let up = (u[j] + JACOBIAN_STEP).min(piece.upper[j].max(u[j]));
        let down = (u[j] - JACOBIAN_STEP).max(piece.lower[j].min(u[j]));
        let mut a = u.to_vec();
        a[j] = up;
        let mut b = u.to_vec();
        b[j] = down;
        let fa = freq(&a)?;
        let fb = freq(&b)?;
        for m in 0..f.len() {
            jac[(m, j)] = (fa[m] - fb[m]) / (up - down);
        }
    }
    Some(jac)
}

/// Range of each mode's frequency over the box: the extremes over its corners and centre
/// (exact for stiffness and inertia variables, on which frequencies are monotone).
pub(crate) fn frequency_ranges(
    lower: &[f64],
    upper: &[f64],
    freq: &FrequencyModel,
) -> Option<Vec<[f64; 2]>> {
    let d = lower.len();
    let centre: Vec<f64> = (0..d).map(|j| 0.5 * (lower[j] + upper[j])).collect();
    let f0 = freq(&centre)?;
    let mut ranges: Vec<[f64; 2]> = f0.iter().map(|v| [*v, *v]).collect();
    if d <= MAX_CORNER_DIM {
        for mask in 0..(1usize << d) {
            let corner: Vec<f64> = (0..d)
                .map(|j| {
                    if mask >> j & 1 == 1 {
                        upper[j]
                    } else {
                        lower[j]
                    }
                })
                .collect();
            if let Some(f) = freq(&corner) {
                for (r, v) in ranges.iter_mut().zip(f) {
                    r[0] = r[0].min(v);
                    r[1] = r[1].max(v);
                }
            }
        }
    }
    Some(ranges)
}

/// Band assignments: for each critical mode a band its range reaches, non-decreasing with
/// mode order among the critical modes (frequencies are ascending and bands disjoint);
/// `None` for a mode that is not critical. None when there are more than
/// [`MAX_BAND_COMBINATIONS`].
pub(crate) fn band_assignments(
    ranges: &[[f64; 2]],
    bands: &[[f64; 2]],
    critical: &[bool],
) -> Option<Vec<Vec<Option<usize>>>> {
    let reachable: Vec<Vec<Option<usize>>> = ranges
        .iter()
        .enumerate()
        .map(|(m, [lo, hi])| {
            if !critical.get(m).copied().unwrap_or(true) {
                return vec![None];
            }
            (0..bands.len())
                .filter(|&b| bands[b][1] >= *lo && bands[b][0] <= *hi)
                .map(Some)
                .collect()
        })
        .collect();
    let mut out = Vec::new();
    let mut current = Vec::new();
    fn walk(
        m: usize,
        reachable: &[Vec<Option<usize>>],
        current: &mut Vec<Option<usize>>,
        out: &mut Vec<Vec<Option<usize>>>,
    ) -> bool {
        if m == reachable.len() {
            out.push(current.clone());
            return out.len() <= MAX_BAND_COMBINATIONS;
        }
        let last = current.iter().rev().find_map(|b| *b);
        for &b in &reachable[m] {
            if b.zip(last).is_some_and(|(b, prev)| b < prev) {
                continue;
            }
            current.push(b);
            let ok = walk(m + 1, reachable, current, out);
            current.pop();
            if !ok {
                return false;
            }
        }
        true
    }
    walk(0, &reachable, &mut current, &mut out).then_some(out)
}

/// What a search found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SearchOutcome {
    /// Candidates by predicted value, best first, one per piece that has a point.
    pub candidates: Vec<Candidate>,
    /// Band assignments examined.
    pub pieces: usize,
}

/// Why a search cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SearchError {
    #[error("the design at the centre of the search box has no modal analysis; check the variable ranges")]
    NoFrequencies,
    #[error("more than {MAX_BAND_COMBINATIONS} band assignments: narrow the design ranges or the speed range")]
    TooManyPieces,
}

/// The resonance-free set a search keeps to.
pub struct ResonanceFree<'a> {
    /// Resonance-free frequency bands, Hz, ascending.
    pub bands: &'a [[f64; 2]],
    /// Whether each mode (ascending) must sit in a band; a mode beyond the list must.
    pub critical: &'a [bool],
}

/// Minimises `surrogate` over the box, the linear rows and the resonance-free set, one piece
/// per band assignment; `starts` are design points to begin from (the best of them inside a
/// piece is used, else the box centre).
pub fn search(
    surrogate: &Quadratic,
    lower: &[f64],
    upper: &[f64],
    linear: &[(Vec<f64>, f64)],
    free: &ResonanceFree,
    starts: &[Vec<f64>],
    freq: &FrequencyModel,
) -> Result<SearchOutcome, SearchError> {
    let ranges = frequency_ranges(lower, upper, freq).ok_or(SearchError::NoFrequencies)?;
    let assignments =
        band_assignments(&ranges, free.bands, free.critical).ok_or(SearchError::TooManyPieces)?;
    let centre: Vec<f64> = (0..lower.len())
        .map(|j| 0.5 * (lower[j] + upper[j]))
        .collect();
    let start_freqs: Vec<(Vec<f64>, Vec<f64>)> = starts
        .iter()
        .filter_map(|s| freq(s).map(|f| (s.clone(), f)))
        .collect();
    let mut candidates = Vec::new();
    for assignment in &assignments {
        let piece = Piece {
            surrogate,
            lower,
            upper,
            linear,
            bands: assignment
                .iter()
                .map(|b| b.map_or(FREE, |b| free.bands[b]))
                .collect(),
        };
        // Begin inside the piece when a known point is there (lowest surrogate first).
        let start = start_freqs
            .iter()
            .filter(|(_, f)| violation(f, &piece.bands) == 0.0)
            .min_by(|a, b| surrogate.eval(&a.0).total_cmp(&surrogate.eval(&b.0)))
            .map_or(centre.clone(), |(s, _)| s.clone());
        if let Some(mut c) = solve_piece(&piece, &start, freq) {
            c.band_of_mode = assignment.clone();
            candidates.push(c);
        }
    }
    candidates.sort_by(|a, b| a.predicted.total_cmp(&b.predicted));
    Ok(SearchOutcome {
        candidates,
        pieces: assignments.len(),
    })
}
