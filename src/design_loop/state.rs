//! The Kriging loop's driving: here with its state saved after every round (`--resume`
//! continues a killed run), or a round at a time as studies (`--ask N` writes the next
//! proposals as a study for `gearsweep run` or `slurm`, `--tell DIR` reads its results and
//! writes the round after). One state machine, [`KrigingState`], drives both, so the two give
//! the same designs for the same seed.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::dataset::folder::STATE_FILE;
use crate::dataset::{Dataset, DatasetError, OutputFolder, ReadPolicy, StudyFile};
use crate::model::ParamKey;
use crate::optimize::ego::{Ask, KrigingState};
use crate::optimize::search::FrequencyModel;
use crate::optimize::{OptimizeSpec, Outcome, Sample};

use super::DesignLoopError;
use crate::util::option_style::{frontend, OptionStyle};

/// The answer's file; its presence says an optimization finished.
pub const OPTIMUM: &str = "optimum.json";

/// What is saved: the loop's state and what it must be resumed with.
#[derive(Serialize, Deserialize)]
struct Saved {
    /// The study's loop identity ([`StudyFile::loop_identity`]): a state is resumed only by
    /// its study, whose rows and `[optimize]` (but for the budget) it was started with.
    identity: String,
    /// Proposals per round (`optimize.batch` or `--ask N`): every round of a loop asks as
    /// many, so `--tell` and `--resume` take it from here.
    batch: usize,
    /// The identity of the pending round's study (`round-K.toml`) as `--ask` wrote it.
    #[serde(default)]
    round_identity: Option<String>,
    /// The loop's settings ([`StudyFile::loop_content`]), to name what another study changed.
    #[serde(default)]
    settings: Option<toml::Table>,
    state: KrigingState,
}

/// What an optimization folder holds of a loop.
enum Held {
    Nothing,
    /// This study's loop (its rows and `[optimize]` but for the budget).
    Ours(Box<Saved>),
    /// Another study's loop, or this one's before an edit that makes it another loop: what
    /// differs, where the state tells it.
    Other(Option<String>),
}

/// Reads the saved state of `folder`, if it holds one, and whose it is.
fn read_held(folder: &OutputFolder, file: &StudyFile) -> Result<Held, DesignLoopError> {
    let Some(bytes) = folder.read(STATE_FILE)? else {
        return Ok(Held::Nothing);
    };
    let saved: Saved = serde_json::from_slice(&bytes).map_err(|e| DesignLoopError::State {
        path: folder.path(STATE_FILE),
        why: format!("is not an optimizer state ({e})"),
    })?;
    Ok(match file.made_loop(&saved.identity) {
        true => Held::Ours(Box::new(saved)),
        false => Held::Other(saved.settings.as_ref().map(|s| file.loop_difference(s))),
    })
}

/// The refusal of another loop's state where this one's is needed, naming what differs.
fn another_loop(folder: &OutputFolder, difference: Option<String>) -> DesignLoopError {
    let difference = difference.map_or(String::new(), |d| format!(" (first difference {d})"));
    DesignLoopError::State {
        path: folder.path(STATE_FILE),
        why: format!(
            "belongs to another study, or to this one before an edit of its rows or of [optimize] beyond its budget{difference}; batch, max_evaluations and ei_tolerance may change. Start afresh with another {}",
            frontend().name("out")
        ),
    }
}

/// Applies the output-folder rule of each drive and returns the batch size the loop runs
/// with. A fresh loop replaces a finished one's outputs whole (whoever's it was) and refuses
/// to discard an unfinished one; `--resume` goes on with the saved state under the study's
/// budget and batch `batch`; `--tell` with the batch of the round it tells; `--ask N` starts
/// a loop or asks its next round of N.
pub(crate) fn prepare_folder(
    folder: &OutputFolder,
    drive: &Drive,
    file: &StudyFile,
    batch: usize,
) -> Result<usize, DesignLoopError> {
    let held = read_held(folder, file)?;
    let finished = folder.has(OPTIMUM);
    let nothing = |what: &str| {
        DesignLoopError::State {
        path: folder.path(STATE_FILE),
        why: match frontend() {
            OptionStyle::Flag => format!("there is none, so nothing to {what}: start without --resume or --tell (--ask N --out DIR starts an ask/tell loop)"),
            OptionStyle::Keyword => format!("there is none, so nothing to {what}: start without resume=True"),
        },
    }
    };
    let unfinished = || -> DesignLoopError {
        DatasetError::Unfinished {
            dir: folder.dir().to_path_buf(),
        }
        .into()
    };
    match (drive, held) {
        (Drive::Local { resume: false }, Held::Ours(_) | Held::Other(_)) if !finished => {
            Err(unfinished())
        }
        (Drive::Local { resume: false }, _) => {
            folder.replace_previous()?;
            Ok(batch)
        }
        (Drive::Local { resume: true } | Drive::Tell, Held::Other(d)) => {
            Err(another_loop(folder, d))
        }
        (Drive::Local { resume: true }, Held::Ours(_)) => Ok(batch),
        (Drive::Local { resume: true }, Held::Nothing) => Err(nothing("resume")),
        (Drive::Tell, Held::Ours(s)) => Ok(s.batch),
        (Drive::Tell, Held::Nothing) => Err(nothing("tell")),
        (Drive::Ask(_), Held::Other(d)) if !finished => Err(another_loop(folder, d)),
        (Drive::Ask(n), Held::Nothing | Held::Other(_)) => {
            folder.replace_previous()?;
            Ok(*n)
        }
        (Drive::Ask(n), Held::Ours(s)) if s.state.pending.is_some() && *n != s.batch => {
            Err(DesignLoopError::Setting(format!(
                "{} has a round of {} proposals asked and not yet told; run it and tell its results (--tell {}), then ask {n}",
                folder.dir().display(),
                s.batch,
                folder.dir().display()
            )))
        }
        (Drive::Ask(n), Held::Ours(_)) => Ok(*n),
    }
}

/// How the loop is driven this time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Drive {
    /// The whole loop here (`resume`: from the saved state).
    Local { resume: bool },
    /// Start, or go on from the saved state, and write the next N proposals as a study.
    Ask(usize),
    /// Tell the pending round's results from its folder, then write the next proposals.
    Tell,
}

impl Drive {
    /// Whether this drive is a step of ask/tell or a resume (which the quadratic path has
    /// not).
    pub(crate) fn is_stepwise(&self) -> bool {
        !matches!(self, Drive::Local { resume: false })
    }
}

/// How a drive ended.
pub enum Driven {
    /// The loop has its answer.
    Ended(Box<Outcome>),
    /// Round `round`'s proposals were written as the study `file`, to be run by the user.
    Asked {
        round: usize,
        proposals: usize,
        file: PathBuf,
    },
}

/// The parts of the loop the edge supplies.
pub struct Loop<'a> {
    pub spec: &'a OptimizeSpec,
    pub freq: &'a FrequencyModel<'a>,
    pub file: &'a StudyFile,
    pub folder: &'a OutputFolder,
}

impl Loop<'_> {
    /// Runs the drive to its answer, or to proposals written for the user to run.
    pub fn drive(
        &self,
        drive: &Drive,
        samples: Vec<Sample>,
        seed: u64,
        evaluate: &mut crate::optimize::TrueModel,
    ) -> Result<Driven, DesignLoopError> {
        let start = |samples| KrigingState::start(self.spec, samples, self.freq, seed);
        match drive {
            Drive::Local { resume } => {
                let mut state = match resume {
                    true => self.load()?.state,
                    false => start(samples)?,
                };
                let mut saved = Ok(());
                // The stop reason is kept in the state, and so in the outcome.
                state.run(self.spec, self.freq, evaluate, &mut |s| {
                    if saved.is_ok() {
                        saved = self.save(s, None);
                    }
                })?;
                saved?;
                Ok(Driven::Ended(Box::new(state.outcome(self.spec, self.freq))))
            }
            Drive::Ask(_) => {
                let state = match self.folder.has(STATE_FILE) {
                    true => self.load()?.state,
                    false => start(samples)?,
                };
                self.next(state)
            }
            Drive::Tell => {
                let saved = self.load()?;
                let mut state = saved.state;
                let Some((round, points)) = state.pending.as_ref().map(|p| {
                    (
                        p.round,
                        p.proposals.iter().map(|x| x.u.clone()).collect::<Vec<_>>(),
                    )
                }) else {
                    let dir = self.folder.dir();
                    return Err(DesignLoopError::State {
                        path: self.folder.path(STATE_FILE),
                        why: format!(
                            "no round is waiting for results; ask for one with --ask N --out {}",
                            dir.display()
                        ),
                    });
                };
                let values = self.read_round(round, &points, saved.round_identity.as_deref())?;
                state.tell(self.spec, &values)?;
                self.save(&state, None)?;
                self.next(state)
            }
        }
    }

    /// Asks the next round and writes it as a study, or ends the loop.
    fn next(&self, mut state: KrigingState) -> Result<Driven, DesignLoopError> {
        let ask = state.ask(self.spec, self.freq)?;
        match ask {
            Ask::Stopped(_) => {
                self.save(&state, None)?;
                Ok(Driven::Ended(Box::new(state.outcome(self.spec, self.freq))))
            }
            Ask::Evaluate(points) => {
                let round = state.pending.as_ref().map_or(0, |p| p.round);
                let (file, identity) = self.write_round(round, &points)?;
                self.save(&state, Some(identity))?;
                Ok(Driven::Asked {
                    round,
                    proposals: points.len(),
                    file,
                })
            }
        }
    }

    fn save(
        &self,
        state: &KrigingState,
        round_identity: Option<String>,
    ) -> Result<(), DesignLoopError> {
        let saved = Saved {
            identity: self.file.loop_identity.clone(),
            settings: Some(self.file.loop_content.clone()),
            batch: self.spec.kriging.batch,
            round_identity,
            state: state.clone(),
        };
        let text = serde_json::to_string(&saved).expect("serialisable");
        Ok(self.folder.write(STATE_FILE, text.as_bytes())?)
    }

    /// This study's saved loop, checked and reopened where its stop no longer holds under
    /// the study's budget ([`KrigingState::restore`]).
    fn load(&self) -> Result<Saved, DesignLoopError> {
        match read_held(self.folder, self.file)? {
            Held::Ours(saved) => {
                let mut saved = *saved;
                saved.state.restore(self.spec, self.freq).map_err(|why| {
                    DesignLoopError::State {
                        path: self.folder.path(STATE_FILE),
                        why,
                    }
                })?;
                Ok(saved)
            }
            Held::Other(d) => Err(another_loop(self.folder, d)),
            Held::Nothing => Err(DesignLoopError::State {
                path: self.folder.path(STATE_FILE),
                why: format!(
                    "there is none, so nothing to resume (start without {})",
                    frontend().switch("resume")
                ),
            }),
        }
    }

    /// The keys a round's study lists ([`design_keys`]).
    fn round_keys(&self) -> Vec<ParamKey> {
        design_keys(self.spec)
    }

    /// The study of round `round`'s designs: the user's study with its axes replaced by one
    /// coupled axis listing every design (and under tolerances every scenario), on a grid, into
    /// `OUT/round-K`. Returns its path and identity.
    fn write_round(
        &self,
        round: usize,
        points: &[Vec<f64>],
    ) -> Result<(PathBuf, String), DesignLoopError> {
        if !self.spec.discrete.iter().all(|d| !d.keys.is_empty()) {
            return Err(DesignLoopError::Setting(
                "--ask writes designs as a study of listed key values, which a model choice is not; run the loop here (without --ask)".into(),
            ));
        }
        let designs = KrigingState::designs(self.spec, points);
        let keys = self.round_keys();
        let mut table: toml::Table = toml::from_str(&self.file.text)
            .map_err(|e| DesignLoopError::Setting(format!("the study no longer parses: {e}")))?;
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
    ) -> Result<Vec<Option<f64>>, DesignLoopError> {
        let toml = self.folder.path(&format!("round-{round}.toml"));
        let file = StudyFile::load(&toml)?;
        if asked.is_some_and(|id| !file.made(id)) {
            return Err(DesignLoopError::RoundEdited { path: toml, round });
        }
        let data = self.round_dir(round);
        let dataset = Dataset::open(&data, &file, ReadPolicy::Complete).map_err(|e| match e {
            DatasetError::NotADataset { .. } | DatasetError::Incomplete { .. } => {
                DesignLoopError::RoundNotRun {
                    why: e.to_string(),
                    round,
                    study: toml.clone(),
                }
            }
            e => e.into(),
        })?;
        let designs = KrigingState::designs(self.spec, points);
        let expected = designs.len();
        let not_the_round = |why: String| DesignLoopError::NotTheRound {
            dir: data.clone(),
            why,
        };
        if dataset.rows() != expected {
            return Err(not_the_round(format!(
                "{} rows, but round {round} asked for {expected} designs",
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
                return Err(not_the_round(format!(
                    "variant {i} is none of the round's {expected} designs"
                )));
            };
            for (k, column) in &keys {
                let asked = k.value_key().get(design);
                if column[r] != asked {
                    return Err(not_the_round(format!(
                        "variant {i} has {} = {}, but round {round} asked for {}",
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

/// The keys a design of `spec` is told by, each once, in order: the design variables, the
/// discrete variables' keys, the tolerances' keys (a tolerance is often on a design
/// variable). Overlapping keys are all kept: an alias then a key it sets gives each mesh its
/// own value.
pub(crate) fn design_keys(spec: &OptimizeSpec) -> Vec<ParamKey> {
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
