//! `gearsweep check` and `run`: study files to Parquet datasets, across threads, resumable,
//! in shards.

use std::path::{Path, PathBuf};

use gearsweep::command::describe::{self, describe};
use std::sync::atomic::AtomicBool;

use gearsweep::command::run::StudyRun;
use gearsweep::dataset::{Resume, StudyFile, VARIANTS};
use gearsweep::runner::progress::Progress;
use gearsweep::runner::thread_pool;

use super::{CliError, RunArgs};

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
    let mut run = StudyRun::open(&file, &root, shard, resume)?;
    let (lo, hi) = run.range();
    let already = run.done();
    if !args.quiet {
        let which = shard.map_or(String::new(), |s| format!(" ({s}: variants {lo}..{hi})"));
        eprintln!(
            "gearsweep run: study '{}', {} variants{which}, {already} already done, {threads} threads, output {}",
            study.name,
            hi - lo,
            run.dir().display()
        );
    }
    let mut progress = Progress::new(run.remaining(), args.quiet);
    let never = AtomicBool::new(false);
    let summary = pool.install(|| run.run(&mut progress, &never))?;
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
            run.dir().join(VARIANTS).display()
        );
    }
    Ok(())
}
