//! `gearsweep slurm`: a study as a Slurm job array (one shard per task) and a merge job chained
//! after it with `afterok`. The scripts are plain sbatch files a user can read, edit and
//! resubmit; `--submit` hands them to `sbatch`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::json;

use gearsweep::dataset::folder::check_folder;
use gearsweep::dataset::{Manifest, OutputFolder, OutputKind, StudyFile};

use super::threads::MAX_THREADS;
use super::{CliError, SlurmArgs};

/// Where the scripts, the job ids and the task logs go, under the results directory.
const SLURM_DIR: &str = "slurm";

/// Single-quotes `text` for bash.
/// A path as a shell word, for the commands printed to paste.
fn shown(path: &Path) -> String {
    quoted(&path.to_string_lossy())
}

fn quoted(text: &str) -> String {
    format!("'{}'", text.replace('\'', r"'\''"))
}

fn absolute(path: &Path, what: &str) -> Result<PathBuf, CliError> {
    std::path::absolute(path).map_err(|source| CliError::Io {
        context: format!("cannot resolve the {what} {}", path.display()),
        source,
    })
}

/// Refuses a directive value Slurm would misread (it is written into `#SBATCH` lines).
fn directive(name: &str, value: &str, allowed: impl Fn(char) -> bool) -> Result<(), CliError> {
    if value.is_empty() || !value.chars().all(allowed) {
        return Err(CliError::Input(format!(
            "--{name} '{value}' is not a Slurm {name}; use letters, digits and . _ - , : only"
        )));
    }
    Ok(())
}

/// The two scripts for a study.
pub struct Scripts {
    pub array: String,
    pub merge: String,
}

/// Writes the job-array and merge scripts for the study `study` (absolute) of `variants`
/// variants, results in `out` (absolute), running `binary`.
pub fn scripts(
    args: &SlurmArgs,
    name: &str,
    variants: u64,
    binary: &Path,
    study: &Path,
    out: &Path,
) -> Scripts {
    let logs = out.join(SLURM_DIR).join("logs");
    let mut common = String::new();
    if let Some(p) = &args.partition {
        let _ = writeln!(common, "#SBATCH --partition={p}");
    }
    if let Some(t) = &args.time {
        let _ = writeln!(common, "#SBATCH --time={t}");
    }
    let (bin, study_q, out_q) = (
        quoted(&binary.to_string_lossy()),
        quoted(&study.to_string_lossy()),
        quoted(&out.to_string_lossy()),
    );
    let n = args.tasks;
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
        cpus = args.cpus_per_task,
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
    Scripts { array, merge }
}

/// `sbatch --parsable ARGS`: the job id it prints ("id" or "id;cluster").
fn sbatch(args: &[&str]) -> Result<u64, CliError> {
    let output = Command::new("sbatch")
        .arg("--parsable")
        .args(args)
        .output()
        .map_err(|source| CliError::Io {
            context: "cannot run sbatch (is this a Slurm login node? without --submit the scripts are written for you to submit)".into(),
            source,
        })?;
    let stdout = String::from_utf8_lossy(&output.stdout);
    if !output.status.success() {
        return Err(CliError::Internal(format!(
            "sbatch {} failed: {}",
            args.join(" "),
            String::from_utf8_lossy(&output.stderr).trim()
        )));
    }
    let id = stdout.trim().split(';').next().unwrap_or_default();
    id.parse().map_err(|_| {
        CliError::Internal(format!("sbatch printed '{}', not a job id", stdout.trim()))
    })
}

pub fn run(args: &SlurmArgs) -> Result<(), CliError> {
    let file = StudyFile::load(&args.study)?;
    let study = &file.study;
    let variants = study.variant_count();
    check_args(args, variants)?;
    let out = absolute(
        &args
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from(&study.output.dir)),
        "output directory",
    )?;
    // #SBATCH lines are not parsed by a shell: no quoting can carry these characters, and
    // Slurm expands `%` in --output.
    if let Some(c) = out
        .to_string_lossy()
        .chars()
        .find(|c| c.is_whitespace() || c.is_control() || "%'\"\\".contains(*c))
    {
        return Err(CliError::Input(format!(
            "the output directory '{}' contains {c:?}, which #SBATCH --output cannot take; choose another --out",
            out.display()
        )));
    }
    let study_path = absolute(&args.study, "study file")?;
    let binary = std::env::current_exe().map_err(|source| CliError::Io {
        context: "cannot find the gearsweep binary's own path".into(),
        source,
    })?;
    check_results_folder(&out)?;
    let scripts = scripts(args, &study.name, variants, &binary, &study_path, &out);
    let folder = OutputFolder::claim(&out.join(SLURM_DIR), OutputKind::Slurm, "--out")?;
    let dir = folder.dir().to_path_buf();
    std::fs::create_dir_all(dir.join("logs")).map_err(|source| CliError::Io {
        context: format!("cannot create {}", dir.join("logs").display()),
        source,
    })?;
    let paths = Written {
        array: dir.join("array.sbatch"),
        merge: dir.join("merge.sbatch"),
        logs: dir.join("logs"),
        out,
    };
    folder.write("array.sbatch", scripts.array.as_bytes())?;
    folder.write("merge.sbatch", scripts.merge.as_bytes())?;
    println!(
        "gearsweep slurm: study '{}', {variants} variants in {} tasks of {} CPUs",
        study.name, args.tasks, args.cpus_per_task
    );
    println!(
        "scripts: {} and {}",
        paths.array.display(),
        paths.merge.display()
    );
    if args.submit {
        submit(args, &study.name, &paths, &folder)
    } else {
        print_manual(&paths);
        Ok(())
    }
}

/// Where the scripts, logs and results are.
struct Written {
    array: PathBuf,
    merge: PathBuf,
    logs: PathBuf,
    out: PathBuf,
}

/// Refuses task counts, CPUs, partitions and times that would break the scripts.
fn check_args(args: &SlurmArgs, variants: u64) -> Result<(), CliError> {
    if args.tasks == 0 || args.tasks > variants {
        return Err(CliError::Input(format!(
            "--tasks {} must be between 1 and the study's {variants} variants",
            args.tasks
        )));
    }
    if args.cpus_per_task == 0 || args.cpus_per_task as usize > MAX_THREADS {
        return Err(CliError::Input(format!(
            "--cpus-per-task {} must be between 1 and {MAX_THREADS} (each task runs with as many threads)",
            args.cpus_per_task
        )));
    }
    if let Some(p) = &args.partition {
        directive("partition", p, |c| {
            c.is_ascii_alphanumeric() || "._-,".contains(c)
        })?;
    }
    if let Some(t) = &args.time {
        if !is_slurm_time(t) {
            return Err(CliError::Input(format!(
                "--time '{t}' is not a Slurm time limit; give minutes, MM:SS, HH:MM:SS, D-HH, D-HH:MM or D-HH:MM:SS (for example 2:00:00)"
            )));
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
fn check_results_folder(out: &Path) -> Result<(), CliError> {
    check_folder(out, OutputKind::Dataset, "--out")?;
    match Manifest::read(out)? {
        Some(m) if m.merged_from_shards.is_none() => Err(CliError::Input(format!(
            "{} holds the results of an unsharded run of '{}'; a job array writes shard=I folders that could never be merged there: choose another --out",
            out.display(),
            m.study
        ))),
        _ => Ok(()),
    }
}

/// The two commands that submit the scripts by hand.
fn print_manual(paths: &Written) {
    println!("submit with:");
    println!("  id=$(sbatch --parsable {})", shown(&paths.array));
    println!(
        "  sbatch --dependency=afterok:$id --kill-on-invalid-dep=yes {}",
        shown(&paths.merge)
    );
    println!(
        "results: {} (merged), logs in {}",
        paths.out.display(),
        paths.logs.display()
    );
}

/// Submits the array, then the merge chained after it, and records both ids in jobs.json.
fn submit(
    args: &SlurmArgs,
    study: &str,
    paths: &Written,
    folder: &OutputFolder,
) -> Result<(), CliError> {
    let array_id = sbatch(&[&paths.array.to_string_lossy()])?;
    let dependency = format!("--dependency=afterok:{array_id}");
    let merge_id = sbatch(&[
        &dependency,
        "--kill-on-invalid-dep=yes",
        &paths.merge.to_string_lossy(),
    ])?;
    let jobs = json!({
        "study": study,
        "tasks": args.tasks,
        "array_job_id": array_id,
        "merge_job_id": merge_id,
        "array_script": paths.array,
        "merge_script": paths.merge,
        "results": paths.out,
    });
    let text = serde_json::to_string_pretty(&jobs).expect("json");
    folder.write("jobs.json", text.as_bytes())?;
    println!(
        "submitted array job {array_id} ({} tasks) and merge job {merge_id} (afterok:{array_id})",
        args.tasks
    );
    println!(
        "results: {} (merged when job {merge_id} ends), shards in {}/shard=I, logs in {}",
        paths.out.display(),
        paths.out.display(),
        paths.logs.display()
    );
    println!(
        "a failed task I: sbatch --array=I {} then sbatch --dependency=afterok:<its id> {}",
        shown(&paths.array),
        shown(&paths.merge)
    );
    Ok(())
}
