//! Which flanks of a mesh touch, and the tooth force on each contact piece (Kahraman and
//! Singh, J. Sound Vib. 142, 1990, eq. 2): plain data that the model and the piecewise
//! system both use.

use serde::Serialize;

/// Which flanks of a mesh touch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Contact {
    /// The drive flanks (s >= 0); always, for a mesh without backlash.
    Drive,
    /// No contact (-b < s < 0).
    Apart,
    /// The back flanks (s <= -b).
    Back,
}

/// The contact of mesh 1 and mesh 2.
pub type ContactPattern = [Contact; 2];

/// Both meshes on their drive flanks: the linear model's, and every run's start.
pub const IN_CONTACT: ContactPattern = [Contact::Drive, Contact::Drive];

impl Contact {
    /// The contact at stretch `s` (m) of a mesh with backlash `b` (m).
    #[inline]
    pub fn of(s: f64, b: f64) -> Contact {
        if s >= 0.0 || b == 0.0 {
            Contact::Drive
        } else if s > -b {
            Contact::Apart
        } else {
            Contact::Back
        }
    }

    /// The stretch offset of the engaged flank (0 for the drive flank, b for the back one),
    /// `None` while apart.
    #[inline]
    pub fn offset(self, b: f64) -> Option<f64> {
        match self {
            Contact::Drive => Some(0.0),
            Contact::Apart => None,
            Contact::Back => Some(b),
        }
    }
}

impl Contact {
    /// Tooth force on this piece with stiffness `k` (N/m), stretch `s` (m), deflection rate
    /// `rate` (m/s), mesh damping `c` (N s/m) and backlash `b` (m), N.
    #[inline(always)]
    pub fn force(self, k: f64, s: f64, rate: f64, c: f64, b: f64) -> f64 {
        match self {
            Contact::Drive => k * s + c * rate,
            Contact::Apart => 0.0,
            Contact::Back => k * (s + b) + c * rate,
        }
    }
}
