//! What a parameter value must satisfy to be physical.

use std::fmt;

/// Smallest tooth count accepted. Below this a spur gear is not a gear any more; the model
/// itself would run, but its pitch-radius geometry would be meaningless.
pub const MIN_TEETH: f64 = 6.0;

/// What a parameter value must satisfy to be physical.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Requirement {
    /// Strictly greater than zero.
    Positive,
    /// Zero or greater.
    NonNegative,
    /// A whole number of at least [`MIN_TEETH`].
    TeethCount,
    /// In [0, 1): kv >= km would make the mesh stiffness negative once per cycle.
    UnitInterval,
    /// Any finite number.
    Finite,
    /// In [0, 1].
    Fraction,
    /// A whole number, zero or greater.
    WholeNumber,
}

impl Requirement {
    /// True for the whole-number requirements (their dataset columns are integers).
    pub(crate) fn is_whole(self) -> bool {
        matches!(self, Requirement::TeethCount | Requirement::WholeNumber)
    }

    pub fn holds(self, v: f64) -> bool {
        v.is_finite()
            && match self {
                Requirement::Positive => v > 0.0,
                Requirement::NonNegative => v >= 0.0,
                Requirement::TeethCount => v >= MIN_TEETH && v.fract() == 0.0,
                Requirement::UnitInterval => (0.0..1.0).contains(&v),
                Requirement::Finite => true,
                Requirement::Fraction => (0.0..=1.0).contains(&v),
                Requirement::WholeNumber => v >= 0.0 && v.fract() == 0.0,
            }
    }
}

impl fmt::Display for Requirement {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Requirement::Positive => f.write_str("must be greater than zero"),
            Requirement::NonNegative => f.write_str("must be zero or greater"),
            Requirement::TeethCount => {
                write!(f, "must be a whole number of teeth, at least {MIN_TEETH}")
            }
            Requirement::UnitInterval => {
                f.write_str("must be in [0, 1): kv >= km would make the mesh stiffness negative")
            }
            Requirement::Finite => f.write_str("must be a finite number"),
            Requirement::Fraction => f.write_str("must be in [0, 1]"),
            Requirement::WholeNumber => f.write_str("must be a whole number, zero or greater"),
        }
    }
}
