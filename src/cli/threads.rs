//! The worker pool of `run` and `optimize`, and the output-folder check every command shares.

use super::CliError;

/// Most worker threads: more than any machine has cores is a typo.
const MAX_THREADS: usize = 1024;

/// Refuses an `--out` that names an existing file (exit 2), before anything runs.
pub fn out_folder(out: Option<&std::path::Path>) -> Result<(), CliError> {
    match out {
        Some(dir) if dir.exists() && !dir.is_dir() => Err(CliError::Input(format!(
            "--out {} is a file, not a folder; choose a folder",
            dir.display()
        ))),
        _ => Ok(()),
    }
}

/// A pool of `threads` workers (all logical CPUs by default).
pub fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool, CliError> {
    let threads =
        threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if threads == 0 || threads > MAX_THREADS {
        return Err(CliError::Input(format!(
            "--threads {threads} must be between 1 and {MAX_THREADS}"
        )));
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| CliError::Internal(e.to_string()))
}
