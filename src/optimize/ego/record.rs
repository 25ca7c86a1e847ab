//! What the Kriging loop records: the designs with true values, each round's proposals and
//! the round itself. Plain data, saved with the state.

use serde::{Deserialize, Serialize};

use super::super::outcome::Sample;
use super::super::robust::Estimate;

/// A design with a true value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Known {
    pub sample: Sample,
    /// The round that proposed it (0: the study's own runs).
    pub round: usize,
    /// Whether it meets the constraints (decided once, when its value came).
    pub feasible: bool,
    pub estimate: Option<Estimate>,
    pub violation: Option<Estimate>,
}

/// One proposal and, once told, its truth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Proposal {
    #[serde(with = "crate::util::json_float::vec")]
    pub u: Vec<f64>,
    #[serde(with = "crate::util::json_float::vec")]
    pub natural_hz: Vec<f64>,
    /// The believer's mean, on the fitted (transformed) scale (NaN in the robust start,
    /// which has no fit).
    #[serde(with = "crate::util::json_float")]
    pub mean: f64,
    #[serde(with = "crate::util::json_float::option")]
    pub cap: Option<f64>,
    /// It met the constraints when proposed (every loop proposal does; a study design of
    /// the robust start may not).
    pub feasible: bool,
    pub violation: Option<Estimate>,
    #[serde(with = "crate::util::json_float::option")]
    pub truth: Option<f64>,
    pub estimate: Option<Estimate>,
}

/// One round as recorded.
pub type RoundRecord = super::super::outcome::KrigingRound<Proposal>;
