//! Drawing variant `index` of a study, and its stable id.

use std::fmt;

use serde::Serialize;

use super::sampling::{hash_words, latin_hypercube, sobol, uniform};
use super::{Sampling, Study};
use crate::model::{DriverModel, GearboxParams, LoadModel, ParamKey, TorqueProfile};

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
            let value = key.get(params).expect("column");
            // Zero gear errors, and the parameters of driver and load models not in use, are
            // left out, so the seed-form ids stay what they were.
            let unused = key.unused_because(params).is_some()
                || match key {
                    ParamKey::MeshDampingRatio(_) => value == 0.0,
                    ParamKey::ToothFault(_) => value == 1.0,
                    ParamKey::ProfileShift(_)
                    | ParamKey::FaceWidth(_)
                    | ParamKey::HelixAngleDeg(_)
                    | ParamKey::FourierTerms => value == 0.0,
                    _ => key.is_error() && value == 0.0,
                };
            if unused {
                continue;
            }
            feed(key.name().as_bytes());
            feed(&value.to_bits().to_le_bytes());
        }
        // Loading and phase only when they differ from the seed's, so constant-torque ids
        // stay what they were.
        let l = &params.loading;
        if !(l.driver.is_constant() && l.load.is_constant()) {
            feed(format!("driver={};load={}", l.driver, l.load).as_bytes());
        }
        if params.mesh_phase != crate::model::MeshPhase::Time {
            feed(b"mesh_phase=rotation");
        }
        if params.mesh_shape != crate::model::MeshShape::Sinusoid {
            feed(format!("mesh_shape={}", params.mesh_shape.name()).as_bytes());
        }
        if params.mesh_stiffness != crate::model::MeshStiffnessSource::Given {
            feed(format!("mesh_stiffness={}", params.mesh_stiffness.name()).as_bytes());
        }
        if params.driver_model != DriverModel::Torque {
            feed(format!("driver={}", params.driver_model.name()).as_bytes());
        }
        if params.load_model != LoadModel::Torque {
            feed(format!("load={}", params.load_model.name()).as_bytes());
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
