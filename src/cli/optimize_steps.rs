//! The Kriging loop's driving at the edge: on this machine with its state saved after every
//! round (`--resume` continues a killed run), or a round at a time as studies
//! (`--ask N` writes the next proposals as a study for `gearsweep run` or `slurm`,
//! `--tell DIR` reads its results and writes the round after). One state machine,
//! [`KrigingState`], drives both, so the two give the same designs for the same seed.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use gearsweep::dataset::folder::STATE_FILE;
use gearsweep::dataset::{Dataset, DatasetError, OutputFolder, ReadPolicy, StudyFile};
use gearsweep::model::ParamKey;
use gearsweep::optimize::ego::{Ask, KrigingState};
use gearsweep::optimize::search::FrequencyModel;
use gearsweep::optimize::{OptimizeSpec, Outcome, Sample};

use super::{CliError, OptimizeArgs};

/// The answer's file; its presence says a loop finished.
const OPTIMUM: &str = "optimum.json";

/// What is saved: the loop's state and what it must be resumed with.
#[derive(Serialize, Deserialize)]
struct Saved {
    /// The study file's identity (text and inputs): a state is resumed only by its study.
    identity: String,
    /// Proposals per round (`optimize.batch` or `--ask N`): every round of a loop asks as
    /// many, so `--tell` and `--resume` take it from here.
    batch: usize,
    /// The identity of the pending round's study (`round-K.toml`) as `--ask` wrote it.
    #[serde(default)]
    round_identity: Option<String>,
    state: KrigingState,
}

/// Reads the saved state of `folder`, if it holds one, checked to be `file`'s.
fn read_saved(folder: &OutputFolder, file: &StudyFile) -> Result<Option<Saved>, CliError> {
    let path = folder.path(STATE_FILE);
    if !path.exists() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&path)
        .map_err(|e| CliError::Input(format!("cannot read {}: {e}", path.display())))?;
    let saved: Saved = serde_json::from_str(&text).map_err(|e| {
        CliError::Input(format!("{} is not an optimiser state: {e}", path.display()))
    })?;
    if saved.identity != file.identity {
        return Err(CliError::Input(format!(
            "{} belongs to another study, or to this one before it was edited; start afresh with another --out",
            path.display()
        )));
    }
    Ok(Some(saved))
}

/// Applies the output-folder rule of each drive and returns the batch size the loop runs
/// with. A fresh loop replaces a finished one's outputs whole and refuses to discard an
/// unfinished one; `--resume` and `--tell` go on with the saved state and its batch; `--ask`
/// starts a loop or asks its next round.
pub fn prepare_folder(
    folder: &OutputFolder,
    drive: &Drive,
    file: &StudyFile,
    ask: Option<usize>,
    batch: usize,
) -> Result<usize, CliError> {
    let saved = read_saved(folder, file)?;
    let nothing = |what: &str| {
        CliError::Input(format!(
            "{} holds no optimiser state ({STATE_FILE}); there is nothing to {what}: start without --resume or --tell (--ask N --out DIR starts an ask/tell loop)",
            folder.dir().display()
        ))
    };
    match (drive, saved) {
        (Drive::Local { resume: false }, saved) => {
            if saved.is_some() && !folder.has(OPTIMUM) {
                return Err(DatasetError::Unfinished {
                    dir: folder.dir().to_path_buf(),
                }
                .into());
            }
            folder.replace_previous()?;
            Ok(batch)
        }
        (Drive::Local { resume: true }, s) => Ok(s.ok_or_else(|| nothing("resume"))?.batch),
        (Drive::Tell(_), s) => Ok(s.ok_or_else(|| nothing("tell"))?.batch),
        (Drive::Ask, None) => {
            folder.replace_previous()?;
            Ok(ask.unwrap_or(batch))
        }
        (Drive::Ask, Some(s)) => match ask {
            Some(n) if n != s.batch => Err(CliError::Input(format!(
                "{} holds an ask/tell loop of {} proposals per round; ask its next round with --ask {} (or start another loop in another --out)",
                folder.dir().display(),
                s.batch,
                s.batch
            ))),
            _ => Ok(s.batch),
        },
    }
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
    pub folder: &'a OutputFolder,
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
                    true => self.load()?.state,
                    false => start(samples)?,
                };
                let mut saved = Ok(());
                let stop = state
                    .run(self.spec, self.freq, evaluate, &mut |s| {
                        if saved.is_ok() {
                            saved = self.save(s, None);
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
                let state = match self.folder.has(STATE_FILE) {
                    true => self.load()?.state,
                    false => start(samples)?,
                };
                self.next(state)
            }
            Drive::Tell(dir) => {
                let saved = self.load()?;
                let mut state = saved.state;
                let Some((round, points)) = state.pending.as_ref().map(|p| {
                    (
                        p.round,
                        p.proposals.iter().map(|x| x.u.clone()).collect::<Vec<_>>(),
                    )
                }) else {
                    return Err(CliError::Input(format!(
                        "{} has no round waiting for results; ask for one with --ask N --out {}",
                        dir.display(),
                        dir.display()
                    )));
                };
                let values = self.read_round(round, &points, saved.round_identity.as_deref())?;
                state.tell(self.spec, &values).map_err(kriging_err)?;
                self.save(&state, None)?;
                self.next(state)
            }
        }
    }

    /// Asks the next round and writes it as a study, or ends the loop.
    fn next(&self, mut state: KrigingState) -> Result<Option<Outcome>, CliError> {
        let ask = state.ask(self.spec, self.freq).map_err(kriging_err)?;
        match ask {
            Ask::Stopped(stop) => {
                self.save(&state, None)?;
                if !self.quiet {
                    eprintln!("  stopped: {}", stop.describe());
                }
                Ok(Some(state.outcome(self.spec, self.freq)))
            }
            Ask::Evaluate(points) => {
                let round = state.pending.as_ref().map_or(0, |p| p.round);
                let (file, identity) = self.write_round(round, &points)?;
                self.save(&state, Some(identity))?;
                let out = self.folder.dir().display();
                println!(
                    "round {round}: {} proposals written to {}; run them with `gearsweep run {}` (or `gearsweep slurm`), then `gearsweep optimize STUDY --tell {out}`",
                    points.len(),
                    file.display(),
                    file.display(),
                );
                Ok(None)
            }
        }
    }

    fn save(&self, state: &KrigingState, round_identity: Option<String>) -> Result<(), CliError> {
        let saved = Saved {
            identity: self.identity.to_string(),
            batch: self.spec.kriging.batch,
            round_identity,
            state: state.clone(),
        };
        let text = serde_json::to_string(&saved).expect("serialisable");
        Ok(self.folder.write(STATE_FILE, text.as_bytes())?)
    }

    fn load(&self) -> Result<Saved, CliError> {
        let path = self.folder.path(STATE_FILE);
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
        Ok(saved)
    }

    /// The keys a round's study lists, each once, in order (a tolerance is often on a design
    /// variable). Overlapping keys are all kept: an alias then a key it sets gives each mesh
    /// its own value.
    fn round_keys(&self) -> Vec<ParamKey> {
        let spec = self.spec;
        let every = spec
            .variables
            .iter()
            .map(|v| v.key)
            .chain(spec.discrete.iter().flat_map(|d| d.keys.iter().copied()))
            .chain(
                spec.tolerances
                    .iter()
                    .flat_map(|t| t.entries.iter().map(|e| e.key)),
            );
        let mut keys: Vec<ParamKey> = Vec::new();
        for key in every {
            if !keys.contains(&key) {
                keys.push(key);
            }
        }
        keys
    }

    /// The study of round `round`'s designs: the user's study with its axes replaced by one
    /// coupled axis listing every design (and under tolerances every scenario), on a grid, into
    /// `OUT/round-K`. Returns its path and identity.
    fn write_round(
        &self,
        round: usize,
        points: &[Vec<f64>],
    ) -> Result<(PathBuf, String), CliError> {
        if !self.spec.discrete.iter().all(|d| !d.keys.is_empty()) {
            return Err(CliError::Input(
                "--ask writes designs as a study of listed key values, which a model choice is not; run the loop here (without --ask)".into(),
            ));
        }
        let designs = KrigingState::designs(self.spec, points);
        let keys = self.round_keys();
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
        let data = self.round_dir(round);
        let output = table
            .entry("output")
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if let toml::Value::Table(o) = output {
            o.insert("dir".into(), data.display().to_string().into());
        }
        let name = format!("round-{round}.toml");
        let text = toml::to_string(&table).expect("a table serialises");
        let file = self.folder.path(&name);
        let identity = StudyFile::parse(&file, text.clone(), self.folder.dir())?.identity;
        self.folder.write(&name, text.as_bytes())?;
        Ok((file, identity))
    }

    /// `OUT/round-K`, absolute so the study runs from any directory.
    fn round_dir(&self, round: usize) -> PathBuf {
        let dir = self.folder.path(&format!("round-{round}"));
        std::path::absolute(&dir).unwrap_or(dir)
    }

    /// The metric of every design of round `round` (the proposals `points`), in the order
    /// asked (by variant index). The round's study must be the one `--ask` wrote, its dataset
    /// complete and that study's, and every row's design keys the values asked.
    fn read_round(
        &self,
        round: usize,
        points: &[Vec<f64>],
        asked: Option<&str>,
    ) -> Result<Vec<Option<f64>>, CliError> {
        let toml = self.folder.path(&format!("round-{round}.toml"));
        let file = StudyFile::load(&toml)?;
        if asked.is_some_and(|id| id != file.identity) {
            return Err(CliError::Input(format!(
                "{} is not the study --ask wrote for round {round} (it was edited since); its results cannot be told. Restore it, or start the loop afresh in another --out",
                toml.display()
            )));
        }
        let data = self.round_dir(round);
        let dataset = Dataset::open(&data, &file, ReadPolicy::Complete).map_err(|e| match e {
            DatasetError::NotADataset { .. } | DatasetError::Incomplete { .. } => CliError::Input(format!(
                "{e}; run round {round} with `gearsweep run {}` (or `gearsweep slurm` and `merge`) before --tell",
                toml.display()
            )),
            e => e.into(),
        })?;
        let designs = KrigingState::designs(self.spec, points);
        let expected = designs.len();
        if dataset.rows() != expected {
            return Err(CliError::Input(format!(
                "{}: {} rows, but round {round} asked for {expected} designs",
                data.display(),
                dataset.rows()
            )));
        }
        let usable = dataset.usable()?.rows;
        let y = dataset.numeric(&self.spec.metric.column())?;
        let index = dataset.numeric("variant_index")?;
        let keys: Vec<(ParamKey, Vec<Option<f64>>)> = self
            .round_keys()
            .into_iter()
            .map(|k| Ok((k, dataset.numeric(&k.value_key().name())?)))
            .collect::<Result<_, DatasetError>>()?;
        let mut values = vec![None; expected];
        for r in 0..dataset.rows() {
            let i = index[r].map_or(usize::MAX, |i| i as usize);
            let Some(design) = designs.get(i) else {
                return Err(CliError::Input(format!(
                    "{}: variant {i} is none of the round's {expected} designs",
                    data.display()
                )));
            };
            for (k, column) in &keys {
                let asked = k.value_key().get(design);
                if column[r] != asked {
                    return Err(CliError::Input(format!(
                        "{}: variant {i} has {} = {}, but round {round} asked for {}; these results are not the round's",
                        data.display(),
                        k.value_key().name(),
                        column[r].map_or("nothing".into(), |v| format!("{v}")),
                        asked.map_or("nothing".into(), |v| format!("{v}")),
                    )));
                }
            }
            values[i] = y[r].filter(|v| usable[r] && v.is_finite());
        }
        Ok(values)
    }
}

fn kriging_err(e: gearsweep::optimize::kriging::KrigingError) -> CliError {
    CliError::Input(format!("optimisation failed: {e}"))
}
