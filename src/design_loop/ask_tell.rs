//! A study's Kriging loop held in memory and driven a round at a time by a frontend that
//! evaluates the designs itself (the Python package's `Optimizer`, an Optuna-style loop of
//! the user's): the same state machine as `optimize --ask`/`--tell` and the whole loop,
//! started from the study's dataset read by [`Dataset::open`] (identity and completeness
//! checked), or from nothing with the study's own variants as its round 0; its state saved
//! and restored as JSON bound to the study's loop identity.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::dataset::{Dataset, ReadPolicy, StudyFile, MANIFEST};
use crate::model::{GearboxParams, ParamKey};
use crate::optimize::ego::{Ask, KrigingState};
use crate::optimize::{OptimizeSpec, Outcome, Sample, SurrogateKind};
use crate::study::Study;

use super::evaluator::StudyEvaluator;
use super::state::design_keys;
use super::{data, DesignLoopError, MAX_ASK};

/// Most variants a loop started from nothing asks as its round 0 (the study's sampling).
const MAX_ROUND_ZERO: u64 = 100_000;

/// The loop and the settings it runs under.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Saved {
    /// The study's loop identity: a state is told only by the study it was started from.
    identity: String,
    /// Proposals a Kriging round (the study's `batch`, or the last `ask(n)`'s).
    batch: usize,
    /// A loop started with no dataset: the indices of the study's own variants that are
    /// designs of its variables, asked as round 0 before any fit; empty once told.
    #[serde(default)]
    initial: Vec<u64>,
    /// The Kriging state (`None` until the study's own points are told).
    state: Option<KrigingState>,
    /// The loop's settings ([`StudyFile::loop_content`]), to name what another study changed.
    #[serde(default)]
    settings: Option<toml::Table>,
}

/// A Kriging loop in memory.
pub struct AskTell {
    spec: OptimizeSpec,
    saved: Saved,
}

impl AskTell {
    /// Starts the loop of `file`'s `[optimize]` (Kriging, whatever its `surrogate`),
    /// `batch` proposals a round (default the study's `batch`). It starts from the study's
    /// complete dataset in `data` (default `[output] dir`); with no `data` and no dataset
    /// in `[output] dir`, from nothing: round 0 then asks the study's own variants (its
    /// sampling), and the loop goes on from their values exactly as from their dataset.
    pub fn start(
        file: &StudyFile,
        data: Option<&Path>,
        batch: Option<usize>,
    ) -> Result<AskTell, DesignLoopError> {
        let study = &file.study;
        let spec = spec_of(file, batch)?;
        let dir = data.map_or_else(|| PathBuf::from(&study.output.dir), Path::to_path_buf);
        let from_nothing = data.is_none() && !dir.join(MANIFEST).exists();
        let mut saved = Saved {
            identity: file.loop_identity.clone(),
            batch: spec.kriging.batch,
            initial: Vec::new(),
            state: None,
            settings: Some(file.loop_content.clone()),
        };
        if from_nothing {
            let count = study.variant_count();
            if count > MAX_ROUND_ZERO {
                return Err(DesignLoopError::Setting(format!(
                    "a loop started with no dataset asks the study's {count} variants as its first round, more than {MAX_ROUND_ZERO}; sample fewer, or run the study and start from its dataset"
                )));
            }
            saved.initial = study_designs(&spec, study);
            if saved.initial.is_empty() {
                return Err(DesignLoopError::Setting(
                    "none of the study's variants is a design of its [optimize] variables; give the study's dataset instead".into(),
                ));
            }
        } else {
            let dataset = Dataset::open(&dir, file, ReadPolicy::Complete)?;
            let (rows, _) = data::design_rows(&spec, &dataset, "the study's dataset")?;
            let samples = rows
                .into_iter()
                .map(|r| Sample { u: r.u, y: r.y })
                .collect();
            saved.state = Some(start_state(file, &spec, samples)?);
        }
        Ok(AskTell { spec, saved })
    }

    /// The loop saved by [`Self::to_json`], for the same study, checked: its designs in the
    /// box, its values finite, their feasibility decided again.
    pub fn from_json(file: &StudyFile, text: &str) -> Result<AskTell, DesignLoopError> {
        let refuse = |why: String| {
            DesignLoopError::Setting(format!(
                "the optimizer state restored for {}: {why}",
                file.path.display()
            ))
        };
        let mut saved: Saved = serde_json::from_str(text)
            .map_err(|e| refuse(format!("not a saved optimizer state: {e}")))?;
        if !file.made_loop(&saved.identity) {
            let difference = saved.settings.as_ref().map_or(String::new(), |s| {
                format!(": first difference {}", file.loop_difference(s))
            });
            return Err(refuse(format!(
                "the state was saved by another study, or by this one before an edit of its rows or of [optimize] beyond its budget{difference} (identity {}, this one {}); restore it with the study it was started from",
                saved.identity, file.loop_identity
            )));
        }
        let spec = spec_of(file, Some(saved.batch))?;
        let truth = StudyEvaluator::new(&file.study, &spec);
        let freq = |u: &[f64]| truth.natural_frequencies(u);
        match &mut saved.state {
            Some(state) => state.restore(&spec, &freq).map_err(refuse)?,
            None => check_round_zero(&saved.initial, &file.study).map_err(refuse)?,
        }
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
    /// stopped (its reason in [`Self::outcome`]). Round 0 of a loop started from nothing is
    /// the study's own variants, all of them; after it each round asks `n` proposals (default
    /// the loop's batch, which `n` then becomes), fewer where the budget ends first.
    pub fn ask(
        &mut self,
        file: &StudyFile,
        n: Option<usize>,
    ) -> Result<Option<Vec<GearboxParams>>, DesignLoopError> {
        if let Some(n) = n {
            check_batch(n)?;
        }
        let Some(state) = &mut self.saved.state else {
            // Round 0 is the study's variants, all of them; `n` is the batch from round 1.
            if let Some(n) = n {
                self.saved.batch = n;
                self.spec.kriging.batch = n;
            }
            // The variants' own parameters, as `run` would simulate them (not rebuilt from
            // their scaled points, which may round a value by an ulp).
            let study = &file.study;
            let designs = self.saved.initial.iter().map(|&i| study.variant(i).params);
            return Ok(Some(designs.collect()));
        };
        if let Some(n) = n {
            if state.pending.is_some() && n != self.saved.batch {
                return Err(DesignLoopError::Setting(format!(
                    "a round of {} proposals is asked and not yet told; tell its values first, then ask {n}",
                    self.saved.batch
                )));
            }
            self.saved.batch = n;
            self.spec.kriging.batch = n;
        }
        let truth = StudyEvaluator::new(&file.study, &self.spec);
        let freq = |u: &[f64]| truth.natural_frequencies(u);
        Ok(match state.ask(&self.spec, &freq)? {
            Ask::Stopped(_) => None,
            Ask::Evaluate(points) => Some(KrigingState::designs(&self.spec, &points)),
        })
    }

    /// The true values of the designs asked (in their order; None for a failed run). A value
    /// the metric cannot take (NaN, infinite, or not positive under the log transform) is
    /// refused: None is how a failed run is told.
    pub fn tell(
        &mut self,
        file: &StudyFile,
        values: &[Option<f64>],
    ) -> Result<(), DesignLoopError> {
        for (index, v) in values.iter().enumerate() {
            if let Some(value) = v.filter(|y| !self.spec.transform.forward(*y).is_finite()) {
                return Err(DesignLoopError::ToldValue { index, value });
            }
        }
        match &mut self.saved.state {
            Some(state) => Ok(state.tell(&self.spec, values)?),
            None => {
                let initial = &self.saved.initial;
                if values.len() != initial.len() {
                    return Err(crate::optimize::kriging::KrigingError::WrongCount {
                        expected: initial.len(),
                        got: values.len(),
                    }
                    .into());
                }
                let study = &file.study;
                let samples = initial
                    .iter()
                    .zip(values)
                    .filter_map(|(&i, v)| {
                        let u = self.spec.scaled_of(&study.variant(i).params)?;
                        Some(Sample { u, y: (*v)? })
                    })
                    .collect();
                self.saved.state = Some(start_state(file, &self.spec, samples)?);
                self.saved.initial.clear();
                Ok(())
            }
        }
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

    /// The loop's result so far: its rounds, the best design, why it stopped (nothing yet
    /// before the study's own points are told).
    pub fn outcome(&self, file: &StudyFile) -> Result<Outcome, DesignLoopError> {
        let truth = StudyEvaluator::new(&file.study, &self.spec);
        let freq = |u: &[f64]| truth.natural_frequencies(u);
        let state = match &self.saved.state {
            Some(state) => state.clone(),
            None => start_state(file, &self.spec, Vec::new())?,
        };
        Ok(state.outcome(&self.spec, &freq))
    }
}

/// The Kriging state before round 1 from `samples`, the study's true values.
fn start_state(
    file: &StudyFile,
    spec: &OptimizeSpec,
    samples: Vec<Sample>,
) -> Result<KrigingState, DesignLoopError> {
    let truth = StudyEvaluator::new(&file.study, spec);
    let freq = |u: &[f64]| truth.natural_frequencies(u);
    Ok(KrigingState::start(spec, samples, &freq, file.study.seed)?)
}

/// The indices of the study's variants that are designs of `spec` (its variables inside
/// their ranges, its discrete values among the levels), in variant order.
fn study_designs(spec: &OptimizeSpec, study: &Study) -> Vec<u64> {
    (0..study.variant_count())
        .filter(|&i| spec.scaled_of(&study.variant(i).params).is_some())
        .collect()
}

/// A restored round 0 names each of the study's variants at most once, and some.
fn check_round_zero(initial: &[u64], study: &Study) -> Result<(), String> {
    let count = study.variant_count();
    if initial.is_empty() {
        return Err("its round 0 lists no variant of the study".into());
    }
    if let Some(i) = initial.iter().find(|&&i| i >= count) {
        return Err(format!(
            "its round 0 lists variant {i}, which the study's {count} variants do not have"
        ));
    }
    if initial.windows(2).any(|w| w[0] >= w[1]) {
        return Err("its round 0 lists the study's variants out of order or twice".into());
    }
    Ok(())
}

fn check_batch(n: usize) -> Result<(), DesignLoopError> {
    if !(1..=MAX_ASK).contains(&n) {
        return Err(DesignLoopError::Setting(format!(
            "batch {n}: give 1 to {MAX_ASK} proposals a round"
        )));
    }
    Ok(())
}

/// The study's optimization settings for a Kriging loop of `batch` proposals a round.
fn spec_of(file: &StudyFile, batch: Option<usize>) -> Result<OptimizeSpec, DesignLoopError> {
    let mut spec = file
        .study
        .optimize
        .clone()
        .ok_or_else(|| DesignLoopError::NoSection {
            path: file.path.clone(),
        })?;
    spec.surrogate = SurrogateKind::Kriging;
    if let Some(n) = batch {
        check_batch(n)?;
        spec.kriging.batch = n;
    }
    Ok(spec)
}
