//! The analyses found beside the dataset, each section present only when its folder is:
//! `intervals/`, `sensitivity/` and `optimize/` (their charts embedded, their key numbers
//! in tables).

use std::path::Path;

use crate::dataset::read_files;

use super::data::Data;
use super::error::ReportError;
use super::page::Page;

/// What each analysis folder is and how it is made.
const FOLDERS: [(&str, &str, &str); 3] = [
    (
        "intervals",
        "Safe intervals",
        "gearsweep run STUDY (its [intervals] section) or gearsweep intervals --out DIR",
    ),
    (
        "sensitivity",
        "Sensitivity indices",
        "gearsweep sensitivity STUDY",
    ),
    ("optimize", "Optimization", "gearsweep optimize STUDY"),
];

pub fn all(page: &mut Page, d: &Data) -> Result<(), ReportError> {
    for (folder, title, command) in FOLDERS {
        let dir = d.dir.join(folder);
        if !dir.is_dir() {
            continue;
        }
        page.heading(2, title);
        if folder == "optimize" {
            optimum(page, &dir);
        }
        for (name, bytes) in read_files(&dir, "png")? {
            page.png_figure(
                &bytes,
                &name,
                &format!("{folder}/{name}, as written by `{command}`."),
            );
        }
    }
    Ok(())
}

/// The recommendation of optimum.json: design, metric, margin, stop and the comparison.
fn optimum(page: &mut Page, dir: &Path) {
    let Some(v) = read_files(dir, "json")
        .ok()
        .and_then(|files| files.into_iter().find(|(name, _)| name == "optimum.json"))
        .and_then(|(_, bytes)| serde_json::from_slice::<serde_json::Value>(&bytes).ok())
    else {
        return;
    };
    let metric = v["metric"].as_str().unwrap_or("metric");
    let rec = &v["recommended"];
    let mut rows: Vec<Vec<String>> = Vec::new();
    if let Some(design) = rec["design"].as_object() {
        for (k, x) in design {
            let value = x
                .as_f64()
                .map_or_else(|| x.to_string().replace('"', ""), |f| format!("{f:.6e}"));
            rows.push(vec![k.clone(), value]);
        }
    }
    let num = |x: &serde_json::Value| x.as_f64().map_or("-".into(), |f| format!("{f:.4}"));
    rows.push(vec![format!("{metric} (true)"), num(&rec["true"])]);
    rows.push(vec![
        format!("{metric} of the baseline"),
        num(&v["baseline"]["metric"]),
    ]);
    rows.push(vec![
        "critical resonance margin".into(),
        num(&rec["resonance_margin"]["margin"]),
    ]);
    if let Some(gap) = v["brute_force"]["gap_percent"].as_f64() {
        rows.push(vec![
            "gap to the brute force's best, %".into(),
            format!("{gap:+.2}"),
        ]);
    }
    page.paragraph(&format!(
        "Surrogate {}, {} true evaluations by the loop; metric: {}; stop: {}.",
        v["surrogate"].as_str().unwrap_or("?"),
        v["evaluations"],
        v["metric_meaning"].as_str().unwrap_or(metric),
        v["stop"].as_str().unwrap_or("-"),
    ));
    page.table(&["recommended".into(), "value".into()], &rows);
}
