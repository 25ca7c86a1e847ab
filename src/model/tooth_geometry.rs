//! Involute geometry of one gear stage: working pressure angle, contact ratios and the
//! virtual tooth counts ISO 6336 needs. Textbook relations (ISO 21771 / ISO 6336-1 notation).
//!
//! Convention: `module` and `pressure_angle` are the *transverse* values, so a pitch radius is
//! always module * z / 2 as in the seed, and a helix angle changes the contact pattern and the
//! stiffness but never the radii of the torsional model.

use serde::Serialize;

/// Involute function inv(a) = tan a - a.
pub fn involute(a: f64) -> f64 {
    a.tan() - a
}

/// Newton iterations for the inverse involute; it converges quadratically from the
/// starting guess below, so a dozen is far more than double precision needs.
const INVERSE_INVOLUTE_ITERATIONS: usize = 12;

/// The angle a in [0, pi/2) with inv(a) = y (y >= 0).
pub fn inverse_involute(y: f64) -> f64 {
    // Starting guess from the series inv(a) ~ a^3 / 3.
    let mut a = (3.0 * y).cbrt().min(1.2);
    for _ in 0..INVERSE_INVOLUTE_ITERATIONS {
        let t = a.tan();
        // d inv / da = tan^2 a.
        let step = (t - a - y) / (t * t).max(1e-300);
        a -= step;
        if step.abs() < 1e-15 {
            break;
        }
    }
    a
}

/// The shape of one stage's teeth, as a user gives it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StageGeometry {
    /// Transverse module, m.
    pub module: f64,
    /// Tooth counts [pinion, gear].
    pub teeth: [u32; 2],
    /// Transverse pressure angle of the basic rack, rad.
    pub pressure_angle: f64,
    /// Addendum coefficient h (addendum = h m before profile shift).
    pub addendum: f64,
    /// Profile shift coefficients [pinion, gear] (x; 0 = none).
    pub profile_shift: [f64; 2],
    /// Helix angle at the reference circle, rad (0 = spur).
    pub helix_angle: f64,
    /// Face width, m (only needed for the overlap ratio and ISO 6336).
    pub face_width: f64,
}

/// What follows from a [`StageGeometry`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StageContact {
    /// Working transverse pressure angle, rad (the reference one without profile shift).
    pub working_pressure_angle: f64,
    /// Working centre distance, m.
    pub centre_distance: f64,
    /// Transverse (profile) contact ratio eps_alpha.
    pub profile_ratio: f64,
    /// Overlap (face) contact ratio eps_beta = b tan beta_b / p_bt (0 for spur gears).
    pub overlap_ratio: f64,
    /// Base helix angle, rad.
    pub base_helix_angle: f64,
}

impl StageGeometry {
    /// Reference pitch radii [pinion, gear], m.
    pub(crate) fn pitch_radii(&self) -> [f64; 2] {
        self.teeth.map(|z| self.module * f64::from(z) / 2.0)
    }

    /// Normal module m_n = m_t cos beta, m.
    pub(crate) fn normal_module(&self) -> f64 {
        self.module * self.helix_angle.cos()
    }

    /// Normal pressure angle, tan a_n = tan a_t cos beta, rad.
    pub(crate) fn normal_pressure_angle(&self) -> f64 {
        (self.pressure_angle.tan() * self.helix_angle.cos()).atan()
    }

    /// Base helix angle, tan beta_b = tan beta cos a_t, rad.
    pub(crate) fn base_helix_angle(&self) -> f64 {
        (self.helix_angle.tan() * self.pressure_angle.cos()).atan()
    }

    /// Virtual tooth counts z_n = z / (cos^2 beta_b cos beta) (ISO 6336-1, the c' regression).
    pub(crate) fn virtual_teeth(&self) -> [f64; 2] {
        let cb = self.base_helix_angle().cos();
        self.teeth
            .map(|z| f64::from(z) / (cb * cb * self.helix_angle.cos()))
    }

    /// Working pressure angle, centre distance and contact ratios.
    ///
    /// inv a_wt = inv a_t + 2 tan a_n (x1 + x2) / (z1 + z2); a_w = a cos a_t / cos a_wt;
    /// tip radii r_a = r + m_n (h + x) (no tip shortening); eps_alpha = (sqrt(r_a1^2 -
    /// r_b1^2) + sqrt(r_a2^2 - r_b2^2) - a_w sin a_wt) / (pi m_t cos a_t); eps_beta =
    /// b sin beta / (pi m_n). Without profile shift and helix this is the standard spur
    /// contact ratio.
    pub fn contact(&self) -> StageContact {
        let r = self.pitch_radii();
        let at = self.pressure_angle;
        let z_sum = f64::from(self.teeth[0] + self.teeth[1]);
        let x_sum = self.profile_shift[0] + self.profile_shift[1];
        let awt = if x_sum == 0.0 {
            at
        } else {
            inverse_involute(
                involute(at) + 2.0 * self.normal_pressure_angle().tan() * x_sum / z_sum,
            )
        };
        let centre_distance = (r[0] + r[1]) * at.cos() / awt.cos();
        let mn = self.normal_module();
        let path = |i: usize| {
            let ra = r[i] + mn * (self.addendum + self.profile_shift[i]);
            let rb = r[i] * at.cos();
            (ra * ra - rb * rb).max(0.0).sqrt()
        };
        let profile_ratio = (path(0) + path(1) - centre_distance * awt.sin())
            / (std::f64::consts::PI * self.module * at.cos());
        StageContact {
            working_pressure_angle: awt,
            centre_distance,
            profile_ratio,
            overlap_ratio: self.face_width * self.helix_angle.sin() / (std::f64::consts::PI * mn),
            base_helix_angle: self.base_helix_angle(),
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
    StageGeometry {
        module: module_m,
        teeth,
        pressure_angle: pressure_angle_rad,
        addendum,
        profile_shift: [0.0; 2],
        helix_angle: 0.0,
        face_width: 0.0,
    }
    .contact()
    .profile_ratio
}
