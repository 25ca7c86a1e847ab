//! `gearsweep report DIR`: one self-contained HTML page of a dataset and the analyses
//! beside it, `DIR/report/index.html`.
//!
//! - [`page`]: the HTML (inline CSS, SVG and data: URIs; no script, nothing fetched);
//! - [`svg`]: the report's own charts;
//! - [`data`]: the dataset as the report reads it;
//! - [`sections`]: the study, the metrics, the tables and the base design's modes;
//! - [`analyses`]: intervals, sensitivity and optimisation outputs found in the folder.

mod analyses;
mod data;
mod page;
mod sections;
mod svg;

use std::path::Path;
use std::time::Instant;

use gearsweep::dataset::{OutputFolder, OutputKind};

use super::{CliError, ReportArgs};
use data::Data;
use page::Page;

/// The metrics plotted when none are given, the first one present of each group.
const DEFAULT_METRICS: [&[&str]; 3] = [
    &["dynamic_factor_max"],
    &["critical_margin", "resonance_margin"],
    &["signal_rms"],
];

pub fn run(args: &ReportArgs) -> Result<(), CliError> {
    let started = Instant::now();
    let data = Data::read(&args.dir, args.study.as_deref())?;
    let metrics = choose_metrics(&data, &args.metrics)?;
    let folder = OutputFolder::claim(&args.dir.join("report"), OutputKind::Report, "DIR/report")?;
    let mut page = Page::new(&format!("gearsweep report: {}", data.study.name));
    sections::study(&mut page, &data);
    sections::metrics(&mut page, &data, &metrics)?;
    sections::tables(&mut page, &data, &metrics);
    sections::base_modes(&mut page, &data)?;
    analyses::all(&mut page, &data)?;
    page.raw(&format!(
        "<p class=\"note\">Made by <code>gearsweep report {}</code> (gearsweep {}) in {:.1} s.</p>",
        page::escape(&args.dir.display().to_string()),
        env!("CARGO_PKG_VERSION"),
        started.elapsed().as_secs_f64()
    ));
    let file = folder.path("index.html");
    let html = page.finish();
    folder.write("index.html", html.as_bytes())?;
    eprintln!(
        "wrote {} ({:.1} MB; dataset {})",
        file.display(),
        html.len() as f64 / 1e6,
        data.completeness()
    );
    if args.open {
        open(&file);
    }
    Ok(())
}

/// The given metrics (each a numeric column), or the defaults present in the dataset,
/// plus `dynamic_factor_peak` when the study has a speed response.
fn choose_metrics(data: &Data, given: &[String]) -> Result<Vec<String>, CliError> {
    if !given.is_empty() {
        for m in given {
            data.numeric(m).map_err(|why| {
                CliError::Input(format!(
                    "--metric {m}: {why}; give a numeric column of {}/variants, e.g. dynamic_factor_max, critical_margin, signal_rms, amp_f_m1",
                    data.dir.display()
                ))
            })?;
        }
        return Ok(given.to_vec());
    }
    let mut out: Vec<String> = DEFAULT_METRICS
        .iter()
        .filter_map(|group| {
            group
                .iter()
                .find(|m| data.numeric(m).is_ok_and(|v| v.iter().any(|x| x.is_some())))
                .map(|m| m.to_string())
        })
        .collect();
    if data
        .numeric("dynamic_factor_peak")
        .is_ok_and(|v| v.iter().any(|x| x.is_some_and(f64::is_finite)))
    {
        out.push("dynamic_factor_peak".into());
    }
    Ok(out)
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
