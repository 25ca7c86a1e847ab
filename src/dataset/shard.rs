//! Which slice of a study a `run` covers: from `--shard I/N`, a Slurm array task's variables,
//! or a Kubernetes Indexed Job's completion index with an explicit count.

use std::fmt;

use super::DatasetError;

/// Where the shard came from, named in the run's log.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShardSource {
    Flag,
    SlurmArray,
    KubernetesIndex,
}

/// The I-th of N disjoint slices (0-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: u64,
    pub count: u64,
    pub source: ShardSource,
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let from = match self.source {
            ShardSource::Flag => "--shard",
            ShardSource::SlurmArray => "SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT",
            ShardSource::KubernetesIndex => "JOB_COMPLETION_INDEX and --shard-count",
        };
        write!(f, "shard {} of {} (from {from})", self.index, self.count)
    }
}

fn number(name: &str, text: &str) -> Result<u64, DatasetError> {
    text.trim()
        .parse()
        .map_err(|_| DatasetError::Shard(format!("{name} = '{text}' is not a whole number")))
}

/// Resolves the shard: `--shard` first, then Slurm's array variables (the index made 0-based
/// with SLURM_ARRAY_TASK_MIN, so `--array=1-4` works too), then JOB_COMPLETION_INDEX, which
/// needs `--shard-count` since a Kubernetes pod is not told the Job's completions. `env` reads
/// an environment variable.
pub fn resolve(
    flag: Option<&str>,
    count: Option<u64>,
    env: impl Fn(&str) -> Option<String>,
) -> Result<Option<Shard>, DatasetError> {
    let check = |index: u64, n: u64, source: ShardSource, text: &str| {
        if n == 0 || index >= n {
            return Err(DatasetError::Shard(format!(
                "shard {text} is not I/N with 0 <= I < N (for example 0/4)"
            )));
        }
        if let Some(c) = count.filter(|c| *c != n) {
            return Err(DatasetError::Shard(format!(
                "--shard-count {c} disagrees with the {n} shards of {text}"
            )));
        }
        Ok(Some(Shard {
            index,
            count: n,
            source,
        }))
    };
    if let Some(text) = flag {
        let bad = || {
            DatasetError::Shard(format!(
                "shard '{text}' is not I/N with 0 <= I < N (for example 0/4)"
            ))
        };
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let (i, n): (u64, u64) = (
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        return check(i, n, ShardSource::Flag, &format!("'{text}'"));
    }
    if let (Some(id), Some(n)) = (env("SLURM_ARRAY_TASK_ID"), env("SLURM_ARRAY_TASK_COUNT")) {
        let (id, n) = (
            number("SLURM_ARRAY_TASK_ID", &id)?,
            number("SLURM_ARRAY_TASK_COUNT", &n)?,
        );
        let min = match env("SLURM_ARRAY_TASK_MIN") {
            Some(m) => number("SLURM_ARRAY_TASK_MIN", &m)?,
            None => 0,
        };
        let index = id.checked_sub(min).ok_or_else(|| {
            DatasetError::Shard(format!(
                "SLURM_ARRAY_TASK_ID {id} is below SLURM_ARRAY_TASK_MIN {min}"
            ))
        })?;
        return check(
            index,
            n,
            ShardSource::SlurmArray,
            &format!("task {id} of a {n}-task Slurm array"),
        );
    }
    if let Some(i) = env("JOB_COMPLETION_INDEX") {
        let index = number("JOB_COMPLETION_INDEX", &i)?;
        let Some(n) = count else {
            return Err(DatasetError::Shard(
                "JOB_COMPLETION_INDEX is set but the shard count is not: pass --shard-count N, N the Indexed Job's completions".into(),
            ));
        };
        return check(
            index,
            n,
            ShardSource::KubernetesIndex,
            &format!("completion index {index} of {n}"),
        );
    }
    if let Some(n) = count {
        return Err(DatasetError::Shard(format!(
            "--shard-count {n} needs a shard index: --shard I/{n}, a Slurm array task or JOB_COMPLETION_INDEX"
        )));
    }
    Ok(None)
}

/// Variant indices [lo, hi) of `shard` of a study of `total` variants.
pub(crate) fn slice(total: u64, shard: Option<Shard>) -> (u64, u64) {
    match shard {
        None => (0, total),
        Some(s) => {
            let at = |k: u64| (u128::from(total) * u128::from(k) / u128::from(s.count)) as u64;
            (at(s.index), at(s.index + 1))
        }
    }
}
