//! `gearsweep report DIR`: the dataset's HTML page ([`gearsweep::report`]), and `--open`.

use std::path::Path;

use gearsweep::report::{write_report, ReportRequest};

use super::{CliError, ReportArgs};

pub fn run(args: &ReportArgs) -> Result<(), CliError> {
    let written = write_report(&ReportRequest {
        dir: args.dir.clone(),
        study: args.study.clone(),
        metrics: args.metrics.clone(),
    })?;
    eprintln!(
        "wrote {} ({:.1} MB; dataset {})",
        written.file.display(),
        written.bytes as f64 / 1e6,
        written.completeness
    );
    if args.open {
        open(&written.file);
    }
    Ok(())
}

/// Opens `file` with the system's browser, if one can be started.
fn open(file: &Path) {
    let opener = if cfg!(target_os = "macos") {
        "open"
    } else {
        "xdg-open"
    };
    match std::process::Command::new(opener).arg(file).status() {
        Ok(s) if s.success() => eprintln!("opened {} with {opener}", file.display()),
        Ok(s) => eprintln!(
            "note: {opener} failed ({s}); open {} in a browser",
            file.display()
        ),
        Err(e) => eprintln!(
            "note: could not start {opener} ({e}); open {} in a browser",
            file.display()
        ),
    }
}
