//! Drawing variant `index` of a study, and its stable id.

use super::{Sampling, Study};
use crate::model::{GearboxParams, TorqueProfile};
use crate::row::VariantId;
use crate::sensitivity::{morris_coordinate, saltelli_coordinate};
use crate::util::hash::hash_words;
use crate::util::sampling::{latin_hypercube, sobol, uniform};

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
        match self.sampling {
            Sampling::Grid => {
                // Mixed radix, the last axis varying fastest.
                let mut rest = index;
                for axis in self.axes.iter().rev() {
                    let len = axis.grid_len().expect("validated");
                    axis.apply_grid_point(rest % len, &mut params);
                    rest /= len;
                }
            }
            Sampling::LatinHypercube { samples, seed } => {
                for (d, axis) in self.axes.iter().enumerate() {
                    let u = latin_hypercube(index, samples, d as u64, seed);
                    axis.apply_sampled_point(u, &mut params);
                }
            }
            Sampling::Sobol { seed, .. } => {
                for (d, axis) in self.axes.iter().enumerate() {
                    axis.apply_sampled_point(sobol(index, d, seed), &mut params);
                }
            }
            Sampling::Saltelli { seed, .. } => {
                let d = self.axes.len();
                for (i, axis) in self.axes.iter().enumerate() {
                    axis.apply_sampled_point(saltelli_coordinate(index, d, i, seed), &mut params);
                }
            }
            Sampling::Morris { levels, seed, .. } => {
                let d = self.axes.len();
                for (i, axis) in self.axes.iter().enumerate() {
                    let u = morris_coordinate(index, d, i, levels, seed);
                    axis.apply_sampled_point(u, &mut params);
                }
            }
            Sampling::Random { seed, .. } => {
                for (d, axis) in self.axes.iter().enumerate() {
                    let u = uniform(seed, RANDOM_STREAM ^ d as u64, index);
                    axis.apply_sampled_point(u, &mut params);
                }
            }
        }
        // Each variant draws its own gusts: the realisation derives from the profile's seed,
        // the study seed and the variant index.
        for profile in [&mut params.loading.driver, &mut params.loading.load] {
            if let TorqueProfile::Gusts {
                intensity,
                cutoff_hz,
                seed,
                ..
            } = profile
            {
                let own = hash_words(&[*seed, self.seed, index]);
                *profile = TorqueProfile::gusts(*intensity, *cutoff_hz, own);
            }
        }
        Variant {
            index,
            id: VariantId::of(&params),
            params,
        }
    }
}
