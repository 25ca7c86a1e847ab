//! The design loop: the analyses of a study from its dataset, the same for every frontend (a
//! study's optimization from its dataset to its answer, and the sensitivity indices). Named
//! apart from the integration loop (`solver::integration`) and the driver motor (a model
//! policy). [`Optimization::prepare`] reads the study's dataset through
//! [`Dataset::open`] (identity and completeness checked), claims the output folder under its
//! policy and settles a saved state; [`Optimization::run`] drives the quadratic loop or the
//! Kriging state machine (here, resumed, or a round at a time by ask/tell) against the
//! study's own runs, and returns the answer as data.
//!
//! - [`data`]: the study's runs as design rows, a brute force's best feasible row;
//! - [`evaluator`]: the true model, the study's runs of each proposed design;
//! - [`state`]: the saved state, `--resume`, `--ask`/`--tell` rounds as studies;
//! - [`ask_tell`]: the Kriging loop in memory, a round at a time, for a frontend that
//!   evaluates the designs itself;
//! - [`answer`]: optimum.json, the candidates and front tables;
//! - [`sensitivity`]: a Saltelli or Morris study's indices from its dataset.

pub mod answer;
pub mod ask_tell;
pub mod data;
mod error;
pub mod evaluator;
pub mod sensitivity;
pub mod state;

use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::dataset::parts::write_part;
use crate::dataset::{Dataset, OutputFolder, OutputKind, ReadPolicy, StudyFile};
use crate::floquet::{self, FloquetAnalysis};
use crate::model::GearboxParams;
use crate::optimize::{optimize, OptimizeSpec, Outcome, ResonanceCriterion, Sample, SurrogateKind};
use crate::row::VariantRow;
use crate::study::VariantId;
use crate::util::option_style::{frontend, OptionStyle};
use crate::variant_run::run_params;

pub use ask_tell::AskTell;
pub use data::BruteForce;
pub use error::{DesignLoopError, NoRowCause};
pub use evaluator::{StudyEvaluator, LOOP_INDEX_BASE};
pub use state::{Drive, Driven};

pub use state::OPTIMUM;

/// Most proposals one `--ask` writes.
pub const MAX_ASK: usize = 10_000;

/// What to optimize and where.
#[derive(Debug, Clone)]
pub struct Request {
    /// In place of the study's `optimize.surrogate`.
    pub surrogate: Option<SurrogateKind>,
    pub drive: Drive,
    /// The study's dataset (default: its `[output] dir`).
    pub data: Option<PathBuf>,
    /// The output folder (default: `DATA/optimize`); for [`Drive::Tell`], the loop's folder.
    pub out: Option<PathBuf>,
    /// A brute-force dataset to measure the answer against.
    pub compare: Option<PathBuf>,
}

/// Something the design loop tells its frontend while it works.
#[derive(Debug, Clone, Copy)]
pub enum Event {
    /// A batch of designs ran with the true model.
    Evaluated { designs: usize, seconds: f64 },
}

/// An optimization ready to run: its study, settings, folder and starting samples.
pub struct Optimization<'a> {
    pub file: &'a StudyFile,
    pub spec: OptimizeSpec,
    pub drive: Drive,
    pub folder: OutputFolder,
    /// The study's usable runs as scaled design points.
    pub samples: Vec<Sample>,
    /// Rows of the study's dataset read (none for a round told).
    pub study_rows: usize,
    pub brute: Option<BruteForce>,
}

/// How an optimization ended.
pub enum Finished {
    /// The proposals of `round` were written as a study for the user to run.
    Asked {
        round: usize,
        proposals: usize,
        file: PathBuf,
    },
    /// The loop has its answer.
    Answered(Box<Answer>),
}

/// The answer, with the true rows behind it.
pub struct Answer {
    pub outcome: Outcome,
    /// The study's base design, run.
    pub base_row: VariantRow,
    /// The recommended design's row.
    pub best_row: Option<VariantRow>,
    pub best_floquet: Option<FloquetAnalysis>,
    /// optimum.json's content.
    pub optimum: serde_json::Value,
    pub wall_s: f64,
}

impl<'a> Optimization<'a> {
    /// Validates the request against the study, reads its dataset, claims the folder.
    pub fn prepare(
        file: &'a StudyFile,
        req: &Request,
    ) -> Result<Optimization<'a>, DesignLoopError> {
        let study = &file.study;
        let mut spec = study
            .optimize
            .clone()
            .ok_or_else(|| DesignLoopError::NoSection {
                path: file.path.clone(),
            })?;
        if let Some(kind) = req.surrogate {
            spec.surrogate = kind;
        }
        check_drive(&spec, req.drive)?;
        // Read before the loop runs: a bad --compare folder fails at once.
        let brute = req
            .compare
            .as_deref()
            .map(|dir| data::brute_force_best(&spec, file, dir))
            .transpose()?;
        let data = req
            .data
            .clone()
            .unwrap_or_else(|| PathBuf::from(&study.output.dir));
        let (out, flag) = match req.drive {
            Drive::Tell => (req.out.clone().unwrap_or_default(), "--tell"),
            _ => (
                req.out.clone().unwrap_or_else(|| data.join("optimize")),
                "--out",
            ),
        };
        // A round told needs no dataset of the study: its samples are in the saved state.
        let study_data = match req.drive {
            Drive::Tell => None,
            _ => Some(Dataset::open(&data, file, ReadPolicy::Complete)?),
        };
        let folder = OutputFolder::claim(&out, OutputKind::Optimize, flag)?;
        spec.kriging.batch = state::prepare_folder(&folder, &req.drive, file, spec.kriging.batch)?;
        let (rows, study_rows) = match &study_data {
            None => (Vec::new(), 0),
            Some(d) => data::design_rows(&spec, d, "the study's dataset")?,
        };
        let samples = rows
            .into_iter()
            .map(|r| Sample { u: r.u, y: r.y })
            .collect();
        Ok(Optimization {
            file,
            spec,
            drive: req.drive,
            folder,
            samples,
            study_rows,
            brute,
        })
    }

    /// Runs the loop on the current rayon pool, telling `on` of its progress.
    pub fn run(&self, on: &mut dyn FnMut(Event)) -> Result<Finished, DesignLoopError> {
        let started = Instant::now();
        let (study, spec) = (&self.file.study, &self.spec);
        let truth = StudyEvaluator::new(study, spec);
        let freq = |u: &[f64]| truth.natural_frequencies(u);
        let mut evaluate = |designs: &[GearboxParams]| {
            let t = Instant::now();
            let values = truth.evaluate(designs);
            on(Event::Evaluated {
                designs: designs.len(),
                seconds: t.elapsed().as_secs_f64(),
            });
            values
        };
        let samples = self.samples.clone();
        let outcome = match spec.surrogate {
            SurrogateKind::Quadratic => optimize(spec, samples, &freq, &mut evaluate, study.seed)?,
            SurrogateKind::Kriging => {
                let driver = state::Loop {
                    spec,
                    freq: &freq,
                    file: self.file,
                    folder: &self.folder,
                };
                match driver.drive(&self.drive, samples, study.seed, &mut evaluate)? {
                    Driven::Ended(outcome) => *outcome,
                    Driven::Asked {
                        round,
                        proposals,
                        file,
                    } => {
                        return Ok(Finished::Asked {
                            round,
                            proposals,
                            file,
                        })
                    }
                }
            }
        };
        // The baseline (the study's base design) and the recommendation, with true rows. The
        // recommendation may be one of the study's own runs (Kriging keeps the best known
        // design): its full row is then run again.
        let base = &study.base;
        let base_row = run_params(study, LOOP_INDEX_BASE - 1, VariantId::of(base), base).row;
        let best_row = outcome
            .best
            .as_ref()
            .map(|b| truth.row_at(&spec.params_at(base, &b.u), LOOP_INDEX_BASE - 2));
        let best_floquet = outcome.best.as_ref().and_then(|b| {
            let g = spec.params_at(base, &b.u).validate().ok()?;
            g.is_periodic().then(|| floquet::analyse(&g).ok()).flatten()
        });
        let wall_s = started.elapsed().as_secs_f64();
        let mut optimum = answer::optimum_json(
            study,
            spec,
            &outcome,
            &base_row,
            best_row.as_ref(),
            best_floquet.as_ref(),
            wall_s,
        );
        if let Some(b) = &self.brute {
            optimum["brute_force"] = answer::comparison_json(b, &outcome, self.study_rows);
        }
        Ok(Finished::Answered(Box::new(Answer {
            outcome,
            base_row,
            best_row,
            best_floquet,
            optimum,
            wall_s,
        })))
    }

    /// The one verdict of every frontend on a written answer: `Ok` when it recommends a
    /// design with a true run, else [`DesignLoopError::NoFeasibleDesign`] (exit 3,
    /// `GearsweepError`) with advice that fits the study's resonance criterion.
    pub fn verdict(&self, answer: &Answer) -> Result<(), DesignLoopError> {
        if answer.outcome.best.is_some() && answer.best_row.is_some() {
            return Ok(());
        }
        let advice = match self.spec.resonance.criterion {
            ResonanceCriterion::Api684 => "widen the variable ranges or narrow the speed range (API 684's separation margins are fixed, so there is no resonance_margin to lower), or raise max_evaluations",
            ResonanceCriterion::ResonanceMargin => "widen the variable ranges, lower resonance_margin, narrow the speed range or raise max_evaluations",
        };
        Err(DesignLoopError::NoFeasibleDesign {
            out: self.out().to_path_buf(),
            stop: answer
                .outcome
                .stop
                .map_or("the loop ended", |s| s.describe())
                .to_string(),
            advice: advice.to_string(),
        })
    }

    /// The output folder.
    pub fn out(&self) -> &Path {
        self.folder.dir()
    }

    /// Writes the answer's tables and, last, optimum.json (whose presence says the loop
    /// finished).
    pub fn write(&self, answer: &Answer) -> Result<(), DesignLoopError> {
        let (out, id) = (self.folder.dir(), &self.file.identity);
        let mut table = answer::candidates_frame(&self.spec, &answer.outcome)?;
        write_part(out, "candidates.parquet", &mut table, id)?;
        if let Some(mut front) = answer::front_frame(&self.spec, &answer.outcome)? {
            write_part(out, "front.parquet", &mut front, id)?;
        }
        let text = serde_json::to_string_pretty(&answer.optimum).expect("serialisable");
        Ok(self.folder.write(OPTIMUM, text.as_bytes())?)
    }
}

/// Refuses a drive the settings cannot take.
fn check_drive(spec: &OptimizeSpec, drive: Drive) -> Result<(), DesignLoopError> {
    if let Drive::Ask(n) = drive {
        if !(1..=MAX_ASK).contains(&n) {
            return Err(DesignLoopError::Setting(format!(
                "--ask {n}: give 1 to {MAX_ASK} proposals"
            )));
        }
    }
    if spec.surrogate == SurrogateKind::Quadratic {
        if let Some(what) = spec.needs_kriging() {
            return Err(DesignLoopError::Setting(format!(
                "{what} need {}",
                frontend().choice("surrogate", "kriging")
            )));
        }
        if drive.is_stepwise() {
            let stepwise = match frontend() {
                OptionStyle::Flag => "--ask, --tell and --resume drive",
                OptionStyle::Keyword => "resume=True drives",
            };
            return Err(DesignLoopError::Setting(format!(
                "{stepwise} the Kriging loop; add {} (or set optimize.surrogate)",
                frontend().choice("surrogate", "kriging")
            )));
        }
    }
    Ok(())
}
