//! `gearsweep sensitivity STUDY`: the indices of a Saltelli or Morris study's metrics
//! ([`gearsweep::driver::sensitivity`]), written, drawn and printed.

use gearsweep::dataset::{write_with, OutputFolder, OutputKind, StudyFile};
use gearsweep::driver::sensitivity::{
    data_dir, design_of, sensitivity, Analysis, MetricIndices, SensitivityRequest,
};
use gearsweep::sensitivity::{MorrisEffect, SobolIndices};
use gearsweep::study::Study;

use super::sensitivity_chart::{plot_effects, plot_family, plot_indices, FamilySeries};
use super::{CliError, SensitivityArgs};

pub fn run(args: &SensitivityArgs) -> Result<(), CliError> {
    let file = StudyFile::load(&args.study)?;
    let request = SensitivityRequest {
        data: args.data.clone(),
        metrics: args.metric.clone(),
        bootstrap: args.bootstrap,
    };
    design_of(&file)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| data_dir(&file, &request).join("sensitivity"));
    let folder = OutputFolder::claim(&out, OutputKind::Sensitivity, "--out")?;
    let answer = sensitivity(&file, &request)?;
    let body = serde_json::to_string_pretty(&answer).expect("serialisable");
    // Files first: a reader that closes stdout early must not lose them.
    folder.replace_previous()?;
    folder.write("sensitivity.json", body.as_bytes())?;
    let (inputs, results) = (&answer.inputs, &answer.results);
    for r in results.iter().filter(|r| r.family.is_none()) {
        write_chart(&out, &args.study, inputs, r)?;
    }
    for pattern in args.metric.iter().filter(|p| p.contains('*')) {
        write_family_chart(&out, &args.study, inputs, pattern, results)?;
    }
    eprintln!("wrote {}", out.display());
    if args.json {
        println!("{body}");
    } else {
        print_summary(&file.study, inputs, results);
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
