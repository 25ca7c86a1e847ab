//! The shape of the mesh stiffness over one mesh cycle, and the contact ratios it follows
//! from.

use serde::Serialize;

use super::cycles::cos_cycles;
use crate::solver::extremes::refine_max;

/// Most Fourier terms a truncated contact-length series may have (`mesh.fourier_terms`);
/// beyond this the exact form (0 terms) is both cheaper and exact.
pub const MAX_FOURIER_TERMS: u32 = 1000;

crate::named_enum! {
/// How the mesh stiffness varies over a mesh cycle.
pub enum MeshShape ("mesh shape") {
    /// k = km - kv cos(2 pi phase) (seed eq. 3; default).
    Sinusoid = "sinusoid",
    /// Single- and double-tooth contact: double for the fraction eps - 1 of each cycle (eps
    /// the profile contact ratio from the tooth geometry), single for the rest, centred on
    /// phase 0; zero mean about km and 2 kv from low to high.
    Rectangular = "rectangular",
    /// Stiffness proportional to the total length of the contact lines in the plane of action
    /// (constant stiffness per unit length), k = km L(phase) / L_mean, for spur and helical
    /// gears from eps_alpha and eps_beta; exact, or its analytical Fourier series truncated to
    /// `mesh.fourier_terms` harmonics. The variation follows from the geometry: kv is not used.
    ContactLength = "contact_length",
}
}

/// What a shape needs from the stage geometry.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct ShapeContact {
    /// Profile contact ratio eps_alpha.
    pub profile_ratio: f64,
    /// Overlap ratio eps_beta (0 for spur gears).
    pub overlap_ratio: f64,
    /// Fourier terms of the contact-length series; 0 = the exact (infinite) series.
    pub fourier_terms: u32,
}

impl MeshShape {
    /// True when the variation is kv (the contact-length shape takes it from the geometry).
    pub(crate) fn uses_kv(self) -> bool {
        self != MeshShape::ContactLength
    }

    /// The zero-mean shape s(phase), k = km + variation * s: -cos for the sinusoid (variation
    /// kv); 2(1 - d) in double contact and -2d in single for the rectangle of duty
    /// d = eps_alpha - 1 (variation kv); L / L_mean - 1 for the contact length (variation km).
    #[inline(always)]
    pub fn value(self, phase_cycles: f64, c: &ShapeContact) -> f64 {
        match self {
            MeshShape::Sinusoid => -cos_cycles(phase_cycles),
            MeshShape::Rectangular => {
                let duty = c.profile_ratio - 1.0;
                let f = phase_cycles - phase_cycles.round(); // in [-1/2, 1/2]
                if f.abs() < 0.5 * (1.0 - duty) {
                    -2.0 * duty
                } else {
                    2.0 * (1.0 - duty)
                }
            }
            MeshShape::ContactLength if c.fourier_terms == 0 => {
                contact_length_exact(phase_cycles, c.profile_ratio, c.overlap_ratio).0
            }
            MeshShape::ContactLength => {
                contact_length_series(phase_cycles, c.profile_ratio, c.overlap_ratio, c).0
            }
        }
    }

    /// d s / d phase (cycles^-1): 0 for the rectangle and the spur contact length between
    /// their jumps.
    #[inline]
    pub fn slope(self, phase_cycles: f64, c: &ShapeContact) -> f64 {
        match self {
            // d/dp [-cos(2 pi p)] = 2 pi sin(2 pi p) = 2 pi cos(2 pi (p - 1/4)).
            MeshShape::Sinusoid => std::f64::consts::TAU * cos_cycles(phase_cycles - 0.25),
            MeshShape::Rectangular => 0.0,
            MeshShape::ContactLength if c.fourier_terms == 0 => {
                contact_length_exact(phase_cycles, c.profile_ratio, c.overlap_ratio).1
            }
            MeshShape::ContactLength => {
                contact_length_series(phase_cycles, c.profile_ratio, c.overlap_ratio, c).1
            }
        }
    }
}

/// Scan points per harmonic of a truncated contact-length series in [`MeshShape::extremes`].
const SCAN_PER_HARMONIC: u32 = 64;

impl MeshShape {
    /// The least and the largest of the shape s over a mesh cycle, so that the stiffness
    /// km + variation * s spans km + variation * [s_min, s_max] (variation kv for the sinusoid
    /// and the rectangle, km for the contact length). Exact for the sinusoid (-1, 1), the
    /// rectangle (-2d, 2(1 - d)) and the exact contact length (taken at and between its
    /// breakpoints, where the sum of the lines' lengths is piecewise linear); a truncated
    /// series is scanned and its extremes refined by Brent's method.
    pub fn extremes(self, c: &ShapeContact) -> (f64, f64) {
        match self {
            MeshShape::Sinusoid => (-1.0, 1.0),
            MeshShape::Rectangular => {
                let duty = c.profile_ratio - 1.0;
                (-2.0 * duty, 2.0 * (1.0 - duty))
            }
            MeshShape::ContactLength if c.fourier_terms == 0 => {
                let (a, b) = (c.profile_ratio, c.overlap_ratio);
                // The sum turns where a line's end meets the zone's: leading end u at 0, eps_b,
                // eps_a or eps_a + eps_b (mod 1), u = phase + (eps_a + eps_b) / 2.
                let mut turns: Vec<f64> = [0.0, b, a, a + b]
                    .iter()
                    .map(|x| (x - 0.5 * (a + b)).rem_euclid(1.0))
                    .collect();
                turns.sort_by(f64::total_cmp);
                let mids: Vec<f64> = turns
                    .iter()
                    .zip(turns.iter().cycle().skip(1))
                    .map(|(p, q)| p + 0.5 * (q - p).rem_euclid(1.0))
                    .collect();
                let at = turns.iter().chain(&mids).map(|&p| self.value(p, c));
                at.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                    (lo.min(v), hi.max(v))
                })
            }
            MeshShape::ContactLength => {
                let n = SCAN_PER_HARMONIC * c.fourier_terms.max(1);
                let spacing = 1.0 / f64::from(n);
                let phases = (0..n).map(|i| f64::from(i) * spacing);
                let first = (0.0, self.value(0.0, c));
                let ((lo, _), (hi, _)) = phases.fold((first, first), |(lo, hi), p| {
                    let v = self.value(p, c);
                    (
                        if v < lo.1 { (p, v) } else { lo },
                        if v > hi.1 { (p, v) } else { hi },
                    )
                });
                // Brent's method on the two scan intervals around it, as the force extremes.
                let refine = |centre: f64, sign: f64| {
                    let f = |p: f64| sign * self.value(p, c);
                    let times = [centre - spacing, centre, centre + spacing];
                    refine_max(f, &times, &times.map(f), f64::NEG_INFINITY, 0.0)
                };
                (-refine(lo, -1.0), refine(hi, 1.0))
            }
        }
    }
}

/// Fourier coefficient a_n of L / L_mean - 1 = sum a_n cos(2 pi n phase):
/// a_n = 2 sin(pi n eps_a) sin(pi n eps_b) / ((pi n)^2 eps_a eps_b), the product of the
/// transforms of the two boxes whose convolution is one contact line's length (the
/// sin(pi n eps_b) / (pi n eps_b) factor is 1 for spur gears).
pub fn contact_length_coefficient(n: u32, eps_a: f64, eps_b: f64) -> f64 {
    let x = std::f64::consts::PI * f64::from(n);
    let sinc_b = if eps_b == 0.0 {
        1.0
    } else {
        (x * eps_b).sin() / (x * eps_b)
    };
    2.0 * (x * eps_a).sin() / (x * eps_a) * sinc_b
}

/// L / L_mean - 1 and its phase derivative, exactly.
///
/// In the plane of action (unit: the transverse base pitch) the contact zone is eps_a long
/// and a contact line spans eps_b across it; a line whose leading end is at u has length
/// proportional to m(u) = |[0, eps_b] ∩ [u - eps_a, u]|, the lines are one pitch apart, and
/// the mean of the sum is eps_a eps_b. For spur gears (eps_b = 0) m / eps_b becomes the
/// indicator of [0, eps_a]: the number of pairs in contact. u = phase + (eps_a + eps_b) / 2
/// puts the least contact at phase 0, where the seed's sinusoid has its minimum.
fn contact_length_exact(phase: f64, eps_a: f64, eps_b: f64) -> (f64, f64) {
    let reach = eps_a + eps_b;
    let mut v = (phase + 0.5 * reach).rem_euclid(1.0);
    let (mut sum, mut slope) = (0.0, 0.0);
    while v < reach {
        if eps_b == 0.0 {
            if v < eps_a {
                sum += 1.0;
            }
        } else {
            sum += (v.min(eps_b) - (v - eps_a).max(0.0)).max(0.0);
            slope += f64::from(u8::from(v < eps_b)) - f64::from(u8::from(v > eps_a));
        }
        v += 1.0;
    }
    if eps_b == 0.0 {
        (sum / eps_a - 1.0, 0.0)
    } else {
        let mean = eps_a * eps_b;
        (sum / mean - 1.0, slope / mean)
    }
}

/// The series truncated to `c.fourier_terms` harmonics, and its derivative. cos(n theta),
/// sin(n theta) and the coefficients' sin(pi n eps) all by the Chebyshev recurrence
/// s_(n+1) = 2 cos(x) s_n - s_(n-1), so a call costs three sin/cos pairs whatever its length
/// (the RHS calls it twice per evaluation).
fn contact_length_series(phase: f64, eps_a: f64, eps_b: f64, c: &ShapeContact) -> (f64, f64) {
    use std::f64::consts::{PI, TAU};
    /// sin(n x) for n = 1, 2, ... by the recurrence.
    struct Harmonics {
        two_cos: f64,
        prev: f64,
        cur: f64,
    }
    impl Harmonics {
        fn new(x: f64) -> Harmonics {
            let (s, c) = x.sin_cos();
            Harmonics {
                two_cos: 2.0 * c,
                prev: 0.0,
                cur: s,
            }
        }
        /// The current sin(n x), then steps to n + 1.
        fn next(&mut self) -> f64 {
            let out = self.cur;
            (self.prev, self.cur) = (self.cur, self.two_cos * self.cur - self.prev);
            out
        }
    }
    let theta = TAU * phase;
    let (s1, c1) = theta.sin_cos();
    let (mut cos_prev, mut cos_n) = (1.0, c1);
    let (mut sin_prev, mut sin_n) = (0.0, s1);
    let mut sin_a = Harmonics::new(PI * eps_a);
    let mut sin_b = Harmonics::new(PI * eps_b);
    let (mut value, mut slope) = (0.0, 0.0);
    for n in 1..=c.fourier_terms {
        let x = PI * f64::from(n);
        // 2 sin(x eps_a)/(x eps_a) times sin(x eps_b)/(x eps_b), the latter 1 for spur gears.
        let sinc_b = if eps_b == 0.0 {
            1.0
        } else {
            sin_b.next() / (x * eps_b)
        };
        let a = 2.0 * sin_a.next() / (x * eps_a) * sinc_b;
        value += a * cos_n;
        slope -= a * TAU * f64::from(n) * sin_n;
        let cos_next = 2.0 * c1 * cos_n - cos_prev;
        let sin_next = 2.0 * c1 * sin_n - sin_prev;
        (cos_prev, cos_n) = (cos_n, cos_next);
        (sin_prev, sin_n) = (sin_n, sin_next);
    }
    (value, slope)
}
