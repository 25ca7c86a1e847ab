//! Drawing variant `index` of a study, and its stable id.

use std::fmt;

use serde::Serialize;

use super::sampling::{latin_hypercube, sobol, uniform};
use super::{Sampling, Study};
use crate::model::{GearboxParams, ParamKey};

/// A stable id: FNV-1a over the resolved parameter columns (names and exact bits), so the
/// same gearbox gets the same id in any run, shard or study ordering.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub struct VariantId(pub u64);

impl VariantId {
    pub fn of(params: &GearboxParams) -> VariantId {
        const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
        const PRIME: u64 = 0x0000_0100_0000_01b3;
        let mut h = OFFSET;
        let mut feed = |bytes: &[u8]| {
            for b in bytes {
                h = (h ^ u64::from(*b)).wrapping_mul(PRIME);
            }
        };
        for key in ParamKey::columns() {
            feed(key.name().as_bytes());
            feed(&key.get(params).expect("column").to_bits().to_le_bytes());
        }
        VariantId(h)
    }
}

impl fmt::Display for VariantId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:016x}", self.0)
    }
}

/// One variant: its index in the study, its id and its parameters (not yet validated: an
/// axis may combine into a non-physical gearbox, which becomes a row with that status).
#[derive(Debug, Clone, PartialEq)]
pub struct Variant {
    pub index: u64,
    pub id: VariantId,
    pub params: GearboxParams,
}

/// Sampling streams of the random methods, kept apart from other uses of the seed.
const RANDOM_STREAM: u64 = 0x5241_4E44;

impl Study {
    /// Variant `index` (0..variant_count), computed from the study alone.
    pub fn variant(&self, index: u64) -> Variant {
        let n = self.variant_count();
        assert!(index < n, "variant {index} out of 0..{n}");
        let mut params = self.base.clone();
        let mut apply = |keys: &[ParamKey], values: Vec<f64>| {
            for (k, v) in keys.iter().zip(values) {
                params.set(*k, v);
            }
        };
        match self.sampling {
            Sampling::Grid => {
                // Mixed radix, the last axis varying fastest.
                let mut rest = index;
                for axis in self.axes.iter().rev() {
                    let len = axis.grid_len().expect("validated");
                    apply(&axis.keys, axis.grid_point(rest % len));
                    rest /= len;
                }
            }
            Sampling::LatinHypercube { samples, seed } => {
                for (d, axis) in self.axes.iter().enumerate() {
                    let u = latin_hypercube(index, samples, d as u64, seed);
                    apply(&axis.keys, axis.sampled_point(u));
                }
            }
            Sampling::Sobol { seed, .. } => {
                for (d, axis) in self.axes.iter().enumerate() {
                    apply(&axis.keys, axis.sampled_point(sobol(index, d, seed)));
                }
            }
            Sampling::Random { seed, .. } => {
                for (d, axis) in self.axes.iter().enumerate() {
                    let u = uniform(seed, RANDOM_STREAM ^ d as u64, index);
                    apply(&axis.keys, axis.sampled_point(u));
                }
            }
        }
        Variant {
            index,
            id: VariantId::of(&params),
            params,
        }
    }
}
