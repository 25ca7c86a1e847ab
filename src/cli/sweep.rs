//! `gearsweep check` and `run`: study files to Parquet datasets, across threads, resumable,
//! in shards.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};

use gearsweep::dataset::{
    DatasetWriter, OutputFolder, OutputKind, Resume, Shard, StudyFile, VARIANTS,
};
use gearsweep::runner::{run_study, Observer};
use gearsweep::study::{AxisDomain, Sampling, Study};
use gearsweep::variant_run::run_variant;

use super::{CliError, RunArgs};

/// Seconds between log lines when stderr is not a terminal.
const LOG_INTERVAL: Duration = Duration::from_secs(10);

pub fn check(path: &Path, estimate: bool) -> Result<(), CliError> {
    let file = StudyFile::load(path)?;
    let study = &file.study;
    println!("study '{}': {} variants", study.name, study.variant_count());
    if estimate {
        print_estimate(study);
    }
    if !study.description.is_empty() {
        println!("  {}", study.description);
    }
    let models: Vec<String> = study
        .base
        .models
        .choices()
        .iter()
        .map(|c| format!("{} = {}", c.policy(), c.value()))
        .collect();
    println!("base: preset {}; {}", study.preset, models.join(", "));
    let sampling = match study.sampling {
        Sampling::Grid => "full grid".to_string(),
        Sampling::LatinHypercube { samples, seed } => {
            format!("latin hypercube, {samples} samples, seed {seed}")
        }
        Sampling::Sobol { samples, seed } => format!("sobol, {samples} samples, seed {seed}"),
        Sampling::Random { samples, seed } => format!("random, {samples} samples, seed {seed}"),
        Sampling::Saltelli { base_samples, seed } => {
            format!("saltelli, {base_samples} base samples, seed {seed}")
        }
        Sampling::Morris {
            trajectories,
            levels,
            seed,
        } => format!("morris, {trajectories} trajectories on {levels} levels, seed {seed}"),
    };
    println!("sampling: {sampling}");
    for (i, a) in study.axes.iter().enumerate() {
        println!("axis {i}: {}: {}", a.name(), describe_domain(&a.domain));
    }
    let o = study.simulation.options();
    println!(
        "simulation: {} s, {} rtol {:e}, {} Hz, nfft {}, signal {}",
        o.t_end, o.method, o.rtol, o.sample_rate_hz, o.nfft, o.signal
    );
    let a = &study.analysis;
    println!(
        "analysis: steady state {:?}, stability {:?}, resonance margin {}",
        a.steady_state,
        a.stability,
        a.speed_range
            .map_or("at each variant's speed".to_string(), |r| format!(
                "over {}-{} rpm",
                r.min_rpm, r.max_rpm
            ))
    );
    if let Some(opt) = &study.optimize {
        println!("optimize: {}", describe_optimize(opt));
    }
    println!(
        "output: {} (spectra: {:?}, {} variants per part)",
        study.output.dir, study.output.spectra, study.output.chunk_size
    );
    Ok(())
}

/// Variants timed by `check --estimate`, spread over the study.
const TIMED_VARIANTS: u64 = 3;

/// Times a few variants (first, middle, last) and extrapolates to the whole study on all
/// logical CPUs. An estimate: variants near a resonance or unstable ones cost more or less.
fn print_estimate(study: &Study) {
    let n = study.variant_count();
    let picks: Vec<u64> = (0..TIMED_VARIANTS.min(n))
        .map(|k| k * (n - 1) / (TIMED_VARIANTS - 1).max(1))
        .collect();
    let started = Instant::now();
    for &i in &picks {
        run_variant(study, i);
    }
    let per_variant = started.elapsed().as_secs_f64() / picks.len() as f64;
    let threads = std::thread::available_parallelism().map_or(1, |t| t.get());
    let total = per_variant * n as f64 / threads as f64;
    println!(
        "estimate: {} on {threads} threads ({per_variant:.3} s per variant, timed on variants {picks:?}; approximate: variants differ)",
        duration(total)
    );
}

/// Seconds as s, min, h, days or years.
fn duration(s: f64) -> String {
    match s {
        s if s < 120.0 => format!("{s:.1} s"),
        s if s < 7200.0 => format!("{:.1} min", s / 60.0),
        s if s < 172_800.0 => format!("{:.1} h", s / 3600.0),
        s if s < 3.0e7 => format!("{:.1} days", s / 86_400.0),
        s => format!("{:.2e} years", s / 3.156e7),
    }
}

/// One line on an axis's values.
fn describe_domain(domain: &AxisDomain) -> String {
    match domain {
        AxisDomain::Points(p) if p.len() <= 6 => format!("{} values {:?}", p.len(), p),
        AxisDomain::Points(p) => {
            format!("{} values from {:?} to {:?}", p.len(), p[0], p[p.len() - 1])
        }
        AxisDomain::Profiles { profiles, .. } => {
            let names: Vec<String> = profiles.iter().map(|p| p.to_string()).collect();
            format!("{} profiles: {}", profiles.len(), names.join(", "))
        }
        AxisDomain::Models(choices) => {
            let names: Vec<&str> = choices.iter().map(|c| c.value()).collect();
            format!("{} models: {}", choices.len(), names.join(", "))
        }
        AxisDomain::Range {
            from,
            to,
            spacing,
            count,
        } => format!(
            "{from} to {to}, {spacing:?} spacing{}",
            count.map_or(String::new(), |c| format!(", {c} grid points"))
        ),
    }
}

/// One line on an `[optimize]` section.
fn describe_optimize(opt: &gearsweep::optimize::OptimizeSpec) -> String {
    let vars: Vec<String> = opt
        .variables
        .iter()
        .map(|v| format!("{} [{}, {}]", v.key, v.min, v.max))
        .chain(opt.discrete.iter().map(|d| {
            let levels: Vec<String> = (0..d.levels.len()).map(|i| d.label(i)).collect();
            format!("{} {{{}}}", d.name, levels.join(", "))
        }))
        .collect();
    let search = match opt.surrogate {
        gearsweep::optimize::SurrogateKind::Kriging => format!(
            "Kriging EGO, batches of {}, up to {} evaluations, EI tolerance {:e}",
            opt.kriging.batch, opt.kriging.max_evaluations, opt.kriging.ei_tolerance
        ),
        gearsweep::optimize::SurrogateKind::Quadratic => format!(
            "quadratic {:?} fit of {:?}, up to {} rounds",
            opt.convexity, opt.transform, opt.max_rounds
        ),
    };
    format!(
        "minimise {} over {}; {search}; margin {} from {} over {}-{} rpm; {} constraint(s)",
        opt.metric.column(),
        vars.join(", "),
        opt.resonance.margin,
        opt.resonance.orders.describe(),
        opt.resonance.range.min_rpm,
        opt.resonance.range.max_rpm,
        opt.constraints.len(),
    )
}

/// Progress on a terminal (a bar) or in a log (a line every LOG_INTERVAL).
struct Progress {
    bar: Option<ProgressBar>,
    quiet: bool,
    total: u64,
    done: u64,
    started: Instant,
    last_log: Instant,
}

impl Progress {
    fn new(total: u64, quiet: bool) -> Progress {
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let b = ProgressBar::new(total);
            b.set_style(
                ProgressStyle::with_template("{bar:40} {pos}/{len} variants  {per_sec}  ETA {eta}")
                    .expect("template")
                    .progress_chars("=> "),
            );
            b
        });
        Progress {
            bar,
            quiet,
            total,
            done: 0,
            started: Instant::now(),
            last_log: Instant::now(),
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

impl Observer for Progress {
    fn advanced(&mut self, n: u64) {
        self.done += n;
        if let Some(b) = &self.bar {
            b.inc(n);
        } else if !self.quiet
            && (self.last_log.elapsed() >= LOG_INTERVAL || self.done == self.total)
        {
            self.last_log = Instant::now();
            let rate = self.done as f64 / self.started.elapsed().as_secs_f64().max(1e-9);
            let eta = (self.total - self.done) as f64 / rate.max(1e-9);
            eprintln!(
                "gearsweep run: {}/{} variants ({:.1}%), {rate:.1}/s, ETA {eta:.0} s",
                self.done,
                self.total,
                100.0 * self.done as f64 / self.total.max(1) as f64
            );
        }
    }
}

pub fn run(args: &RunArgs) -> Result<(), CliError> {
    let file = StudyFile::load(&args.study)?;
    let study = &file.study;
    let shard =
        gearsweep::dataset::shard::resolve(args.shard.as_deref(), args.shard_count, |name| {
            std::env::var(name).ok()
        })?;
    let threads = args
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let pool = super::threads::thread_pool(Some(threads))?;
    let root = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(&study.output.dir));
    let resume = if args.resume {
        Resume::Continue
    } else {
        Resume::Refuse
    };
    let mut writer = DatasetWriter::open(&file, &root, shard, resume)?;
    // The base design's intervals are one answer per study: the first shard writes them.
    if let (Some(spec), None | Some(Shard { index: 0, .. })) = (&study.intervals, shard) {
        let found = gearsweep::intervals::answer(&study.base, spec)
            .map_err(|e| CliError::Input(format!("[intervals]: {e}")))?;
        let label = format!("study '{}', base design", study.name);
        let folder = OutputFolder::claim(&root.join("intervals"), OutputKind::Intervals, "--out")?;
        super::intervals::write_answer(&folder, &label, &found)?;
    }
    let (lo, hi) = writer.range();
    let already = writer.done_count();
    if !args.quiet {
        let which = shard.map_or(String::new(), |s| format!(" ({s}: variants {lo}..{hi})"));
        eprintln!(
            "gearsweep run: study '{}', {} variants{which}, {already} already done, {threads} threads, output {}",
            study.name,
            hi - lo,
            writer.dir().display()
        );
    }
    let mut progress = Progress::new(hi - lo - already, args.quiet);
    let summary = pool.install(|| run_study(study, (lo, hi), &mut writer, &mut progress))?;
    progress.finish();
    if !args.quiet {
        let secs = summary.seconds;
        let counts: Vec<String> = summary
            .statuses
            .iter()
            .map(|(s, n)| format!("{n} {s}"))
            .collect();
        eprintln!(
            "gearsweep run: ran {} variants in {secs:.1} s ({:.1}/s){}{}; dataset {}",
            summary.ran,
            summary.ran as f64 / secs.max(1e-9),
            if counts.is_empty() { "" } else { ": " },
            counts.join(", "),
            writer.dir().join(VARIANTS).display()
        );
    }
    Ok(())
}
