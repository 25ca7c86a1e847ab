//! A study as a Slurm job array (one shard per task) and a merge job chained after it with
//! `afterok`: the scripts, plain sbatch files a user can read, edit and resubmit, written into
//! `OUT/slurm/`, and their submission with `sbatch`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::json;

use crate::dataset::folder::check_folder;
use crate::dataset::{DatasetError, Manifest, OutputFolder, OutputKind, StudyFile};
use crate::runner::MAX_THREADS;

use super::CommandError;

/// Where the scripts, the job ids and the task logs go, under the results directory.
pub const SLURM_DIR: &str = "slurm";

/// The job array asked for.
#[derive(Debug, Clone, PartialEq)]
pub struct SlurmRequest {
    /// Array tasks: the study is cut into this many shards, one per task.
    pub tasks: u64,
    /// CPUs of each task; its run uses as many threads (default 1).
    pub cpus_per_task: u32,
    /// Slurm partition (default: the cluster's).
    pub partition: Option<String>,
    /// Time limit of each task in Slurm's form (default: the partition's).
    pub time: Option<String>,
    /// Results directory, on a file system every node sees (default: the study's output.dir).
    pub out: Option<PathBuf>,
    /// The gearsweep binary the tasks run.
    pub binary: PathBuf,
}

/// The scripts written, and where everything goes.
#[derive(Debug)]
pub struct SlurmJob {
    pub study: String,
    pub variants: u64,
    pub tasks: u64,
    pub cpus_per_task: u32,
    pub array: PathBuf,
    pub merge: PathBuf,
    pub logs: PathBuf,
    /// The results folder (merged).
    pub out: PathBuf,
    folder: OutputFolder,
}

/// The two jobs submitted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Submitted {
    pub array_job: u64,
    pub merge_job: u64,
}

/// Single-quotes `text` for bash.
pub fn quoted(text: &str) -> String {
    format!("'{}'", text.replace('\'', r"'\''"))
}

fn absolute(path: &Path, what: &str) -> Result<PathBuf, CommandError> {
    Ok(std::path::absolute(path).map_err(DatasetError::io(format!(
        "cannot resolve the {what} {}",
        path.display()
    )))?)
}

/// Checks `req` for `file`'s study and writes the array and merge scripts.
pub fn write_scripts(file: &StudyFile, req: &SlurmRequest) -> Result<SlurmJob, CommandError> {
    let study = &file.study;
    let variants = study.variant_count();
    check(req, variants)?;
    let out = req
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(&study.output.dir));
    let out = absolute(&out, "output directory")?;
    // #SBATCH lines are not parsed by a shell: no quoting can carry these characters, and
    // Slurm expands `%` in --output.
    if let Some(c) = out
        .to_string_lossy()
        .chars()
        .find(|c| c.is_whitespace() || c.is_control() || "%'\"\\".contains(*c))
    {
        return Err(CommandError::option(
            "out",
            format!(
                "'{}' contains {c:?}, which #SBATCH --output cannot take; choose another folder",
                out.display()
            ),
        ));
    }
    let study_path = absolute(&file.path, "study file")?;
    check_results_folder(&out)?;
    let folder = OutputFolder::claim(&out.join(SLURM_DIR), OutputKind::Slurm, "--out")?;
    let dir = folder.dir().to_path_buf();
    folder.create_subfolder("logs")?;
    let (array, merge) = scripts(req, &study.name, variants, &study_path, &out);
    folder.write("array.sbatch", array.as_bytes())?;
    folder.write("merge.sbatch", merge.as_bytes())?;
    Ok(SlurmJob {
        study: study.name.clone(),
        variants,
        tasks: req.tasks,
        cpus_per_task: req.cpus_per_task,
        array: dir.join("array.sbatch"),
        merge: dir.join("merge.sbatch"),
        logs: dir.join("logs"),
        out,
        folder,
    })
}

/// The job-array and merge scripts for `study` (absolute), results in `out` (absolute).
fn scripts(
    req: &SlurmRequest,
    name: &str,
    variants: u64,
    study: &Path,
    out: &Path,
) -> (String, String) {
    let logs = out.join(SLURM_DIR).join("logs");
    let mut common = String::new();
    if let Some(p) = &req.partition {
        let _ = writeln!(common, "#SBATCH --partition={p}");
    }
    if let Some(t) = &req.time {
        let _ = writeln!(common, "#SBATCH --time={t}");
    }
    let (bin, study_q, out_q) = (
        quoted(&req.binary.to_string_lossy()),
        quoted(&study.to_string_lossy()),
        quoted(&out.to_string_lossy()),
    );
    let n = req.tasks;
    let array = format!(
        "#!/bin/bash\n\
         # gearsweep slurm: study '{name}', {variants} variants in {n} array tasks, one shard each.\n\
         # A failed task can be run again alone (it resumes its shard): sbatch --array=I {array_path}\n\
         #SBATCH --job-name=gearsweep-{name}\n\
         #SBATCH --array=0-{last}\n\
         #SBATCH --cpus-per-task={cpus}\n\
         #SBATCH --output={logs}/array-%A_%a.out\n\
         {common}\
         set -euo pipefail\n\
         exec {bin} run {study_q} --out {out_q} --shard \"${{SLURM_ARRAY_TASK_ID}}/{n}\" \
         --threads \"${{SLURM_CPUS_PER_TASK:-{cpus}}}\" --resume\n",
        array_path = out.join(SLURM_DIR).join("array.sbatch").display(),
        last = n - 1,
        cpus = req.cpus_per_task,
        logs = logs.display(),
    );
    let merge = format!(
        "#!/bin/bash\n\
         # gearsweep slurm: merges the {n} shards of study '{name}' once every array task succeeded.\n\
         #SBATCH --job-name=gearsweep-{name}-merge\n\
         #SBATCH --cpus-per-task=1\n\
         #SBATCH --output={logs}/merge-%j.out\n\
         {common}\
         set -euo pipefail\n\
         exec {bin} merge {out_q}\n",
        logs = logs.display(),
    );
    (array, merge)
}

/// Refuses a directive value Slurm would misread (it is written into `#SBATCH` lines).
fn directive(
    name: &'static str,
    value: &str,
    allowed: impl Fn(char) -> bool,
) -> Result<(), CommandError> {
    if value.is_empty() || !value.chars().all(allowed) {
        return Err(CommandError::option(
            name,
            format!("'{value}' is not a Slurm {name}; use letters, digits and . _ - , : only"),
        ));
    }
    Ok(())
}

/// Refuses task counts, CPUs, partitions and times that would break the scripts.
fn check(req: &SlurmRequest, variants: u64) -> Result<(), CommandError> {
    if req.tasks == 0 || req.tasks > variants {
        return Err(CommandError::option(
            "tasks",
            format!(
                "{} must be between 1 and the study's {variants} variants",
                req.tasks
            ),
        ));
    }
    if req.cpus_per_task == 0 || req.cpus_per_task as usize > MAX_THREADS {
        return Err(CommandError::option(
            "cpus_per_task",
            format!(
                "{} must be between 1 and {MAX_THREADS} (each task runs with as many threads)",
                req.cpus_per_task
            ),
        ));
    }
    if let Some(p) = &req.partition {
        directive("partition", p, |c| {
            c.is_ascii_alphanumeric() || "._-,".contains(c)
        })?;
    }
    if let Some(t) = &req.time {
        if !is_slurm_time(t) {
            return Err(CommandError::option(
                "time",
                format!("'{t}' is not a Slurm time limit; give minutes, MM:SS, HH:MM:SS, D-HH, D-HH:MM or D-HH:MM:SS (for example 2:00:00)"),
            ));
        }
    }
    Ok(())
}

/// Whether `t` is one of sbatch's time formats (`M`, `M:S`, `H:M:S`, `D-H`, `D-H:M`,
/// `D-H:M:S`), every field digits, the limit above zero.
fn is_slurm_time(t: &str) -> bool {
    let (days, clock) = match t.split_once('-') {
        Some((d, c)) => (Some(d), c),
        None => (None, t),
    };
    let fields: Vec<&str> = clock.split(':').collect();
    let digits = |f: &str| !f.is_empty() && f.len() <= 6 && f.bytes().all(|b| b.is_ascii_digit());
    let shape = match days {
        Some(d) => digits(d) && (1..=3).contains(&fields.len()),
        None => (1..=3).contains(&fields.len()),
    };
    let nonzero = t.bytes().any(|b| (b'1'..=b'9').contains(&b));
    shape && fields.iter().all(|f| digits(f)) && nonzero
}

/// Refuses a results folder the array cannot fill: a file, foreign files, or an unsharded
/// run's results (the tasks write shard=I folders beside them, and merge would refuse them).
fn check_results_folder(out: &Path) -> Result<(), CommandError> {
    check_folder(out, OutputKind::Dataset, "--out")?;
    match Manifest::read(out)? {
        Some(m) if m.merged_from_shards.is_none() => Err(CommandError::option(
            "out",
            format!("{} holds the results of an unsharded run of '{}'; a job array writes shard=I folders that could never be merged there: choose another folder", out.display(), m.study),
        )),
        _ => Ok(()),
    }
}

/// Why `sbatch` failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SbatchError {
    #[error("cannot run sbatch (is this a Slurm login node? without --submit the scripts are written for you to submit): {0}")]
    Start(#[source] std::io::Error),
    #[error("sbatch {args} failed: {stderr}")]
    Failed { args: String, stderr: String },
    #[error("sbatch printed '{0}', not a job id")]
    NoJobId(String),
}

/// `sbatch --parsable ARGS`: the job id it prints ("id" or "id;cluster").
fn sbatch(args: &[&str]) -> Result<u64, SbatchError> {
    let output = Command::new("sbatch")
        .arg("--parsable")
        .args(args)
        .output()
        .map_err(SbatchError::Start)?;
    let stdout = String::from_utf8_lossy(&output.stdout);
    if !output.status.success() {
        return Err(SbatchError::Failed {
            args: args.join(" "),
            stderr: String::from_utf8_lossy(&output.stderr).trim().to_string(),
        });
    }
    let id = stdout.trim().split(';').next().unwrap_or_default();
    id.parse()
        .map_err(|_| SbatchError::NoJobId(stdout.trim().to_string()))
}

impl SlurmJob {
    /// Submits the array, then the merge chained after it, and records both ids in
    /// `slurm/jobs.json`.
    pub fn submit(&self) -> Result<Submitted, CommandError> {
        let array_job = sbatch(&[&self.array.to_string_lossy()])?;
        let dependency = format!("--dependency=afterok:{array_job}");
        let merge_job = sbatch(&[
            &dependency,
            "--kill-on-invalid-dep=yes",
            &self.merge.to_string_lossy(),
        ])?;
        let jobs = json!({
            "study": self.study,
            "tasks": self.tasks,
            "array_job_id": array_job,
            "merge_job_id": merge_job,
            "array_script": self.array,
            "merge_script": self.merge,
            "results": self.out,
        });
        let text = serde_json::to_string_pretty(&jobs).expect("json");
        self.folder.write("jobs.json", text.as_bytes())?;
        Ok(Submitted {
            array_job,
            merge_job,
        })
    }
}
