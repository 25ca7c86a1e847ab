//! The worker pool of `run` and `optimize`.

use super::CliError;

/// Most worker threads: more than any machine has cores is a typo.
pub(super) const MAX_THREADS: usize = 1024;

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
