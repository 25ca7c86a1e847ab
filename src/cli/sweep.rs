//! `gearsweep check` and `run`: study files to Parquet datasets, across threads, resumable,
//! in shards.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};

use gearsweep::command::describe::{self, describe};
use gearsweep::command::intervals::write_study_intervals;
use gearsweep::dataset::{DatasetWriter, Resume, StudyFile, VARIANTS};
use gearsweep::runner::{run_study, thread_pool, Observer};

use super::{CliError, RunArgs};

/// Seconds between log lines when stderr is not a terminal.
const LOG_INTERVAL: Duration = Duration::from_secs(10);

pub fn check(path: &Path, estimate: bool) -> Result<(), CliError> {
    let file = StudyFile::load(path)?;
    let lines = describe(&file.study);
    println!("{}", lines[0]);
    if estimate {
        let threads = std::thread::available_parallelism().map_or(1, |t| t.get());
        println!("estimate: {}", describe::estimate(&file.study, threads));
    }
    for line in &lines[1..] {
        println!("{line}");
    }
    Ok(())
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
    let pool = thread_pool(Some(threads))?;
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
    write_study_intervals(study, &root, shard)?;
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
