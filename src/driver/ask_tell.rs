//! A study's Kriging loop held in memory and driven a round at a time by a frontend that
//! evaluates the designs itself (the Python package's `Optimizer`, an Optuna-style loop of
//! the user's): the same state machine as `optimize --ask`/`--tell` and the whole loop,
//! started from the study's dataset read by [`Dataset::open`] (identity and completeness
//! checked), its state saved and restored as JSON bound to the study's identity.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::dataset::{Dataset, ReadPolicy, StudyFile};
use crate::model::{GearboxParams, ParamKey};
use crate::optimize::ego::{Ask, KrigingState};
use crate::optimize::{OptimizeSpec, Outcome, Sample, SurrogateKind};

use super::evaluator::StudyEvaluator;
use super::state::design_keys;
use super::{data, DriverError, MAX_ASK};

/// The loop and the settings it runs under.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Saved {
    /// The study's identity: a state is told only by the study it was started from.
    identity: String,
    batch: usize,
    state: KrigingState,
}

/// A Kriging loop in memory.
pub struct AskTell {
    spec: OptimizeSpec,
    saved: Saved,
}

impl AskTell {
    /// Starts the loop of `file`'s `[optimize]` (Kriging, whatever its `surrogate`) from its
    /// dataset in `data` (default `[output] dir`), `batch` proposals a round (default the
    /// study's `batch`).
    pub fn start(
        file: &StudyFile,
        data: Option<&Path>,
        batch: Option<usize>,
    ) -> Result<AskTell, DriverError> {
        let study = &file.study;
        let spec = spec_of(file, batch)?;
        let dir = data.map_or_else(|| PathBuf::from(&study.output.dir), Path::to_path_buf);
        let dataset = Dataset::open(&dir, file, ReadPolicy::Complete)?;
        let (rows, _) = data::design_rows(&spec, &dataset, "the study's dataset")?;
        let samples = rows
            .into_iter()
            .map(|r| Sample { u: r.u, y: r.y })
            .collect();
        let truth = StudyEvaluator::new(study, &spec);
        let freq = |u: &[f64]| truth.natural_frequencies(u);
        let state = KrigingState::start(&spec, samples, &freq, study.seed)?;
        let saved = Saved {
            identity: file.identity.clone(),
            batch: spec.kriging.batch,
            state,
        };
        Ok(AskTell { spec, saved })
    }

    /// The loop saved by [`Self::to_json`], for the same study.
    pub fn from_json(file: &StudyFile, text: &str) -> Result<AskTell, DriverError> {
        let refuse = |why: String| DriverError::State {
            path: file.path.clone(),
            why,
        };
        let saved: Saved = serde_json::from_str(text)
            .map_err(|e| refuse(format!("not a saved optimizer state: {e}")))?;
        if saved.identity != file.identity {
            return Err(refuse(format!(
                "the state was saved by another study (identity {}, this one {}); restore it with the study it was started from",
                saved.identity, file.identity
            )));
        }
        let spec = spec_of(file, Some(saved.batch))?;
        Ok(AskTell { spec, saved })
    }

    /// The state as JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string(&self.saved).expect("serialisable")
    }

    /// The keys of every design asked, in order.
    pub fn keys(&self) -> Vec<ParamKey> {
        design_keys(&self.spec)
    }

    /// Proposals a round.
    pub fn batch(&self) -> usize {
        self.saved.batch
    }

    /// The designs of the next round, the same until they are told; None when the loop has
    /// stopped (its reason in [`Self::outcome`]).
    pub fn ask(&mut self, file: &StudyFile) -> Result<Option<Vec<GearboxParams>>, DriverError> {
        let truth = StudyEvaluator::new(&file.study, &self.spec);
        let freq = |u: &[f64]| truth.natural_frequencies(u);
        Ok(match self.saved.state.ask(&self.spec, &freq)? {
            Ask::Stopped(_) => None,
            Ask::Evaluate(points) => Some(KrigingState::designs(&self.spec, &points)),
        })
    }

    /// The true values of the designs asked (in their order; None for a failed run).
    pub fn tell(&mut self, values: &[Option<f64>]) -> Result<(), DriverError> {
        Ok(self.saved.state.tell(&self.spec, values)?)
    }

    /// The study's own true model of `designs` (its analysis settings, its metric): what
    /// `gearsweep optimize` evaluates, for a frontend that does not bring its own.
    pub fn evaluate(&self, file: &StudyFile, designs: &[GearboxParams]) -> Vec<Option<f64>> {
        StudyEvaluator::new(&file.study, &self.spec).evaluate(designs)
    }

    /// The design at scaled point `u` (a candidate's), every other value the study's base.
    pub fn design_at(&self, file: &StudyFile, u: &[f64]) -> GearboxParams {
        self.spec.params_at(&file.study.base, u)
    }

    /// The loop's result so far: its rounds, the best design, why it stopped.
    pub fn outcome(&self, file: &StudyFile) -> Outcome {
        let truth = StudyEvaluator::new(&file.study, &self.spec);
        let freq = |u: &[f64]| truth.natural_frequencies(u);
        self.saved.state.outcome(&self.spec, &freq)
    }
}

/// The study's optimization settings for a Kriging loop of `batch` proposals a round.
fn spec_of(file: &StudyFile, batch: Option<usize>) -> Result<OptimizeSpec, DriverError> {
    let mut spec = file
        .study
        .optimize
        .clone()
        .ok_or_else(|| DriverError::NoSection {
            path: file.path.clone(),
        })?;
    spec.surrogate = SurrogateKind::Kriging;
    if let Some(n) = batch {
        if !(1..=MAX_ASK).contains(&n) {
            return Err(DriverError::Setting(format!(
                "batch {n}: give 1 to {MAX_ASK} proposals a round"
            )));
        }
        spec.kriging.batch = n;
    }
    Ok(spec)
}
