//! `gearsweep sensitivity STUDY`: the indices of a Saltelli or Morris study's metrics
//! ([`gearsweep::design_loop::sensitivity`]), written, drawn and printed.

use gearsweep::command::sensitivity::run_and_write;
use gearsweep::dataset::StudyFile;
use gearsweep::design_loop::sensitivity::{Analysis, MetricIndices, SensitivityRequest};
use gearsweep::sensitivity::{MorrisEffect, SobolIndices};
use gearsweep::study::Study;

use super::{CliError, SensitivityArgs};

pub fn run(args: &SensitivityArgs) -> Result<(), CliError> {
    let file = StudyFile::load(&args.study)?;
    let request = SensitivityRequest {
        data: args.data.clone(),
        metrics: args.metric.clone(),
        bootstrap: args.bootstrap,
    };
    // Files first: a reader that closes stdout early must not lose them.
    let written = run_and_write(&file, &request, args.out.clone())?;
    eprintln!("wrote {}", written.out.display());
    if args.json {
        println!("{}", written.json);
    } else {
        let answer = &written.answer;
        print_summary(&file.study, &answer.inputs, &answer.results);
    }
    Ok(())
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
