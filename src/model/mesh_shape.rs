//! The shape of the mesh stiffness over one mesh cycle, and the contact ratio it follows
//! from.

use std::str::FromStr;

use serde::Serialize;

use super::cycles::cos_cycles;

/// How the mesh stiffness varies over a mesh cycle (mean km, half peak-to-peak kv).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MeshShape {
    /// k = km - kv cos(2 pi phase) (seed eq. 3; default).
    #[default]
    Sinusoid,
    /// Single- and double-tooth contact: double for the fraction eps - 1 of each cycle (eps
    /// the profile contact ratio from the tooth geometry), single for the rest, centred on
    /// phase 0; zero mean about km and 2 kv from low to high.
    Rectangular,
}

impl MeshShape {
    pub fn name(self) -> &'static str {
        match self {
            MeshShape::Sinusoid => "sinusoid",
            MeshShape::Rectangular => "rectangular",
        }
    }

    /// The zero-mean shape s(phase) with k = km + kv s: -cos for the sinusoid; 2(1 - d) in
    /// double contact and -2d in single for the rectangle of duty d.
    #[inline(always)]
    pub fn value(self, phase_cycles: f64, duty: f64) -> f64 {
        match self {
            MeshShape::Sinusoid => -cos_cycles(phase_cycles),
            MeshShape::Rectangular => {
                let f = phase_cycles - phase_cycles.round(); // in [-1/2, 1/2]
                if f.abs() < 0.5 * (1.0 - duty) {
                    -2.0 * duty
                } else {
                    2.0 * (1.0 - duty)
                }
            }
        }
    }

    /// d s / d phase (cycles^-1): 0 for the rectangle between its jumps.
    #[inline]
    pub fn slope(self, phase_cycles: f64) -> f64 {
        match self {
            // d/dp [-cos(2 pi p)] = 2 pi sin(2 pi p) = 2 pi cos(2 pi (p - 1/4)).
            MeshShape::Sinusoid => std::f64::consts::TAU * cos_cycles(phase_cycles - 0.25),
            MeshShape::Rectangular => 0.0,
        }
    }
}

impl FromStr for MeshShape {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "sinusoid" => Ok(MeshShape::Sinusoid),
            "rectangular" => Ok(MeshShape::Rectangular),
            other => Err(format!(
                "unknown mesh stiffness shape '{other}'; valid: sinusoid, rectangular"
            )),
        }
    }
}

/// Profile contact ratio of a standard external spur pair (no profile shift):
/// eps = (sqrt(ra_p^2 - rb_p^2) + sqrt(ra_g^2 - rb_g^2) - a sin alpha) / (pi m cos alpha),
/// r = m z / 2, ra = r + h m, rb = r cos alpha, a = r_p + r_g; alpha the pressure angle, h
/// the addendum coefficient.
pub fn contact_ratio(
    module_m: f64,
    teeth: [u32; 2],
    pressure_angle_rad: f64,
    addendum: f64,
) -> f64 {
    let (ca, sa) = (pressure_angle_rad.cos(), pressure_angle_rad.sin());
    let r = teeth.map(|z| module_m * f64::from(z) / 2.0);
    let path = |r: f64| ((r + addendum * module_m).powi(2) - (r * ca).powi(2)).sqrt();
    (path(r[0]) + path(r[1]) - (r[0] + r[1]) * sa) / (std::f64::consts::PI * module_m * ca)
}
