//! `gearsweep sensitivity STUDY`: Sobol indices of a Saltelli study's metrics, from its dataset.

use std::path::PathBuf;

use polars::prelude::*;
use serde::Serialize;

use gearsweep::sensitivity::{morris_effects, sobol_indices, MorrisEffect, SobolIndices};
use gearsweep::study::{Sampling, Study};

use super::atomic::{write_atomic, write_with};
use super::dataset::{self, polars_err, VARIANTS};
use super::sensitivity_chart::{plot_effects, plot_indices};
use super::study_file::load;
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
}

/// The indices of one metric, with what was left out.
#[derive(Serialize)]
struct MetricIndices {
    metric: String,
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

pub fn run(args: &SensitivityArgs) -> Result<(), CliError> {
    super::dataset_dir::out_folder(args.out.as_deref())?;
    let (study, _) = load(&args.study)?;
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
    let frame = complete_frame(&study, &data)?;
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
    let metrics: Vec<String> = if args.metric.is_empty() {
        DEFAULT_METRICS.map(String::from).to_vec()
    } else {
        args.metric.clone()
    };
    let (usable, failed, unstable) = dataset::usable_rows(&frame)?;
    let mut results = Vec::new();
    for metric in &metrics {
        let values = metric_values(&frame, metric, &usable)?;
        let d = inputs.len();
        let analysis = match design {
            Design::Saltelli { seed } => Analysis::Sobol(
                sobol_indices(&values, d, args.bootstrap, seed)
                    .map_err(|e| CliError::Input(format!("{metric}: {e}")))?,
            ),
            Design::Morris { levels, seed } => {
                Analysis::Morris(morris_effects(&values, d, levels, seed))
            }
        };
        results.push(MetricIndices {
            metric: metric.to_string(),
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
    if args.json {
        println!("{body}");
    } else {
        print_summary(&study, &inputs, &results);
    }
    let out = args.out.clone().unwrap_or_else(|| data.join("sensitivity"));
    std::fs::create_dir_all(&out).map_err(|source| CliError::Io {
        context: format!("cannot create {}", out.display()),
        source,
    })?;
    write_atomic(&out.join("sensitivity.json"), body.as_bytes())?;
    for r in &results {
        write_chart(&out, &args.study, &inputs, r)?;
    }
    eprintln!("wrote {}", out.display());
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
        }
        .map_err(|e| CliError::Internal(format!("plotting {}: {e}", png.display())))
    })
}

/// Every variant of the study, in index order; an incomplete dataset is refused.
fn complete_frame(study: &Study, data: &std::path::Path) -> Result<DataFrame, CliError> {
    let parts = dataset::parts(&data.join(VARIANTS))?;
    let Some(frame) = dataset::concat_parts(&parts)? else {
        return Err(CliError::Input(format!(
            "{} holds no results; run the study first with `gearsweep run`",
            data.join(VARIANTS).display()
        )));
    };
    let frame = frame
        .sort(["variant_index"], SortMultipleOptions::default())
        .map_err(polars_err("sorting by variant_index"))?;
    let expected = study.variant_count();
    let index: Vec<Option<u64>> = frame
        .column("variant_index")
        .and_then(|c| c.u64().cloned())
        .map_err(polars_err("variant_index column"))?
        .iter()
        .collect();
    let complete = index.len() as u64 == expected
        && index.iter().enumerate().all(|(i, v)| *v == Some(i as u64));
    if !complete {
        return Err(CliError::Input(format!(
            "{} holds {} of the study's {expected} variants; the Saltelli estimators need every run: finish it with `gearsweep run` (it resumes)",
            data.display(),
            index.len()
        )));
    }
    Ok(frame)
}

/// The metric's column with unusable rows as NaN.
fn metric_values(frame: &DataFrame, metric: &str, usable: &[bool]) -> Result<Vec<f64>, CliError> {
    let column = frame
        .column(metric)
        .map_err(|_| CliError::Input(format!("the dataset has no column '{metric}'; name a numeric metric column (for example dynamic_factor_max, critical_margin, signal_rms, amp_f_m1)")))?;
    if !(column.dtype().is_primitive_numeric() || column.dtype().is_bool()) {
        return Err(CliError::Input(format!(
            "column '{metric}' holds {}, not numbers; name a numeric metric column",
            column.dtype()
        )));
    }
    let values = column
        .cast(&DataType::Float64)
        .map_err(|_| CliError::Input(format!("column '{metric}' is not numeric")))?;
    let values = values.f64().map_err(polars_err("metric column"))?;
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
