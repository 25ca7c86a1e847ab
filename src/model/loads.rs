//! Time-varying driver and load torques, as multiples of their operating values, and how the
//! mesh stiffness is phased.

use std::f64::consts::TAU;
use std::fmt;

use serde::Serialize;

use super::cycles::cos_cycles;

/// Sinusoids summed into a gust history; enough for a smooth broadband spectrum.
const GUST_COMPONENTS: usize = 64;

crate::named_enum! {
/// How the mesh stiffness is phased.
pub enum MeshPhase ("mesh phase") {
    /// k(t) = km - kv cos(2 pi f_m t) at the nominal mesh frequency (seed eq. 3; default).
    Time = "time",
    /// k = km - kv cos(z_p theta_p): the phase follows the pinion's actual rotation, so a
    /// speed change moves the mesh frequency with it.
    Rotation = "rotation",
}
}

crate::named_enum! {
/// What drives the input shaft.
pub enum DriverModel ("driver") {
    /// T_D(t) = T_D0 * profile(t), whatever the speed (the seed; default).
    Torque = "torque",
    /// An induction motor on the linear part of its characteristic:
    /// T_D = T_D0 * profile(t) * (w_s - w) / (w_s - w_0), w_s = w_0 / (1 - s) the synchronous
    /// speed for the rated slip s (`driver.rated_slip`), so T_D0 at the nominal speed w_0.
    InductionMotor = "induction_motor",
    /// The driver turns at exactly the nominal speed (an infinitely stiff speed control); its
    /// torque is whatever that takes.
    PrescribedSpeed = "prescribed_speed",
}
}

crate::named_enum! {
/// What the output shaft drives.
pub enum LoadModel ("load") {
    /// T_L(t) = T_L0 * profile(t) (the seed; default).
    Torque = "torque",
    /// A fan: T_L = T_L0 * profile(t) * (w_L / w_L0)^n, n = `load.speed_exponent` (2 for the
    /// fan law).
    Fan = "fan",
}
}

/// A torque history as a multiple of the operating torque: the torque at t is
/// T0 * factor(t).
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum TorqueProfile {
    /// factor 1 (the seed).
    #[default]
    Constant,
    /// factor 1 before `at_s`, `factor` from then on.
    Step { at_s: f64, factor: f64 },
    /// factor 1 before `start_s`, rising linearly to `factor` at `end_s`, held after.
    Ramp {
        start_s: f64,
        end_s: f64,
        factor: f64,
    },
    /// 1 + amplitude sin(2 pi f t + phase).
    Sinusoid {
        amplitude: f64,
        frequency_hz: f64,
        phase_rad: f64,
    },
    /// 1 + a band-limited random gust signal of RMS `intensity`, flat up to `cutoff_hz`:
    /// a sum of sinusoids with seeded random frequencies and phases.
    Gusts {
        intensity: f64,
        cutoff_hz: f64,
        seed: u64,
        #[serde(skip)]
        components: Vec<(f64, f64, f64)>,
    },
    /// Linear interpolation of (time s, factor) pairs, held constant beyond the ends (build
    /// it with [`TorqueProfile::table`]).
    Table {
        name: String,
        times: Vec<f64>,
        factors: Vec<f64>,
        /// (first time s, 1 / spacing 1/s) when the times are evenly spaced: the interval
        /// is then found in constant time (the same one bisection finds).
        #[serde(skip)]
        even: Option<(f64, f64)>,
    },
}

/// Intervals of an evenly spaced table differ from their mean by at most this share of it.
const EVEN_SPACING: f64 = 1e-6;

/// The index of the first time after `t` (`times.partition_point(|x| *x <= t)`, `times`
/// increasing): for an evenly spaced table from (t0, 1 / spacing), a guess off by at most one
/// corrected by stepping (the table interpolated at every stage, bisection was 39 % of a CSV
/// sweep's time), else by bisection.
#[inline]
fn table_index(times: &[f64], even: Option<(f64, f64)>, t: f64) -> usize {
    let n = times.len();
    match even {
        Some((t0, inv)) => {
            // Truncation, not floor (a library call on the baseline CPU): the steps below
            // correct the guess either way. `as` saturates, and NaN gives 0, where bisection
            // also ends for a NaN time.
            let mut i = (((t - t0) * inv + 1.0) as isize).clamp(0, n as isize) as usize;
            while i > 0 && times[i - 1] > t {
                i -= 1;
            }
            while i < n && times[i] <= t {
                i += 1;
            }
            i
        }
        None => times.partition_point(|x| *x <= t),
    }
}

impl TorqueProfile {
    /// The table profile of (time s, factor) pairs, times increasing, named `name`.
    pub fn table(name: String, times: Vec<f64>, factors: Vec<f64>) -> TorqueProfile {
        let n = times.len();
        let even = (n >= 2)
            .then(|| (times[n - 1] - times[0]) / (n - 1) as f64)
            .and_then(|h| {
                let even = h > 0.0
                    && times
                        .windows(2)
                        .all(|w| ((w[1] - w[0]) - h).abs() <= EVEN_SPACING * h);
                even.then_some((times[0], 1.0 / h))
            });
        TorqueProfile::Table {
            name,
            times,
            factors,
            even,
        }
    }

    /// Gusts of RMS `intensity` up to `cutoff_hz`, drawn from `seed`.
    pub fn gusts(intensity: f64, cutoff_hz: f64, seed: u64) -> TorqueProfile {
        let amplitude = intensity * (2.0 / GUST_COMPONENTS as f64).sqrt();
        let components = (0..GUST_COMPONENTS as u64)
            .map(|k| {
                let u = |stream: u64| {
                    let h = crate::util::hash::hash_words(&[seed, stream, k]);
                    (h >> 11) as f64 / (1u64 << 53) as f64
                };
                let f = (k as f64 + u(1)) * cutoff_hz / GUST_COMPONENTS as f64;
                (amplitude, f, TAU * u(2))
            })
            .collect();
        TorqueProfile::Gusts {
            intensity,
            cutoff_hz,
            seed,
            components,
        }
    }

    /// The torque factor at time t.
    #[inline]
    pub fn factor(&self, t: f64) -> f64 {
        match self {
            TorqueProfile::Constant => 1.0,
            TorqueProfile::Step { at_s, factor } => {
                if t >= *at_s {
                    *factor
                } else {
                    1.0
                }
            }
            TorqueProfile::Ramp {
                start_s,
                end_s,
                factor,
            } => {
                let x = ((t - start_s) / (end_s - start_s)).clamp(0.0, 1.0);
                1.0 + x * (factor - 1.0)
            }
            TorqueProfile::Sinusoid {
                amplitude,
                frequency_hz,
                phase_rad,
            } => 1.0 + amplitude * cos_cycles(frequency_hz * t + phase_rad / TAU - 0.25),
            TorqueProfile::Gusts { components, .. } => {
                1.0 + components
                    .iter()
                    .map(|(a, f, p)| a * cos_cycles(f * t + p / TAU))
                    .sum::<f64>()
            }
            TorqueProfile::Table {
                times,
                factors,
                even,
                ..
            } => {
                let i = table_index(times, *even, t);
                if i == 0 {
                    factors[0]
                } else if i == times.len() {
                    factors[times.len() - 1]
                } else {
                    let w = (t - times[i - 1]) / (times[i] - times[i - 1]);
                    factors[i - 1] + w * (factors[i] - factors[i - 1])
                }
            }
        }
    }

    pub(crate) fn is_constant(&self) -> bool {
        matches!(self, TorqueProfile::Constant)
    }
}

impl fmt::Display for TorqueProfile {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TorqueProfile::Constant => write!(f, "constant"),
            TorqueProfile::Step { at_s, factor } => write!(f, "step(at={at_s}s,factor={factor})"),
            TorqueProfile::Ramp {
                start_s,
                end_s,
                factor,
            } => write!(f, "ramp({start_s}s..{end_s}s,factor={factor})"),
            TorqueProfile::Sinusoid {
                amplitude,
                frequency_hz,
                phase_rad,
            } => write!(
                f,
                "sinusoid(a={amplitude},f={frequency_hz}Hz,phase={phase_rad})"
            ),
            TorqueProfile::Gusts {
                intensity,
                cutoff_hz,
                seed,
                ..
            } => write!(f, "gusts(rms={intensity},cutoff={cutoff_hz}Hz,seed={seed})"),
            TorqueProfile::Table {
                name,
                times,
                factors,
                ..
            } => {
                // The content's hash, so a variant id follows the file's values, not its name.
                let words: Vec<u64> = times.iter().chain(factors).map(|v| v.to_bits()).collect();
                let content = crate::util::hash::hash_words(&words);
                write!(f, "table({name},{} points,{content:016x})", times.len())
            }
        }
    }
}

/// The torque histories of a run.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Loading {
    pub driver: TorqueProfile,
    pub load: TorqueProfile,
}

#[cfg(test)]
mod tests {
    use super::{table_index, TorqueProfile};

    #[test]
    fn the_even_table_lookup_finds_the_interval_bisection_finds() {
        // Times every 20 ms (inexact in binary), probed at the points themselves, next to
        // them by an ulp, between them, beyond both ends, and at non-finite times.
        let times: Vec<f64> = (0..126).map(|k| k as f64 * 0.02).collect();
        let factors = times.iter().map(|t| 1.0 + t).collect();
        let TorqueProfile::Table { even, .. } =
            TorqueProfile::table("t".into(), times.clone(), factors)
        else {
            unreachable!()
        };
        assert!(even.is_some(), "evenly spaced");
        let mut probes = vec![-1.0, 3.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
        for &t in &times {
            probes.extend([t, t.next_up(), t.next_down(), t + 0.007]);
        }
        for t in probes {
            let bisected = times.partition_point(|x| *x <= t);
            assert_eq!(table_index(&times, even, t), bisected, "t = {t}");
        }
        // An uneven table is not taken for even.
        let TorqueProfile::Table { even, .. } =
            TorqueProfile::table("u".into(), vec![0.0, 1.0, 3.0], vec![1.0; 3])
        else {
            unreachable!()
        };
        assert_eq!(even, None);
    }
}
