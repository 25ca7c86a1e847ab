//! The analyses found beside the dataset, each section present only when its folder is:
//! `intervals/`, `sensitivity/` and `optimize/` (their charts embedded, their key numbers
//! in tables).

use std::path::Path;

use super::super::CliError;
use super::data::Data;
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
    ("optimize", "Optimisation", "gearsweep optimize STUDY"),
];

pub fn all(page: &mut Page, d: &Data) -> Result<(), CliError> {
    for (folder, title, command) in FOLDERS {
        let dir = d.dir.join(folder);
        if !dir.is_dir() {
            continue;
        }
        page.heading(2, title);
        if folder == "optimize" {
            optimum(page, &dir);
        }
        for png in pngs(&dir)? {
            let bytes = std::fs::read(&png).map_err(|source| CliError::Io {
                context: format!("cannot read {}", png.display()),
                source,
            })?;
            let name = png
                .file_name()
                .map_or(String::new(), |n| n.to_string_lossy().into());
            page.png_figure(
                &bytes,
                &name,
                &format!("{folder}/{name}, as written by `{command}`."),
            );
        }
    }
    Ok(())
}

/// The PNGs of a folder, by name.
fn pngs(dir: &Path) -> Result<Vec<std::path::PathBuf>, CliError> {
    let mut out: Vec<_> = std::fs::read_dir(dir)
        .map_err(|source| CliError::Io {
            context: format!("cannot list {}", dir.display()),
            source,
        })?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "png"))
        .collect();
    out.sort();
    Ok(out)
}

/// The recommendation of optimum.json: design, metric, margin, stop and the comparison.
fn optimum(page: &mut Page, dir: &Path) {
    let Some(v) = std::fs::read_to_string(dir.join("optimum.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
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
