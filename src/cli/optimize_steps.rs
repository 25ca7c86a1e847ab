//! The Kriging loop's driving at the edge: on this machine with its state saved after every
//! round (`--resume` continues a killed run), or a round at a time as studies
//! (`--ask N` writes the next proposals as a study for `gearsweep run` or `slurm`,
//! `--tell DIR` reads its results and writes the round after). One state machine,
//! [`KrigingState`], drives both, so the two give the same designs for the same seed.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use gearsweep::optimize::ego::{Ask, KrigingState};
use gearsweep::optimize::search::FrequencyModel;
use gearsweep::optimize::{OptimizeSpec, Outcome, Sample};

use super::atomic::write_atomic;
use super::dataset::{self, VARIANTS};
use super::{CliError, OptimizeArgs};

/// The state file in the output folder.
pub const STATE_FILE: &str = "state.json";

/// What is saved: the loop's state and what it must be resumed with.
#[derive(Serialize, Deserialize)]
struct Saved {
    /// The study file's identity (text and inputs): a state is resumed only by its study.
    identity: String,
    /// Proposals per round (`optimize.batch` or `--ask N`).
    batch: usize,
    state: KrigingState,
}

/// How the loop is driven this time.
pub enum Drive {
    /// The whole loop here (`resume`: from the saved state).
    Local { resume: bool },
    /// Start, or go on from the saved state, and write the next proposals (`--ask N`).
    Ask,
    /// Tell the pending round's results from DIR, then write the next proposals.
    Tell(PathBuf),
}

impl Drive {
    pub fn of(args: &OptimizeArgs) -> Result<Drive, CliError> {
        match (args.ask, &args.tell, args.resume) {
            (Some(_), Some(_), _) => Err(CliError::Input(
                "--ask and --tell are two steps: --ask N --out DIR first, then run the proposals, then --tell DIR".into(),
            )),
            (_, Some(_), true) | (Some(_), _, true) => Err(CliError::Input(
                "--resume continues the loop run here; --ask and --tell keep their state in DIR already".into(),
            )),
            (Some(_), None, false) => Ok(Drive::Ask),
            (None, Some(dir), false) => Ok(Drive::Tell(dir.clone())),
            (None, None, resume) => Ok(Drive::Local { resume }),
        }
    }

    /// Whether this drive is a step of ask/tell (which the quadratic path has not).
    pub fn is_stepwise(&self) -> bool {
        !matches!(self, Drive::Local { resume: false })
    }
}

/// The parts of the loop the edge supplies.
pub struct Loop<'a> {
    pub spec: &'a OptimizeSpec,
    pub freq: &'a FrequencyModel<'a>,
    pub identity: &'a str,
    pub study_text: &'a str,
    pub out: &'a Path,
    pub quiet: bool,
}

impl Loop<'_> {
    /// Runs the drive: `Some(outcome)` when the loop has ended, `None` when proposals were
    /// written for the user to run.
    pub fn drive(
        &self,
        drive: &Drive,
        samples: Vec<Sample>,
        seed: u64,
        evaluate: &mut gearsweep::optimize::TrueModel,
    ) -> Result<Option<Outcome>, CliError> {
        let start =
            |samples| KrigingState::start(self.spec, samples, self.freq, seed).map_err(kriging_err);
        match drive {
            Drive::Local { resume } => {
                let mut state = match resume {
                    true => self.load(self.out)?,
                    false => start(samples)?,
                };
                let mut saved = Ok(());
                let stop = state
                    .run(self.spec, self.freq, evaluate, &mut |s| {
                        if saved.is_ok() {
                            saved = self.save(self.out, s);
                        }
                    })
                    .map_err(kriging_err)?;
                saved?;
                if !self.quiet {
                    eprintln!("  stopped: {}", stop.describe());
                }
                Ok(Some(state.outcome(self.spec, self.freq)))
            }
            Drive::Ask => {
                let state = match self.out.join(STATE_FILE).exists() {
                    true => self.load(self.out)?,
                    false => start(samples)?,
                };
                self.next(state)
            }
            Drive::Tell(dir) => {
                let mut state = self.load(dir)?;
                let Some((round, count)) =
                    state.pending.as_ref().map(|p| (p.round, p.proposals.len()))
                else {
                    return Err(CliError::Input(format!(
                        "{} has no round waiting for results; ask for one with --ask N --out {}",
                        dir.display(),
                        dir.display()
                    )));
                };
                let values = self.read_round(dir, round, count)?;
                state.tell(self.spec, &values).map_err(kriging_err)?;
                self.save(dir, &state)?;
                self.next(state)
            }
        }
    }

    /// Asks the next round and writes it as a study, or ends the loop.
    fn next(&self, mut state: KrigingState) -> Result<Option<Outcome>, CliError> {
        let ask = state.ask(self.spec, self.freq).map_err(kriging_err)?;
        self.save(self.out, &state)?;
        match ask {
            Ask::Stopped(stop) => {
                if !self.quiet {
                    eprintln!("  stopped: {}", stop.describe());
                }
                Ok(Some(state.outcome(self.spec, self.freq)))
            }
            Ask::Evaluate(points) => {
                let round = state.pending.as_ref().map_or(0, |p| p.round);
                let file = self.write_round(round, &points)?;
                println!(
                    "round {round}: {} proposals written to {}; run them with `gearsweep run {}` (or `gearsweep slurm`), then `gearsweep optimize STUDY --tell {}`",
                    points.len(),
                    file.display(),
                    file.display(),
                    self.out.display()
                );
                Ok(None)
            }
        }
    }

    fn save(&self, dir: &Path, state: &KrigingState) -> Result<(), CliError> {
        std::fs::create_dir_all(dir).map_err(|source| CliError::Io {
            context: format!("cannot create {}", dir.display()),
            source,
        })?;
        let saved = Saved {
            identity: self.identity.to_string(),
            batch: self.spec.kriging.batch,
            state: state.clone(),
        };
        let text = serde_json::to_string(&saved).expect("serialisable");
        write_atomic(&dir.join(STATE_FILE), text.as_bytes())
    }

    fn load(&self, dir: &Path) -> Result<KrigingState, CliError> {
        let path = dir.join(STATE_FILE);
        let text = std::fs::read_to_string(&path).map_err(|e| {
            CliError::Input(format!(
                "cannot read {}: {e}; there is nothing to resume (start without --resume/--tell)",
                path.display()
            ))
        })?;
        let saved: Saved = serde_json::from_str(&text).map_err(|e| {
            CliError::Input(format!("{} is not an optimiser state: {e}", path.display()))
        })?;
        if saved.identity != self.identity {
            return Err(CliError::Input(format!(
                "{} belongs to another study, or to this one before it was edited; start afresh with another --out",
                path.display()
            )));
        }
        if saved.batch != self.spec.kriging.batch {
            return Err(CliError::Input(format!(
                "{} was made with batches of {}, not {}; give the same --ask N or optimize.batch",
                path.display(),
                saved.batch,
                self.spec.kriging.batch
            )));
        }
        Ok(saved.state)
    }

    /// The study of round `round`'s designs: the user's study with its axes replaced by one
    /// coupled axis listing every design (and under tolerances every scenario), on a grid, into
    /// `OUT/round-K`.
    fn write_round(&self, round: usize, points: &[Vec<f64>]) -> Result<PathBuf, CliError> {
        if !self.spec.discrete.iter().all(|d| !d.keys.is_empty()) {
            return Err(CliError::Input(
                "--ask writes designs as a study of listed key values, which a model choice is not; run the loop here (without --ask)".into(),
            ));
        }
        let designs = KrigingState::designs(self.spec, points);
        // Each key once (a tolerance is often on a design variable). Overlapping keys are
        // all kept, in order: an alias then a key it sets gives each mesh its own value.
        let mut keys: Vec<gearsweep::model::ParamKey> = Vec::new();
        let every = self
            .spec
            .variables
            .iter()
            .map(|v| v.key)
            .chain(
                self.spec
                    .discrete
                    .iter()
                    .flat_map(|d| d.keys.iter().copied()),
            )
            .chain(
                self.spec
                    .tolerances
                    .iter()
                    .flat_map(|t| t.entries.iter().map(|e| e.key)),
            );
        for key in every {
            if !keys.contains(&key) {
                keys.push(key);
            }
        }
        let mut table: toml::Table = toml::from_str(self.study_text)
            .map_err(|e| CliError::Input(format!("the study no longer parses: {e}")))?;
        for section in ["axis", "sampling", "optimize", "intervals"] {
            table.remove(section);
        }
        let values: Vec<toml::Value> = designs
            .iter()
            .map(|p| {
                let row = keys.iter().map(|k| {
                    toml::Value::Float(k.value_key().get(p).expect("value keys have values"))
                });
                toml::Value::Array(row.collect())
            })
            .collect();
        let mut axis = toml::Table::new();
        let names = keys.iter().map(|k| toml::Value::String(k.name()));
        axis.insert("keys".into(), toml::Value::Array(names.collect()));
        axis.insert("values".into(), toml::Value::Array(values));
        table.insert(
            "axis".into(),
            toml::Value::Array(vec![toml::Value::Table(axis)]),
        );
        let mut sampling = toml::Table::new();
        sampling.insert("method".into(), "grid".into());
        table.insert("sampling".into(), toml::Value::Table(sampling));
        let data = self.round_dir(self.out, round);
        let output = table
            .entry("output")
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if let toml::Value::Table(o) = output {
            o.insert("dir".into(), data.display().to_string().into());
        }
        let file = self.out.join(format!("round-{round}.toml"));
        let text = toml::to_string(&table).expect("a table serialises");
        write_atomic(&file, text.as_bytes())?;
        Ok(file)
    }

    /// `OUT/round-K`, absolute so the study runs from any directory.
    fn round_dir(&self, out: &Path, round: usize) -> PathBuf {
        let dir = out.join(format!("round-{round}"));
        std::path::absolute(&dir).unwrap_or(dir)
    }

    /// The metric of every design of round `round` (`count` proposals), in the order asked
    /// (by variant index).
    fn read_round(
        &self,
        dir: &Path,
        round: usize,
        count: usize,
    ) -> Result<Vec<Option<f64>>, CliError> {
        let data = self.round_dir(dir, round);
        let parts = dataset::parts(&data.join(VARIANTS))?;
        let df = dataset::concat_parts(&parts)?.ok_or_else(|| {
            CliError::Input(format!(
                "{} holds no results; run `gearsweep run {}` first",
                data.display(),
                dir.join(format!("round-{round}.toml")).display()
            ))
        })?;
        let (usable, _, _) = dataset::usable_rows(&df)?;
        let metric = self.spec.metric.column();
        let y = dataset::f64_column(&df, &metric).map_err(CliError::Input)?;
        let index = dataset::f64_column(&df, "variant_index").map_err(CliError::Input)?;
        let expected = self.spec.tolerances.as_ref().map_or(1, |t| t.samples) * count;
        let mut values = vec![None; expected];
        let mut seen = vec![false; expected];
        for r in 0..df.height() {
            let Some(i) = index[r].map(|i| i as usize).filter(|i| *i < expected) else {
                continue;
            };
            seen[i] = true;
            values[i] = y[r].filter(|v| usable[r] && v.is_finite());
        }
        if let Some(missing) = seen.iter().position(|s| !s) {
            return Err(CliError::Input(format!(
                "{}: design {missing} of {expected} has no row; finish the run (gearsweep run --resume) before --tell",
                data.display()
            )));
        }
        Ok(values)
    }
}

fn kriging_err(e: gearsweep::optimize::kriging::KrigingError) -> CliError {
    CliError::Input(format!("optimisation failed: {e}"))
}
