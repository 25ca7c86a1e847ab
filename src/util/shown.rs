//! A number as a message shows it: plain in the everyday range, in exponent form outside it,
//! so a user's 1e300 is never printed as 301 digits.

use std::fmt;

/// Smallest magnitude shown plainly.
const PLAIN_MIN: f64 = 1e-4;
/// Magnitude from which the exponent form is used.
const PLAIN_MAX: f64 = 1e9;

/// `f64` for messages: `9000`, `0.05`, `1e300`, `2.5e-7`, `NaN`, `inf`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shown(pub f64);

impl fmt::Display for Shown {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        if !v.is_finite() || v == 0.0 || (PLAIN_MIN..PLAIN_MAX).contains(&v.abs()) {
            write!(f, "{v}")
        } else {
            write!(f, "{v:e}")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Shown;

    #[test]
    fn everyday_numbers_are_plain_and_extreme_ones_short() {
        assert_eq!(Shown(9000.0).to_string(), "9000");
        assert_eq!(Shown(-0.05).to_string(), "-0.05");
        assert_eq!(Shown(0.0).to_string(), "0");
        assert_eq!(Shown(1e300).to_string(), "1e300");
        assert_eq!(Shown(-2.5e-7).to_string(), "-2.5e-7");
        assert_eq!(Shown(f64::INFINITY).to_string(), "inf");
        assert!(Shown(f64::MAX).to_string().len() < 30);
    }
}
