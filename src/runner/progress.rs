//! A run's progress for a person watching: a bar on a terminal, else a log line every
//! [`LOG_INTERVAL`] (a batch job's log, a notebook's stderr). The command line's `run` and
//! the Python package's `Study.run` show the same.

use std::io::IsTerminal;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};

use super::Observer;

/// Seconds between log lines when stderr is not a terminal.
pub const LOG_INTERVAL: Duration = Duration::from_secs(10);

/// Progress on a terminal (a bar) or in a log (a line every LOG_INTERVAL).
pub struct Progress {
    bar: Option<ProgressBar>,
    quiet: bool,
    total: u64,
    done: u64,
    started: Instant,
    last_log: Instant,
}

impl Progress {
    /// Progress of `total` variants; `quiet` shows nothing.
    pub fn new(total: u64, quiet: bool) -> Progress {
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

    /// Clears the bar.
    pub fn finish(&self) {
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
