//! cos(2 pi x) for a phase x in cycles, in portable, branch-free arithmetic.
//!
//! The mesh stiffness is evaluated at every stage of every step, and the platform `cos` was a
//! third of a run's time. Reducing the phase first is exact (subtracting an integer), and
//! cos(2 pi a) = sin(2 pi (1/4 - a)) then needs sin only on [-pi/2, pi/2], where its Taylor
//! series to x^21 is accurate to 1e-18, well below rounding. No branch depends on the phase,
//! so nothing is mispredicted, and being plain arithmetic it returns the same bits on every
//! platform, which keeps results reproducible across machines.

use std::f64::consts::TAU;

/// Taylor coefficients (-1)^k / (2k+1)! of sin, k = 1..=10.
const SIN_TAYLOR: [f64; 10] = [
    -1.0 / 6.0,
    1.0 / 120.0,
    -1.0 / 5040.0,
    1.0 / 362_880.0,
    -1.0 / 39_916_800.0,
    1.0 / 6_227_020_800.0,
    -1.0 / 1_307_674_368_000.0,
    1.0 / 355_687_428_096_000.0,
    -1.0 / 121_645_100_408_832_000.0,
    1.0 / 51_090_942_171_709_440_000.0,
];

/// sin(x) for |x| <= pi/2. The series in z = x^2 is summed by Estrin's scheme (pairs, then
/// pairs of pairs) rather than Horner's: the same arithmetic in a dependency chain of depth
/// five instead of ten, and this chain sits on every stage's critical path.
#[inline(always)]
fn sin_half_period(x: f64) -> f64 {
    let c = &SIN_TAYLOR;
    let z = x * x;
    let z2 = z * z;
    let z4 = z2 * z2;
    let z8 = z4 * z4;
    let p01 = c[0] + c[1] * z;
    let p23 = c[2] + c[3] * z;
    let p45 = c[4] + c[5] * z;
    let p67 = c[6] + c[7] * z;
    let p89 = c[8] + c[9] * z;
    let p03 = p01 + p23 * z2;
    let p47 = p45 + p67 * z2;
    let p = p03 + p47 * z4 + p89 * z8;
    x + x * z * p
}

/// cos(2 pi x), x in cycles.
#[inline(always)]
pub(crate) fn cos_cycles(x: f64) -> f64 {
    // cos is even and 1-periodic: a = |x - round(x)| in [0, 1/2]. Rounding by adding and
    // subtracting 1.5 * 2^52 (exact for |x| < 2^51; f64::round is a library call on
    // baseline x86-64, and a cast to an integer does not vectorise), so that a loop over
    // SIMD lanes of phases becomes vector code.
    let a = (x - ((x + ROUNDING) - ROUNDING)).abs();
    sin_half_period(TAU * (0.25 - a))
}

/// 1.5 * 2^52: x + this rounds x to an integer (ties to even) for |x| < 2^51.
const ROUNDING: f64 = 6_755_399_441_055_744.0;

#[cfg(test)]
mod tests {
    use super::*;

    /// The truncating form this replaced: the fraction folded into [0, 1/2].
    fn cos_cycles_by_truncation(x: f64) -> f64 {
        let frac = (x - (x as i64) as f64).abs();
        let rest = 1.0 - frac;
        let a = if frac < rest { frac } else { rest };
        sin_half_period(TAU * (0.25 - a))
    }

    #[test]
    fn rounding_gives_the_bits_truncation_gave() {
        // Both reductions are exact, so they agree bit for bit: runs keep their results.
        for i in 0..400_000 {
            let x = -5_000.0 + i as f64 * 0.025_000_7;
            assert_eq!(
                cos_cycles(x).to_bits(),
                cos_cycles_by_truncation(x).to_bits(),
                "{x}"
            );
        }
        for x in [0.5, -0.5, 2.5, -3.5, 1e6 + 0.25, 437.333 * 100.0] {
            assert_eq!(
                cos_cycles(x).to_bits(),
                cos_cycles_by_truncation(x).to_bits(),
                "{x}"
            );
        }
    }

    #[test]
    fn matches_the_platform_cosine_within_an_ulp_or_two() {
        // Within half a cycle TAU * x is rounded by at most ~3e-16, so the platform cosine is
        // a fair reference there.
        let mut worst: f64 = 0.0;
        for i in 0..=200_000 {
            let x = -0.5 + i as f64 * 5e-6;
            worst = worst.max((cos_cycles(x) - (TAU * x).cos()).abs());
        }
        assert!(worst < 6e-16, "largest difference {worst:e}");
        assert!((cos_cycles(0.0) - 1.0).abs() < 2.3e-16);
        assert!((cos_cycles(0.5) + 1.0).abs() < 2.3e-16);
        assert!(cos_cycles(0.25).abs() < 1e-16);
    }

    #[test]
    fn is_exactly_periodic() {
        // x and x + n are both exact for these dyadic phases, so the results must be identical.
        for k in 0..1024 {
            let x = k as f64 / 1024.0 - 0.5;
            for n in [1.0, 7.0, 43_733.0, 1.0e6] {
                assert_eq!(cos_cycles(x + n), cos_cycles(x), "x = {x}, n = {n}");
            }
        }
    }
}
