//! Sensitivity indices of a study's metrics from its dataset: the Saltelli design's Sobol
//! indices or the Morris design's elementary effects, each metric (or each element of a vector
//! metric named by a pattern) with the rows it could not use.

use std::path::PathBuf;

use polars::prelude::*;
use serde::Serialize;

use crate::dataset::{Dataset, DatasetError, ReadPolicy, StudyFile};
use crate::sensitivity::{morris_effects, sobol_indices, MorrisEffect, SobolIndices};
use crate::study::Sampling;

use super::DesignLoopError;

/// Metrics analysed when none is named.
pub const DEFAULT_METRICS: [&str; 2] = ["dynamic_factor_max", "critical_margin"];
/// Bootstrap resamples allowed.
pub const BOOTSTRAP: [usize; 2] = [10, 100_000];

/// What to analyse.
#[derive(Debug, Clone)]
pub struct SensitivityRequest {
    /// The study's dataset (default: its `[output] dir`).
    pub data: Option<PathBuf>,
    /// Metric columns, `*` patterns for vector metrics (default [`DEFAULT_METRICS`]).
    pub metrics: Vec<String>,
    /// Bootstrap resamples of the Sobol indices' intervals.
    pub bootstrap: usize,
}

/// The indices of every metric asked for.
#[derive(Debug, Serialize)]
pub struct SensitivityAnswer {
    pub study: String,
    /// Variants read.
    pub variants: usize,
    /// The study's axes, the inputs the indices are of.
    pub inputs: Vec<String>,
    pub results: Vec<MetricIndices>,
}

/// What a design gives for one metric.
#[derive(Debug, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Analysis {
    /// Saltelli: Sobol indices.
    Sobol(SobolIndices),
    /// Morris: elementary effects per axis.
    Morris(Vec<MorrisEffect>),
    /// An element of a vector metric without indices (e.g. no variance), and why.
    Undefined(String),
}

/// The indices of one metric, with what was left out.
#[derive(Debug, Serialize)]
pub struct MetricIndices {
    pub metric: String,
    /// The pattern (`amp_*`) a vector metric's element came from.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub family: Option<String>,
    /// Variants whose run failed (any status but ok) or whose Floquet verdict is unstable:
    /// their Saltelli rows are dropped whole, their Morris steps lost.
    pub failed: usize,
    pub unstable: usize,
    #[serde(flatten)]
    pub analysis: Analysis,
}

/// The two designs this command reads.
#[derive(Debug, Clone, Copy)]
pub enum Design {
    Saltelli { seed: u64 },
    Morris { levels: u32, seed: u64 },
}

impl Design {
    /// Whose estimators the design feeds, for messages.
    pub fn name(self) -> &'static str {
        match self {
            Design::Saltelli { .. } => "Saltelli (Sobol indices)",
            Design::Morris { .. } => "Morris (elementary effects)",
        }
    }
}

/// The design of a study's sampling, or why it has none the indices can be computed from.
pub(crate) fn design_of(file: &StudyFile) -> Result<Design, DesignLoopError> {
    match file.study.sampling {
        Sampling::Saltelli { seed, .. } => Ok(Design::Saltelli { seed }),
        Sampling::Morris { levels, seed, .. } => Ok(Design::Morris { levels, seed }),
        _ => Err(DesignLoopError::Setting(format!(
            "{}: sensitivity needs the Saltelli or the Morris design; set [sampling] method = \"saltelli\" (Sobol indices) or \"morris\" (elementary effects) with samples = N, then run it",
            file.path.display()
        ))),
    }
}

/// The study's dataset folder for `req`.
pub(crate) fn data_dir(file: &StudyFile, req: &SensitivityRequest) -> PathBuf {
    req.data
        .clone()
        .unwrap_or_else(|| PathBuf::from(&file.study.output.dir))
}

/// The indices of `req`'s metrics from the complete, unsharded dataset of `file`'s study.
pub fn sensitivity(
    file: &StudyFile,
    req: &SensitivityRequest,
) -> Result<SensitivityAnswer, DesignLoopError> {
    let design = design_of(file)?;
    if !(BOOTSTRAP[0]..=BOOTSTRAP[1]).contains(&req.bootstrap) {
        return Err(DesignLoopError::Setting(format!(
            "--bootstrap must be {} to {} resamples",
            BOOTSTRAP[0], BOOTSTRAP[1]
        )));
    }
    if let Some((_, m)) = req
        .metrics
        .iter()
        .enumerate()
        .find(|(i, m)| req.metrics[..*i].contains(m))
    {
        return Err(DesignLoopError::Setting(format!(
            "--metric {m} is given twice; name each metric once"
        )));
    }
    let data = data_dir(file, req);
    let dataset = Dataset::open(&data, file, ReadPolicy::Complete).map_err(|e| match e {
        DatasetError::Incomplete { .. } => DesignLoopError::Setting(format!(
            "{e}; the {} estimators need every run",
            design.name()
        )),
        e => e.into(),
    })?;
    if let Some(s) = dataset.manifest().shard {
        return Err(DesignLoopError::Setting(format!(
            "{} is shard {} of {}; the indices need every variant: merge the shards with `gearsweep merge` and give the merged folder",
            data.display(),
            s.index,
            s.count
        )));
    }
    let study = &file.study;
    let inputs: Vec<String> = study
        .axes
        .iter()
        .map(|a| {
            a.keys
                .iter()
                .map(|k| k.name())
                .collect::<Vec<_>>()
                .join("+")
        })
        .collect();
    let requested: Vec<String> = if req.metrics.is_empty() {
        DEFAULT_METRICS.map(String::from).to_vec()
    } else {
        req.metrics.clone()
    };
    let metrics = expand_metrics(dataset.variants(), &requested)?;
    let usable = dataset.usable()?;
    let mut results = Vec::new();
    for (metric, family) in metrics {
        let values = metric_values(&dataset, &metric, &usable.rows)?;
        let d = inputs.len();
        // A column with no value at all (no mode ever critical, say) has no indices; its rows
        // did not fail. A default metric is then skipped and said so, a named one refused.
        if values.iter().all(|v| !v.is_finite()) {
            let why = format!(
                "{metric} has no finite value in any of the {} usable rows: it is undefined for this study",
                usable.rows.iter().filter(|u| **u).count()
            );
            if !req.metrics.is_empty() && family.is_none() {
                return Err(DesignLoopError::Setting(format!(
                    "{why}; name another metric"
                )));
            }
            results.push(MetricIndices {
                metric,
                family,
                failed: usable.failed,
                unstable: usable.unstable,
                analysis: Analysis::Undefined(why),
            });
            continue;
        }
        let analysis = match design {
            Design::Saltelli { seed } => match sobol_indices(&values, d, req.bootstrap, seed) {
                Ok(i) => Analysis::Sobol(i),
                // One element of a vector may have no variance; a named metric must.
                Err(e) if family.is_some() => Analysis::Undefined(e.to_string()),
                Err(e) => return Err(DesignLoopError::Setting(format!("{metric}: {e}"))),
            },
            Design::Morris { levels, seed } => {
                Analysis::Morris(morris_effects(&values, d, levels, seed))
            }
        };
        results.push(MetricIndices {
            metric,
            family,
            failed: usable.failed,
            unstable: usable.unstable,
            analysis,
        });
    }
    Ok(SensitivityAnswer {
        study: study.name.clone(),
        variants: dataset.rows(),
        inputs,
        results,
    })
}

/// The metrics asked for, each with the pattern it came from: a name containing `*` is a
/// vector metric, every numeric column it matches in dataset order.
fn expand_metrics(
    frame: &DataFrame,
    requested: &[String],
) -> Result<Vec<(String, Option<String>)>, DesignLoopError> {
    let mut out = Vec::new();
    for name in requested {
        if !name.contains('*') {
            out.push((name.clone(), None));
            continue;
        }
        let matched: Vec<String> = frame
            .columns()
            .iter()
            .filter(|c| c.dtype().is_primitive_numeric() && glob_match(name, c.name()))
            .map(|c| c.name().to_string())
            .collect();
        if matched.is_empty() {
            return Err(DesignLoopError::Setting(format!("--metric '{name}' matches no numeric column of the dataset; a * stands for any characters (for example amp_*, mode*_hz, mode*_energy_mesh1)")));
        }
        out.extend(matched.into_iter().map(|m| (m, Some(name.clone()))));
    }
    Ok(out)
}

/// Whether `text` matches `pattern`, where `*` stands for any run of characters.
fn glob_match(pattern: &str, text: &str) -> bool {
    let parts: Vec<&str> = pattern.split('*').collect();
    let (first, last) = (parts[0], parts[parts.len() - 1]);
    if !text.starts_with(first) || text.len() < first.len() + last.len() || !text.ends_with(last) {
        return false;
    }
    let mut rest = &text[first.len()..text.len() - last.len()];
    for part in &parts[1..parts.len() - 1] {
        match rest.find(part) {
            Some(at) => rest = &rest[at + part.len()..],
            None => return false,
        }
    }
    true
}

/// The metric's column with unusable rows as NaN.
fn metric_values(
    dataset: &Dataset,
    metric: &str,
    usable: &[bool],
) -> Result<Vec<f64>, DesignLoopError> {
    let values = dataset.numeric(metric).map_err(|why| {
        DesignLoopError::Setting(format!("{why}; name a numeric metric column (for example dynamic_factor_max, critical_margin, signal_rms, amp_f_m1)"))
    })?;
    Ok(values
        .iter()
        .zip(usable)
        .map(|(v, ok)| if *ok { v.unwrap_or(f64::NAN) } else { f64::NAN })
        .collect())
}
