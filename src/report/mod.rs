//! The report: one self-contained HTML page of a dataset and the analyses beside it,
//! `DIR/report/index.html` (`gearsweep report DIR`).
//!
//! - [`page`]: the HTML (inline CSS, SVG and data: URIs; no script, nothing fetched);
//! - [`svg`]: the report's own charts;
//! - [`data`]: the dataset as the report reads it;
//! - [`sections`]: the study, the metrics, the tables and the base design's modes;
//! - [`analyses`]: intervals, sensitivity and optimization outputs found in the folder.

mod analyses;
mod data;
mod error;
mod page;
mod sections;
mod svg;

use std::path::PathBuf;
use std::time::Instant;

use crate::dataset::{OutputFolder, OutputKind};

use data::Data;
pub use error::ReportError;
use page::Page;

/// What to report.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportRequest {
    /// The dataset folder.
    pub dir: PathBuf,
    /// The study it was run from (default: the copy `dir/study.toml`).
    pub study: Option<PathBuf>,
    /// The metrics to chart (default: the first present of dynamic_factor_max,
    /// critical_margin or resonance_margin, signal_rms, and dynamic_factor_peak).
    pub metrics: Vec<String>,
}

/// The page written.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportWritten {
    pub file: PathBuf,
    pub bytes: usize,
    /// What the dataset held: complete, incomplete (and why), merged.
    pub completeness: String,
}

/// The metrics plotted when none are given, the first one present of each group.
const DEFAULT_METRICS: [&[&str]; 3] = [
    &["dynamic_factor_max"],
    &["critical_margin", "resonance_margin"],
    &["signal_rms"],
];

/// Writes the report of `req.dir` into `req.dir/report/index.html`. A dataset still being
/// written, or stopped, is reported as it is, under a banner saying so.
pub fn write_report(req: &ReportRequest) -> Result<ReportWritten, ReportError> {
    let started = Instant::now();
    let data = Data::read(&req.dir, req.study.as_deref())?;
    let metrics = choose_metrics(&data, &req.metrics)?;
    let folder = OutputFolder::claim(&req.dir.join("report"), OutputKind::Report, "DIR/report")?;
    let mut page = Page::new(&format!("gearsweep report: {}", data.study.name));
    sections::study(&mut page, &data);
    sections::metrics(&mut page, &data, &metrics)?;
    sections::tables(&mut page, &data, &metrics);
    sections::base_modes(&mut page, &data)?;
    analyses::all(&mut page, &data)?;
    page.raw(&format!(
        "<p class=\"note\">Made by <code>gearsweep report {}</code> (gearsweep {}) in {:.1} s.</p>",
        page::escape(&req.dir.display().to_string()),
        env!("CARGO_PKG_VERSION"),
        started.elapsed().as_secs_f64()
    ));
    let html = page.finish();
    folder.write("index.html", html.as_bytes())?;
    Ok(ReportWritten {
        file: folder.path("index.html"),
        bytes: html.len(),
        completeness: data.completeness(),
    })
}

/// The given metrics (each a numeric column), or the defaults present in the dataset,
/// plus `dynamic_factor_peak` when the study has a speed response.
fn choose_metrics(data: &Data, given: &[String]) -> Result<Vec<String>, ReportError> {
    if !given.is_empty() {
        for m in given {
            data.numeric(m).map_err(|why| ReportError::Metric {
                metric: m.clone(),
                why: why.to_string(),
                dir: data.dir.clone(),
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
