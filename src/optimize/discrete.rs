//! Discrete design variables: a study axis of listed values (tooth counts with a held stage
//! ratio, as a coupled `keys`/`values` axis gives them) or of model choices. The optimizer
//! sees each as one coordinate in [-1, 1] whose admissible points are its levels,
//! -1 + 2 i / (L - 1); every point it proposes is on them (snapped in the search, never a
//! continuous answer rounded afterwards). Kriging sees an ordinal variable (listed numbers,
//! in the order given) as that coordinate and a categorical one (model choices) one-hot, the
//! continuous relaxation of SMT's mixed-integer Kriging (Saves et al., "SMT 2.0", JOSS 2024).

use serde::Serialize;

use crate::model::{GearboxParams, ModelChoice, ParamKey};

/// One admissible value of a discrete variable.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Level {
    /// A value for each key of the axis (physical units of the keys).
    Values(Vec<f64>),
    /// A model choice.
    Model(ModelChoice),
}

/// How the surrogate treats the levels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DiscreteKind {
    /// Numbers in the order listed: neighbours are alike (tooth counts, integers).
    Ordinal,
    /// Names without an order (model choices): one-hot in the surrogate.
    Categorical,
}

/// A design variable taking one of its levels.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DiscreteVariable {
    /// The axis's name (`teeth.pinion1+teeth.gear1`, `mesh_shape`).
    pub name: String,
    /// The keys a level sets (empty for model choices).
    pub keys: Vec<ParamKey>,
    pub kind: DiscreteKind,
    pub levels: Vec<Level>,
}

impl DiscreteVariable {
    /// The level index nearest scaled coordinate `u`.
    pub fn level_of(&self, u: f64) -> usize {
        let last = self.levels.len().saturating_sub(1);
        if last == 0 {
            return 0;
        }
        let x = (u.clamp(-1.0, 1.0) + 1.0) * 0.5 * last as f64;
        (x.round() as usize).min(last)
    }

    /// The scaled coordinate of level `i`.
    pub fn coordinate(&self, i: usize) -> f64 {
        let last = self.levels.len().saturating_sub(1);
        if last == 0 {
            0.0
        } else {
            -1.0 + 2.0 * i as f64 / last as f64
        }
    }

    /// `u` moved onto the nearest level.
    pub fn snap(&self, u: f64) -> f64 {
        self.coordinate(self.level_of(u))
    }

    /// The spacing of neighbouring levels, scaled units (the search's smallest move).
    pub fn step(&self) -> f64 {
        2.0 / self.levels.len().saturating_sub(1).max(1) as f64
    }

    /// Sets level `i` in `params`.
    pub fn apply(&self, i: usize, params: &mut GearboxParams) {
        match &self.levels[i] {
            Level::Values(values) => {
                for (k, v) in self.keys.iter().zip(values) {
                    params.set(*k, *v);
                }
            }
            Level::Model(choice) => params.models.set(*choice),
        }
    }

    /// Level `i` as written in a report: `28/70` or `contact_length`.
    pub fn label(&self, i: usize) -> String {
        match &self.levels[i] {
            Level::Values(values) => values
                .iter()
                .map(|v| format!("{v}"))
                .collect::<Vec<_>>()
                .join("/"),
            Level::Model(choice) => choice.value().to_string(),
        }
    }

    /// Whether a level changes a tooth count (and with it the mesh frequencies).
    pub(crate) fn moves_teeth(&self) -> bool {
        self.keys
            .iter()
            .any(|k| k.requirement() == crate::model::Requirement::TeethCount)
    }

    /// Its coordinates in the surrogate's inputs: the level's coordinate (ordinal) or one
    /// 0/1 indicator per level (categorical).
    pub(crate) fn features(&self, u: f64, out: &mut Vec<f64>) {
        match self.kind {
            DiscreteKind::Ordinal => out.push(self.snap(u)),
            DiscreteKind::Categorical => {
                let level = self.level_of(u);
                out.extend((0..self.levels.len()).map(|i| if i == level { 1.0 } else { 0.0 }));
            }
        }
    }
}
