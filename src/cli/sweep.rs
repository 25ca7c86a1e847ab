//! `gearsweep check`, `run` and `merge`: study files to Parquet datasets, across threads,
//! resumable, in shards.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};
use polars::prelude::*;
use rayon::prelude::*;
use serde_json::json;

use gearsweep::row::VariantResult;
use gearsweep::study::{parse_study_with, AxisDomain, Sampling, Study};
use gearsweep::sweep::{characteristic_names, run_variant};
use gearsweep::util::hash::hash_words;

use super::dataset::{self, SPECTRA, VARIANTS};
use super::output::write_atomic;
use super::shard::{self, Shard};
use super::{CliError, MergeArgs, RunArgs};

/// Seconds between log lines when stderr is not a terminal.
const LOG_INTERVAL: Duration = Duration::from_secs(10);
const MANIFEST: &str = "manifest.json";

/// Reads and validates a study file; errors carry the path and line.
pub fn load(path: &Path) -> Result<(Study, String), CliError> {
    let text = std::fs::read_to_string(path).map_err(|source| CliError::Io {
        context: format!("cannot read study file {}", path.display()),
        source,
    })?;
    let folder = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let read = |name: &str| {
        let file = folder.join(name);
        std::fs::read_to_string(&file).map_err(|e| format!("cannot read {}: {e}", file.display()))
    };
    let study = parse_study_with(&text, &read)
        .map_err(|e| CliError::Input(format!("{}: {e}", path.display())))?;
    Ok((study, text))
}

pub fn check(path: &Path) -> Result<(), CliError> {
    let (study, _) = load(path)?;
    println!("study '{}': {} variants", study.name, study.variant_count());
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
        .collect();
    format!(
        "minimise {} over {}; {:?} fit of {:?}; margin {} from mesh harmonics 1-{} over {}-{} rpm; {} constraint(s); up to {} rounds",
        opt.metric.column(),
        vars.join(", "),
        opt.convexity,
        opt.transform,
        opt.resonance.margin,
        opt.resonance.harmonics,
        opt.resonance.range.min_rpm,
        opt.resonance.range.max_rpm,
        opt.constraints.len(),
        opt.max_rounds
    )
}

fn study_hash(text: &str) -> String {
    let words: Vec<u64> = text.bytes().map(u64::from).collect();
    format!("{:016x}", hash_words(&words))
}

/// Writes the manifest of a fresh dataset, or checks a resumed one was made by this study.
fn manifest(
    dir: &Path,
    study: &Study,
    text: &str,
    shard: Option<Shard>,
    range: (u64, u64),
) -> Result<(), CliError> {
    let path = dir.join(MANIFEST);
    let hash = study_hash(text);
    if path.exists() {
        let old: serde_json::Value = std::fs::read_to_string(&path)
            .ok()
            .and_then(|s| serde_json::from_str(&s).ok())
            .ok_or_else(|| {
                CliError::Input(format!(
                    "{} is unreadable; remove it or choose another --out",
                    path.display()
                ))
            })?;
        if old["study_hash"] != hash {
            return Err(CliError::Input(format!(
                "{} was made by a different version of this study file; resuming would mix settings. Choose another --out",
                dir.display()
            )));
        }
        return Ok(());
    }
    let m = json!({
        "study": study.name,
        "study_hash": hash,
        "variant_count": study.variant_count(),
        "shard": shard.map(|s| json!({"index": s.index, "count": s.count})),
        "variant_range": [range.0, range.1],
        "gearsweep_version": env!("CARGO_PKG_VERSION"),
    });
    std::fs::create_dir_all(dir).map_err(|source| CliError::Io {
        context: format!("cannot create {}", dir.display()),
        source,
    })?;
    write_atomic(
        &path,
        serde_json::to_string_pretty(&m).expect("json").as_bytes(),
    )?;
    write_atomic(&dir.join("study.toml"), text.as_bytes())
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

    fn advance(&mut self, n: u64) {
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

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

pub fn run(args: &RunArgs) -> Result<(), CliError> {
    let (study, text) = load(&args.study)?;
    let shard = shard::resolve(args.shard.as_deref(), args.shard_count, |name| {
        std::env::var(name).ok()
    })?;
    let threads = args
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if threads == 0 {
        return Err(CliError::Input("--threads must be at least 1".into()));
    }
    let root = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(&study.output.dir));
    let dir = match shard {
        Some(s) => root.join(format!("shard={}", s.index)),
        None => root.clone(),
    };
    let (vdir, sdir) = (dir.join(VARIANTS), dir.join(SPECTRA));
    let existing = dataset::parts(&vdir)?;
    if !existing.is_empty() && !args.resume {
        return Err(CliError::Input(format!(
            "{} already holds results; pass --resume to complete it, or choose another --out",
            vdir.display()
        )));
    }
    let (lo, hi) = shard::slice(study.variant_count(), shard);
    manifest(&dir, &study, &text, shard, (lo, hi))?;
    dataset::remove_partials(&vdir)?;
    dataset::remove_partials(&sdir)?;
    let mut done = vec![false; (hi - lo) as usize];
    for i in dataset::done_indices(&vdir)? {
        if (lo..hi).contains(&i) {
            done[(i - lo) as usize] = true;
        }
    }
    let already = done.iter().filter(|d| **d).count() as u64;
    if !args.quiet {
        let which = shard.map_or(String::new(), |s| format!(" ({s}: variants {lo}..{hi})"));
        eprintln!(
            "gearsweep run: study '{}', {} variants{which}, {already} already done, {threads} threads, output {}",
            study.name,
            hi - lo,
            dir.display()
        );
    }
    let pool = super::threads::thread_pool(Some(threads))?;
    let names = characteristic_names(&study);
    let mut progress = Progress::new(hi - lo - already, args.quiet);
    let mut counts: std::collections::BTreeMap<String, u64> = std::collections::BTreeMap::new();
    let started = Instant::now();
    let mut todo = (lo..hi).filter(|i| !done[(i - lo) as usize]).peekable();
    while todo.peek().is_some() {
        let chunk: Vec<u64> = todo
            .by_ref()
            .take(study.output.chunk_size as usize)
            .collect();
        // Results come back in index order whatever the threads did.
        let results: Vec<VariantResult> =
            pool.install(|| chunk.par_iter().map(|&i| run_variant(&study, i)).collect());
        let name = dataset::part_name(chunk[0]);
        if let Some(mut s) = dataset::spectra_frame(&results)? {
            dataset::write_part(&sdir, &name, &mut s)?;
        }
        dataset::write_part(
            &vdir,
            &name,
            &mut dataset::variants_frame(&results, &names)?,
        )?;
        for r in &results {
            *counts.entry(r.row.status.name().to_string()).or_default() += 1;
        }
        progress.advance(chunk.len() as u64);
    }
    progress.finish();
    if !args.quiet {
        let ran: u64 = counts.values().sum();
        let secs = started.elapsed().as_secs_f64();
        let summary: Vec<String> = counts.iter().map(|(s, n)| format!("{n} {s}")).collect();
        eprintln!(
            "gearsweep run: ran {ran} variants in {secs:.1} s ({:.1}/s){}{}; dataset {}",
            ran as f64 / secs.max(1e-9),
            if summary.is_empty() { "" } else { ": " },
            summary.join(", "),
            vdir.display()
        );
    }
    Ok(())
}

/// Shard folders `shard=I` of a dataset, by I.
fn shard_dirs(root: &Path) -> Result<Vec<(u64, PathBuf)>, CliError> {
    let mut out = Vec::new();
    let entries = std::fs::read_dir(root).map_err(|source| CliError::Io {
        context: format!("cannot list {}", root.display()),
        source,
    })?;
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().to_string();
        if let Some(i) = name
            .strip_prefix("shard=")
            .and_then(|i| i.parse::<u64>().ok())
        {
            out.push((i, e.path()));
        }
    }
    out.sort();
    Ok(out)
}

pub fn merge(args: &MergeArgs) -> Result<(), CliError> {
    let root = &args.dir;
    let shards = shard_dirs(root)?;
    if shards.is_empty() {
        return Err(CliError::Input(format!(
            "{} holds no shard=I folders to merge",
            root.display()
        )));
    }
    let mut expected: Option<(String, u64, u64)> = None;
    for (i, dir) in &shards {
        let m: serde_json::Value = std::fs::read_to_string(dir.join(MANIFEST))
            .ok()
            .and_then(|s| serde_json::from_str(&s).ok())
            .ok_or_else(|| CliError::Input(format!("shard {i} has no readable {MANIFEST}")))?;
        let key = (
            m["study_hash"].as_str().unwrap_or_default().to_string(),
            m["variant_count"].as_u64().unwrap_or(0),
            m["shard"]["count"].as_u64().unwrap_or(0),
        );
        match &expected {
            None => expected = Some(key),
            Some(k) if *k != key => {
                return Err(CliError::Input(format!(
                    "shard {i} comes from a different study or shard count than shard {}",
                    shards[0].0
                )))
            }
            _ => {}
        }
    }
    let (hash, total, count) = expected.expect("at least one shard");
    if shards.len() as u64 != count {
        let have: Vec<u64> = shards.iter().map(|(i, _)| *i).collect();
        return Err(CliError::Input(format!(
            "expected {count} shards, found {have:?}; run the missing ones first"
        )));
    }
    let mut variant_parts = Vec::new();
    let mut spectra_parts = Vec::new();
    for (_, dir) in &shards {
        variant_parts.extend(dataset::parts(&dir.join(VARIANTS))?);
        spectra_parts.extend(dataset::parts(&dir.join(SPECTRA))?);
    }
    let mut variants = dataset::concat_parts(&variant_parts)?
        .ok_or_else(|| CliError::Input("the shards hold no variants yet".into()))?;
    variants = variants
        .sort(["variant_index"], SortMultipleOptions::default())
        .map_err(|e| CliError::Internal(format!("sorting: {e}")))?;
    let indices: Vec<u64> = variants
        .column("variant_index")
        .and_then(|c| c.u64().cloned())
        .map_err(|e| CliError::Internal(e.to_string()))?
        .into_no_null_iter()
        .collect();
    let duplicates = indices.windows(2).filter(|w| w[0] == w[1]).count();
    if duplicates > 0 || indices.len() as u64 != total {
        return Err(CliError::Input(format!(
            "the shards hold {} rows ({duplicates} duplicated) of {total} variants; complete them with `gearsweep run --resume --shard I/{count}`",
            indices.len()
        )));
    }
    let name = dataset::part_name(0);
    dataset::write_part(&root.join(VARIANTS), &name, &mut variants)?;
    if let Some(mut spectra) = dataset::concat_parts(&spectra_parts)? {
        dataset::write_part(&root.join(SPECTRA), &name, &mut spectra)?;
    }
    let m = json!({ "study_hash": hash, "variant_count": total, "merged_from_shards": count, "gearsweep_version": env!("CARGO_PKG_VERSION") });
    write_atomic(
        &root.join(MANIFEST),
        serde_json::to_string_pretty(&m).expect("json").as_bytes(),
    )?;
    println!(
        "merged {count} shards: {total} variants into {}",
        root.join(VARIANTS).display()
    );
    Ok(())
}
