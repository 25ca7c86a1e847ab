//! `gearsweep slurm`: a study as a Slurm job array and a merge job chained after it
//! ([`gearsweep::command::slurm`]); `--submit` hands the scripts to `sbatch`.

use std::path::Path;

use gearsweep::command::slurm::{quoted, write_scripts, SlurmJob, SlurmRequest};
use gearsweep::dataset::StudyFile;

use super::{CliError, SlurmArgs};

/// A path as a shell word, for the commands printed to paste.
fn shown(path: &Path) -> String {
    quoted(&path.to_string_lossy())
}

pub fn run(args: &SlurmArgs) -> Result<(), CliError> {
    let file = StudyFile::load(&args.study)?;
    let binary = std::env::current_exe().map_err(|source| CliError::Io {
        context: "cannot find the gearsweep binary's own path".into(),
        source,
    })?;
    let request = SlurmRequest {
        tasks: args.tasks,
        cpus_per_task: args.cpus_per_task,
        partition: args.partition.clone(),
        time: args.time.clone(),
        out: args.out.clone(),
        binary,
    };
    let job = write_scripts(&file, &request)?;
    println!(
        "gearsweep slurm: study '{}', {} variants in {} tasks of {} CPUs",
        job.study, job.variants, job.tasks, job.cpus_per_task
    );
    println!(
        "scripts: {} and {}",
        job.array.display(),
        job.merge.display()
    );
    if args.submit {
        submit(&job)
    } else {
        print_manual(&job);
        Ok(())
    }
}

/// The two commands that submit the scripts by hand.
fn print_manual(job: &SlurmJob) {
    println!("submit with:");
    println!("  id=$(sbatch --parsable {})", shown(&job.array));
    println!(
        "  sbatch --dependency=afterok:$id --kill-on-invalid-dep=yes {}",
        shown(&job.merge)
    );
    println!(
        "results: {} (merged), logs in {}",
        job.out.display(),
        job.logs.display()
    );
}

/// Submits the array and the merge chained after it, and says how to rerun a task.
fn submit(job: &SlurmJob) -> Result<(), CliError> {
    let ids = job.submit()?;
    let (array_id, merge_id) = (ids.array_job, ids.merge_job);
    println!(
        "submitted array job {array_id} ({} tasks) and merge job {merge_id} (afterok:{array_id})",
        job.tasks
    );
    println!(
        "results: {} (merged when job {merge_id} ends), shards in {}/shard=I, logs in {}",
        job.out.display(),
        job.out.display(),
        job.logs.display()
    );
    println!(
        "a failed task I: sbatch --array=I {} then sbatch --dependency=afterok:<its id> {}",
        shown(&job.array),
        shown(&job.merge)
    );
    Ok(())
}
