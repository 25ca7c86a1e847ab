//! `gearsweep sensitivity STUDY`: Sobol indices of a Saltelli study's metrics, from its dataset.

use std::path::PathBuf;

use polars::prelude::*;
use serde::Serialize;

use gearsweep::dataset::{
    write_with, Dataset, DatasetError, OutputFolder, OutputKind, ReadPolicy, StudyFile,
};
use gearsweep::sensitivity::{morris_effects, sobol_indices, MorrisEffect, SobolIndices};
use gearsweep::study::{Sampling, Study};

use super::sensitivity_chart::{plot_effects, plot_family, plot_indices, FamilySeries};
use super::{CliError, SensitivityArgs};

/// Metrics analysed when none is named.
const DEFAULT_METRICS: [&str; 2] = ["dynamic_factor_max", "critical_margin"];

/// What a design gives for one metric.
#[derive(Serialize)]
#[serde(rename_all = "snake_case")]
enum Analysis {
    /// Saltelli: Sobol indices.
    Sobol(SobolIndices),
    /// Morris: elementary effects per axis.
    Morris(Vec<MorrisEffect>),
    /// An element of a vector metric without indices (e.g. no variance), and why.
    Undefined(String),
}

/// The indices of one metric, with what was left out.
#[derive(Serialize)]
struct MetricIndices {
    metric: String,
    /// The pattern (`amp_*`) a vector metric's element came from.
    #[serde(skip_serializing_if = "Option::is_none")]
    family: Option<String>,
    /// Variants whose run failed (any status but ok) or whose Floquet verdict is unstable:
    /// their Saltelli rows are dropped whole, their Morris steps lost.
    failed: usize,
    unstable: usize,
    #[serde(flatten)]
    analysis: Analysis,
}

/// The two designs this command reads.
#[derive(Clone, Copy)]
enum Design {
    Saltelli { seed: u64 },
    Morris { levels: u32, seed: u64 },
}

impl Design {
    /// Whose estimators the design feeds, for messages.
    fn name(self) -> &'static str {
        match self {
            Design::Saltelli { .. } => "Saltelli (Sobol indices)",
            Design::Morris { .. } => "Morris (elementary effects)",
        }
    }
}

pub fn run(args: &SensitivityArgs) -> Result<(), CliError> {
    let file = StudyFile::load(&args.study)?;
    let study = &file.study;
    let design = match study.sampling {
        Sampling::Saltelli { seed, .. } => Design::Saltelli { seed },
        Sampling::Morris { levels, seed, .. } => Design::Morris { levels, seed },
        _ => {
            return Err(CliError::Input(format!(
                "{}: sensitivity needs the Saltelli or the Morris design; set [sampling] method = \"saltelli\" (Sobol indices) or \"morris\" (elementary effects) with samples = N, then run it",
                args.study.display()
            )))
        }
    };
    if !(10..=100_000).contains(&args.bootstrap) {
        return Err(CliError::Input(
            "--bootstrap must be 10 to 100000 resamples".into(),
        ));
    }
    let data = args
        .data
        .clone()
        .unwrap_or_else(|| PathBuf::from(&study.output.dir));
    let dataset = Dataset::open(&data, &file, ReadPolicy::Complete).map_err(|e| match e {
        DatasetError::Incomplete { .. } => CliError::Input(format!(
            "{e}; the {} estimators need every run",
            design.name()
        )),
        e => e.into(),
    })?;
    if let Some(s) = dataset.manifest().shard {
        return Err(CliError::Input(format!(
            "{} is shard {} of {}; the indices need every variant: merge the shards with `gearsweep merge` and give the merged folder",
            data.display(),
            s.index,
            s.count
        )));
    }
    let out = args.out.clone().unwrap_or_else(|| data.join("sensitivity"));
    let folder = OutputFolder::claim(&out, OutputKind::Sensitivity, "--out")?;
    let frame = dataset.variants();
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
    let twice = args
        .metric
        .iter()
        .enumerate()
        .find(|(i, m)| args.metric[..*i].contains(m));
    if let Some((_, m)) = twice {
        return Err(CliError::Input(format!(
            "--metric {m} is given twice; name each metric once"
        )));
    }
    let requested: Vec<String> = if args.metric.is_empty() {
        DEFAULT_METRICS.map(String::from).to_vec()
    } else {
        args.metric.clone()
    };
    let metrics = expand_metrics(frame, &requested)?;
    let usable = dataset.usable()?;
    let (failed, unstable) = (usable.failed, usable.unstable);
    let mut results = Vec::new();
    for (metric, family) in metrics {
        let values = metric_values(&dataset, &metric, &usable.rows)?;
        let d = inputs.len();
        let analysis = match design {
            Design::Saltelli { seed } => match sobol_indices(&values, d, args.bootstrap, seed) {
                Ok(i) => Analysis::Sobol(i),
                // One element of a vector may have no variance; a named metric must.
                Err(e) if family.is_some() => Analysis::Undefined(e.to_string()),
                Err(e) => return Err(CliError::Input(format!("{metric}: {e}"))),
            },
            Design::Morris { levels, seed } => {
                Analysis::Morris(morris_effects(&values, d, levels, seed))
            }
        };
        results.push(MetricIndices {
            metric,
            family,
            failed,
            unstable,
            analysis,
        });
    }
    let body = serde_json::to_string_pretty(&serde_json::json!({
        "study": study.name,
        "variants": frame.height(),
        "inputs": inputs,
        "results": results,
    }))
    .expect("serialisable");
    // Files first: a reader that closes stdout early must not lose them.
    folder.replace_previous()?;
    folder.write("sensitivity.json", body.as_bytes())?;
    for r in results.iter().filter(|r| r.family.is_none()) {
        write_chart(&out, &args.study, &inputs, r)?;
    }
    for pattern in requested.iter().filter(|p| p.contains('*')) {
        write_family_chart(&out, &args.study, &inputs, pattern, &results)?;
    }
    eprintln!("wrote {}", out.display());
    if args.json {
        println!("{body}");
    } else {
        print_summary(study, &inputs, &results);
    }
    Ok(())
}

/// `sobol_<metric>.png` or `morris_<metric>.png`, written atomically.
fn write_chart(
    out: &std::path::Path,
    study: &std::path::Path,
    inputs: &[String],
    r: &MetricIndices,
) -> Result<(), CliError> {
    let (kind, foot) = match &r.analysis {
        Analysis::Undefined(_) => return Ok(()),
        Analysis::Sobol(i) => (
            "sobol",
            format!(
                "gearsweep sensitivity {}: {} base rows of {} used ({} failed and {} unstable variants, or no value: rows dropped), {} bootstrap resamples",
                study.display(),
                i.rows_used,
                i.rows_used + i.rows_dropped,
                r.failed,
                r.unstable,
                i.bootstrap
            ),
        ),
        Analysis::Morris(_) => (
            "morris",
            format!(
                "gearsweep sensitivity {}: Morris elementary effects, {} per whole axis range ({} failed and {} unstable variants' steps lost)",
                study.display(),
                r.metric,
                r.failed,
                r.unstable
            ),
        ),
    };
    let png = out.join(format!("{kind}_{}.png", r.metric));
    write_with(&png, |tmp| {
        match &r.analysis {
            Analysis::Sobol(i) => plot_indices(tmp, inputs, i, &r.metric, &foot),
            Analysis::Morris(e) => plot_effects(tmp, inputs, e, &r.metric, &foot),
            Analysis::Undefined(_) => Ok(()),
        }
        .map_err(|e| CliError::Internal(format!("plotting {}: {e}", png.display())))
    })
}

/// A vector metric's chart, `<sobol|morris>_<pattern with * as "all">.png`: per axis, its
/// total index (or mu*) across the elements.
fn write_family_chart(
    out: &std::path::Path,
    study: &std::path::Path,
    inputs: &[String],
    pattern: &str,
    results: &[MetricIndices],
) -> Result<(), CliError> {
    let members: Vec<&MetricIndices> = results
        .iter()
        .filter(|r| r.family.as_deref() == Some(pattern))
        .collect();
    let elements: Vec<String> = members.iter().map(|r| r.metric.clone()).collect();
    let mut kind = "sobol";
    let mut first = vec![vec![f64::NAN; elements.len()]; inputs.len()];
    let mut total = first.clone();
    for (e, r) in members.iter().enumerate() {
        for k in 0..inputs.len() {
            match &r.analysis {
                Analysis::Sobol(i) => {
                    first[k][e] = i.first[k].value;
                    total[k][e] = i.total[k].value;
                }
                Analysis::Morris(m) => {
                    kind = "morris";
                    first[k][e] = m[k].mu;
                    total[k][e] = m[k].mu_star;
                }
                Analysis::Undefined(_) => {}
            }
        }
    }
    let undefined = members
        .iter()
        .filter(|r| matches!(r.analysis, Analysis::Undefined(_)))
        .count();
    let foot = format!(
        "gearsweep sensitivity {} --metric '{pattern}': {} elements, one set of indices each ({undefined} without: no variance); values in sensitivity.json",
        study.display(),
        elements.len()
    );
    let name = pattern.replace('*', "all");
    let png = out.join(format!("{kind}_{name}.png"));
    let family = FamilySeries {
        elements: &elements,
        inputs,
        solid: &total,
        dashed: &first,
        morris: kind == "morris",
    };
    write_with(&png, |tmp| {
        plot_family(tmp, &family, pattern, &foot)
            .map_err(|e| CliError::Internal(format!("plotting {}: {e}", png.display())))
    })
}

/// The metrics asked for, each with the pattern it came from: a name containing `*` is a
/// vector metric, every numeric column it matches in dataset order.
fn expand_metrics(
    frame: &DataFrame,
    requested: &[String],
) -> Result<Vec<(String, Option<String>)>, CliError> {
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
            return Err(CliError::Input(format!("--metric '{name}' matches no numeric column of the dataset; a * stands for any characters (for example amp_*, mode*_hz, mode*_energy_mesh1)")));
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
fn metric_values(dataset: &Dataset, metric: &str, usable: &[bool]) -> Result<Vec<f64>, CliError> {
    let values = dataset.numeric(metric).map_err(|why| {
        CliError::Input(format!("{why}; name a numeric metric column (for example dynamic_factor_max, critical_margin, signal_rms, amp_f_m1)"))
    })?;
    Ok(values
        .iter()
        .zip(usable)
        .map(|(v, ok)| if *ok { v.unwrap_or(f64::NAN) } else { f64::NAN })
        .collect())
}

fn print_summary(study: &Study, inputs: &[String], results: &[MetricIndices]) {
    println!("gearsweep sensitivity: study '{}'", study.name);
    for r in results {
        match &r.analysis {
            Analysis::Sobol(i) => print_sobol(&r.metric, r.failed, r.unstable, inputs, i),
            Analysis::Morris(e) => print_morris(&r.metric, r.failed, r.unstable, inputs, e),
            Analysis::Undefined(why) => println!("{}: no indices: {why}", r.metric),
        }
    }
}

fn print_sobol(metric: &str, failed: usize, unstable: usize, inputs: &[String], i: &SobolIndices) {
    println!(
        "{metric}: {} base rows used of {}; {} dropped whole because a run failed ({failed} variants), was unstable ({unstable}) or has no value of the metric; variance {:.4e}",
        i.rows_used,
        i.rows_used + i.rows_dropped,
        i.rows_dropped,
        i.variance
    );
    if i.rows_dropped > 0 {
        println!("  the indices describe the rows kept, a biased sample of the design");
    }
    println!(
        "  {:<28} {:>26} {:>26}",
        "axis", "first order S_i [95 %]", "total ST_i [95 %]"
    );
    for (k, name) in inputs.iter().enumerate() {
        let (s, t) = (&i.first[k], &i.total[k]);
        println!(
            "  {name:<28} {:>7.3} [{:>7.3}, {:>7.3}] {:>7.3} [{:>7.3}, {:>7.3}]",
            s.value, s.low, s.high, t.value, t.low, t.high
        );
    }
}

fn print_morris(
    metric: &str,
    failed: usize,
    unstable: usize,
    inputs: &[String],
    e: &[MorrisEffect],
) {
    println!(
        "{metric}: Morris elementary effects per whole axis range ({failed} failed and {unstable} unstable variants; the steps around them are lost)"
    );
    println!(
        "  {:<28} {:>12} {:>12} {:>12} {:>8}",
        "axis", "mu*", "mu", "sigma", "effects"
    );
    for (name, x) in inputs.iter().zip(e) {
        println!(
            "  {name:<28} {:>12.4e} {:>12.4e} {:>12.4e} {:>8}",
            x.mu_star, x.mu, x.sigma, x.effects
        );
    }
}
