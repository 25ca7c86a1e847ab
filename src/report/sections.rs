//! The report's sections from the dataset itself: the study, each metric (histogram,
//! against each axis, a heat map for two-axis grids), the failed and the best variants, and
//! the base design's modes and Campbell diagram.

use crate::campbell::{api684, campbell};
use crate::dataset::Completeness;
use crate::study::Sampling;

use super::data::Data;
use super::error::ReportError;
use super::page::{self, Page};
use super::svg::{self, Heat, Outcome};
use crate::chart::campbell::{plot_campbell, ModeWeights};

/// Points all the scatters of a page draw together (each draws at most
/// [`MAX_POINTS`] and at least [`MIN_POINTS`]); beyond, every k-th variant. Bounds the page
/// to a few megabytes whatever the dataset's size (a point is about 80 bytes of SVG).
const POINT_BUDGET: usize = 24_000;
const MAX_POINTS: usize = 2000;
const MIN_POINTS: usize = 300;
/// Histogram bins.
const BINS: usize = 40;
/// A metric whose values differ by less than this (relative) is constant: stated, not drawn.
const CONSTANT: f64 = 1e-9;
/// Characters of a level's name in a caption.
const LEVEL_LABEL: usize = 48;
/// Rows of the failed and best tables.
const MAX_FAILED_ROWS: usize = 100;
const BEST_ROWS: usize = 10;

fn chart_err(e: Box<dyn std::error::Error>) -> ReportError {
    ReportError::Chart(crate::chart::ChartError::Draw {
        path: "index.html".into(),
        message: e.to_string(),
    })
}

/// Name, description, base, axes and sampling, counts by status, times, solver statistics
/// and provenance.
pub fn study(page: &mut Page, d: &Data) {
    let s = &d.study;
    page.heading(1, &format!("Study {}", s.name));
    if !s.description.is_empty() {
        page.paragraph(&s.description);
    }
    let m = d.dataset.manifest();
    page.paragraph(&format!(
        "Dataset {} — {}, written by gearsweep {}, study hash {}, seed {}.",
        d.dir.display(),
        d.completeness(),
        m.gearsweep_version,
        m.study_hash,
        s.seed
    ));
    if let Completeness::Incomplete { done, expected, .. } = d.dataset.completeness() {
        page.raw(&format!(
            "<p class=\"warning\"><strong>This dataset is incomplete: {done} of {expected} variants.</strong> Every figure and table below shows only the variants written so far; finish it with <code>gearsweep run STUDY --resume --out {}</code> and report it again.</p>",
            page::escape(&d.dir.display().to_string())
        ));
    }
    page.heading(2, "Design and sampling");
    let models: Vec<String> = s
        .base
        .models
        .choices()
        .iter()
        .map(|c| format!("{} = {}", c.policy().name(), c.value()))
        .collect();
    page.paragraph(&format!(
        "Base gearbox: preset {}, {:.0} rpm; models {}.",
        s.preset.name(),
        s.base.speed_rpm,
        models.join(", ")
    ));
    let axes: Vec<Vec<String>> = s
        .axes
        .iter()
        .map(|a| {
            vec![
                a.name(),
                a.grid_len()
                    .map_or("continuous".into(), |n| format!("{n} values")),
            ]
        })
        .collect();
    page.table(&["axis".into(), "domain".into()], &axes);
    page.paragraph(&format!("Sampling: {}.", sampling(&s.sampling)));
    status_table(page, d);
    timing(page, d);
}

fn sampling(s: &Sampling) -> String {
    match s {
        Sampling::Grid => "every combination of the axes' values (grid)".into(),
        Sampling::LatinHypercube { samples, .. } => format!("{samples} Latin hypercube points"),
        Sampling::Sobol { samples, .. } => format!("{samples} Sobol points"),
        Sampling::Random { samples, .. } => format!("{samples} independent uniform points"),
        Sampling::Saltelli { base_samples, .. } => {
            format!("Saltelli's design, {base_samples} base rows")
        }
        Sampling::Morris {
            trajectories,
            levels,
            ..
        } => {
            format!("Morris, {trajectories} trajectories on {levels} levels")
        }
    }
}

fn status_table(page: &mut Page, d: &Data) {
    let status = d.text("status");
    let mut counts: Vec<(String, usize)> = Vec::new();
    for s in &status {
        match counts.iter_mut().find(|(n, _)| n == s) {
            Some((_, c)) => *c += 1,
            None => counts.push((s.clone(), 1)),
        }
    }
    counts.sort_by_key(|c| std::cmp::Reverse(c.1));
    let unstable_ok = d
        .outcome
        .iter()
        .zip(&status)
        .filter(|(o, s)| **o == Outcome::Unstable && *s == "ok")
        .count();
    page.heading(3, "Variants by status");
    let rows: Vec<Vec<String>> = counts
        .iter()
        .map(|(s, c)| vec![s.clone(), c.to_string()])
        .collect();
    page.table(&["status".into(), "variants".into()], &rows);
    if unstable_ok > 0 {
        page.paragraph(&format!(
            "{unstable_ok} variants completed with status ok but have an unstable periodic orbit (Floquet): the charts draw them as unstable."
        ));
    }
}

fn timing(page: &mut Page, d: &Data) {
    let col = |n: &str| -> Vec<f64> {
        d.numeric(n)
            .unwrap_or_default()
            .into_iter()
            .flatten()
            .filter(|v| v.is_finite())
            .collect()
    };
    let wall = col("wall_s");
    let mut sorted = wall.clone();
    sorted.sort_by(f64::total_cmp);
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let median = sorted.get(sorted.len() / 2).copied().unwrap_or(f64::NAN);
    page.paragraph(&format!(
        "Run time: {:.1} s in all, {:.2} ms per variant on average (median {:.2} ms, largest {:.2} ms). Time stepping: {:.0} steps, {:.0} rejected and {:.0} right-hand-side evaluations per variant on average (a periodic steady state by shooting takes no steps; its evaluations are the shooting's).",
        wall.iter().sum::<f64>(),
        1e3 * mean(&wall),
        1e3 * median,
        1e3 * sorted.last().copied().unwrap_or(f64::NAN),
        mean(&col("steps")),
        mean(&col("rejected_steps")),
        mean(&col("rhs_evals")),
    ));
}

/// Which rows a scatter draws when `charts` scatters share the page, and the rule, for its
/// caption.
fn drawn_rows(n: usize, charts: usize) -> (Vec<usize>, String) {
    let most = (POINT_BUDGET / charts.max(1)).clamp(MIN_POINTS, MAX_POINTS);
    if n <= most {
        return ((0..n).collect(), format!("all {n} variants drawn"));
    }
    let k = n.div_ceil(most);
    (
        (0..n).step_by(k).collect(),
        format!("every {k}th variant of {n} drawn (by table order); the histogram counts all"),
    )
}

/// An axis as the scatters plot it: its value in each row, and for a categorical axis
/// (model choices, torque histories) its level names, the values being their indices.
struct AxisValues {
    name: String,
    xs: Vec<Option<f64>>,
    levels: Vec<String>,
}

/// Every plotted axis, each column read once.
fn axis_values(d: &Data) -> Vec<AxisValues> {
    d.axis_columns()
        .into_iter()
        .map(|(name, column, numeric)| {
            if numeric {
                let xs = d.numeric(&column).unwrap_or_default();
                return AxisValues {
                    name,
                    xs,
                    levels: Vec::new(),
                };
            }
            let text = d.text(&column);
            let index: std::collections::BTreeMap<&str, usize> = {
                let mut names: Vec<&str> = text.iter().map(String::as_str).collect();
                names.sort_unstable();
                names.dedup();
                names.into_iter().enumerate().map(|(i, n)| (n, i)).collect()
            };
            let xs = text
                .iter()
                .map(|t| Some(index[t.as_str()] as f64))
                .collect();
            let levels = index.keys().map(|k| k.to_string()).collect();
            AxisValues { name, xs, levels }
        })
        .collect()
}

/// A histogram per metric, each against each axis, and a heat map for a two-axis grid.
pub fn metrics(page: &mut Page, d: &Data, metrics: &[String]) -> Result<(), ReportError> {
    let plotted = axis_values(d);
    let (drawn, rule) = drawn_rows(d.rows(), metrics.len() * plotted.len());
    for m in metrics {
        let values = d.numeric(m).map_err(|why| ReportError::Metric {
            metric: m.clone(),
            why: why.to_string(),
            dir: d.dir.clone(),
        })?;
        page.heading(2, m);
        let finite: Vec<f64> = values
            .iter()
            .flatten()
            .copied()
            .filter(|v| v.is_finite())
            .collect();
        let missing = values.len() - finite.len();
        if let (Some(lo), Some(hi)) = (
            finite.iter().copied().reduce(f64::min),
            finite.iter().copied().reduce(f64::max),
        ) {
            if hi - lo <= CONSTANT * hi.abs().max(lo.abs()).max(1.0) {
                page.paragraph(&format!(
                    "{m} is {lo:.6} for every variant with a value ({missing} without one): nothing to plot."
                ));
                continue;
            }
        }
        page.grid_start();
        if !finite.is_empty() {
            let svg = svg::histogram(&finite, BINS, m).map_err(chart_err)?;
            page.svg_figure(
                &svg,
                &format!(
                    "Histogram of {m} over the {} variants with a value, {BINS} equal bins ({missing} without one: failed, or no value for this metric). Reproduce: pl.read_parquet('{}/variants/*.parquet')['{m}'].",
                    finite.len(),
                    d.dir.display()
                ),
            );
        }
        for AxisValues { name, xs, levels } in &plotted {
            let legend: Vec<String> = levels
                .iter()
                .enumerate()
                .map(|(i, l)| format!("{i} = {}", l.chars().take(LEVEL_LABEL).collect::<String>()))
                .collect();
            let points: Vec<(f64, Option<f64>, Outcome)> = drawn
                .iter()
                .filter_map(|&r| {
                    let x = xs.get(r).copied().flatten()?;
                    Some((x, values[r].filter(|v| v.is_finite()), d.outcome[r]))
                })
                .collect();
            if points.is_empty() {
                continue;
            }
            let svg = svg::scatter(&points, name, m).map_err(chart_err)?;
            page.svg_figure(
                &svg,
                &format!(
                    "{m} against {name}{}: blue circles ok, orange triangles unstable (Floquet), red crosses failed; a variant without a value sits on the floor; {rule}.",
                    if levels.is_empty() { String::new() } else { format!(" (levels by name: {})", legend.join(", ")) }
                ),
            );
        }
        page.grid_end();
        heat_map(page, d, m, &values)?;
    }
    Ok(())
}

/// For a grid over exactly two numeric axes: the metric per cell, with the resonance lines.
fn heat_map(page: &mut Page, d: &Data, m: &str, values: &[Option<f64>]) -> Result<(), ReportError> {
    let axes = d.axis_columns();
    if d.study.sampling != Sampling::Grid || axes.len() != 2 || !axes.iter().all(|a| a.2) {
        return Ok(());
    }
    let column = |c: &str| d.numeric(c).unwrap_or_default();
    let (cx, cy) = (column(&axes[0].1), column(&axes[1].1));
    let unique = |c: &[Option<f64>]| {
        let mut v: Vec<f64> = c.iter().flatten().copied().collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    };
    let (xs, ys) = (unique(&cx), unique(&cy));
    let margin_name = ["critical_margin", "resonance_margin"]
        .into_iter()
        .find(|n| column(n).iter().any(|v| v.is_some()));
    let margins = margin_name.map(column).unwrap_or_default();
    let mut cells = vec![vec![None; xs.len()]; ys.len()];
    let mut crossing = vec![vec![false; xs.len()]; ys.len()];
    for r in 0..d.rows() {
        let (Some(x), Some(y)) = (cx[r], cy[r]) else {
            continue;
        };
        let i = xs.iter().position(|v| *v == x).expect("a grid value");
        let j = ys.iter().position(|v| *v == y).expect("a grid value");
        if d.outcome[r] == Outcome::Ok {
            cells[j][i] = values[r].filter(|v| v.is_finite());
        }
        crossing[j][i] = margins.get(r).copied().flatten() == Some(0.0);
    }
    let heat = Heat {
        xs: &xs,
        ys: &ys,
        cells: &cells,
        crossing: &crossing,
        x_label: &axes[0].0,
        y_label: &axes[1].0,
    };
    let svg = svg::heatmap(&heat, m).map_err(chart_err)?;
    page.svg_figure(
        &svg,
        &format!(
            "{m} over the {} x {} grid (viridis, dark low to light high; grey: no ok variant). White lines edged black separate cells where a natural frequency meets an excitation inside the speed range ({} = 0) from cells clear of one.",
            xs.len(),
            ys.len(),
            margin_name.unwrap_or("margin")
        ),
    );
    Ok(())
}

/// The failed variants and the best ones by the first metric.
pub fn tables(page: &mut Page, d: &Data, metrics: &[String]) {
    let axes = d.axis_columns();
    let index = d.numeric("variant_index").unwrap_or_default();
    let status = d.text("status");
    let reason = d.text("status_reason");
    // Each axis column as text, read once (a row's cells are picked from them).
    let axis_text: Vec<Vec<String>> = axes
        .iter()
        .map(|(_, c, numeric)| match numeric {
            true => d
                .numeric(c)
                .unwrap_or_else(|_| vec![None; d.rows()])
                .into_iter()
                .map(|v| v.map_or("-".into(), svg::tick))
                .collect(),
            false => d.text(c),
        })
        .collect();
    let axis_values =
        |r: usize| -> Vec<String> { axis_text.iter().map(|c| c[r].clone()).collect() };
    let id = |r: usize| index[r].map_or("-".into(), |i| format!("{i:.0}"));
    let mut header: Vec<String> = vec!["variant".into()];
    header.extend(axes.iter().map(|a| a.0.clone()));
    page.heading(2, "Failed and unstable variants");
    let failed: Vec<usize> = (0..d.rows())
        .filter(|&r| d.outcome[r] != Outcome::Ok)
        .collect();
    if failed.is_empty() {
        page.paragraph("None: every variant completed with a stable result.");
    } else {
        let mut h = header.clone();
        h.extend(["status".into(), "reason".into()]);
        let rows: Vec<Vec<String>> = failed
            .iter()
            .take(MAX_FAILED_ROWS)
            .map(|&r| {
                let mut row = vec![id(r)];
                row.extend(axis_values(r));
                row.extend([status[r].clone(), reason[r].clone()]);
                row
            })
            .collect();
        page.table(&h, &rows);
        if failed.len() > MAX_FAILED_ROWS {
            page.paragraph(&format!(
                "{} more not listed; filter the dataset on status != 'ok'.",
                failed.len() - MAX_FAILED_ROWS
            ));
        }
    }
    let Some(first) = metrics.first() else { return };
    let values = d.numeric(first).unwrap_or_default();
    let mut best: Vec<usize> = (0..d.rows())
        .filter(|&r| d.outcome[r] == Outcome::Ok && values[r].is_some_and(f64::is_finite))
        .collect();
    best.sort_by(|a, b| values[*a].unwrap().total_cmp(&values[*b].unwrap()));
    page.heading(2, &format!("Best variants by {first}"));
    let mut h = header;
    h.extend(metrics.iter().cloned());
    let columns: Vec<Vec<Option<f64>>> = metrics
        .iter()
        .map(|m| d.numeric(m).unwrap_or_default())
        .collect();
    let rows: Vec<Vec<String>> = best
        .iter()
        .take(BEST_ROWS)
        .map(|&r| {
            let mut row = vec![id(r)];
            row.extend(axis_values(r));
            row.extend(
                columns
                    .iter()
                    .map(|c| c[r].map_or("-".into(), |v| format!("{v:.4}"))),
            );
            row
        })
        .collect();
    page.table(&h, &rows);
}

/// The base gearbox's modes and its Campbell diagram over the study's speed range.
pub(crate) fn base_modes(page: &mut Page, d: &Data) -> Result<(), ReportError> {
    let s = &d.study;
    page.heading(2, "The base design's modes");
    let Ok(gearbox) = s.base.validate() else {
        page.paragraph("The base gearbox does not validate, so it has no modes.");
        return Ok(());
    };
    // The study's own analysis of its base, the one every variant's MAC tracking uses.
    let Some(modal) = &s.base_modes else {
        page.paragraph("The base gearbox's modal analysis failed.");
        return Ok(());
    };
    // The dataset's own rule, so the table and the api684_separation column agree.
    let range = s
        .analysis
        .margin_range(s.base.speed_rpm)
        .expect("a validated base speed is positive");
    let check = api684::check_gearbox(
        &gearbox,
        modal,
        s.analysis.orders.mesh_harmonics,
        range,
        s.analysis.critical_energy,
    );
    let rows: Vec<Vec<String>> = modal
        .modes
        .iter()
        .zip(&check.modes)
        .enumerate()
        .map(|(j, (m, c))| {
            let verdict = match (c.critical, c.pass) {
                (false, _) => "not critical",
                (true, true) => "pass",
                (true, false) => "FAIL",
            };
            vec![
                (j + 1).to_string(),
                format!("{:.2}", m.natural_frequency_hz),
                format!("{:.4}", m.damping_ratio),
                format!("{:.1}", c.amplification_factor),
                format!("{:.1}", 100.0 * m.strain_energy.mesh_total()),
                format!(
                    "{:.1} ({})",
                    100.0 * c.separation.margin,
                    c.separation.order
                ),
                verdict.to_string(),
            ]
        })
        .collect();
    page.table(
        &[
            "mode".into(),
            "natural frequency, Hz".into(),
            "damping ratio".into(),
            "amplification factor".into(),
            "mesh strain energy, %".into(),
            "API 684 separation, % (nearest)".into(),
            "API 684".into(),
        ],
        &rows,
    );
    let over = match s.analysis.speed_range {
        Some(_) => format!("over {:.0}-{:.0} rpm", range.min_rpm, range.max_rpm),
        None => format!(
            "at the base speed, {:.0} rpm (the study sets no analysis.speed_range_rpm)",
            range.min_rpm
        ),
    };
    page.paragraph(&format!(
        "API 684 torsional rule {over}: {}. Every mode with at least {:.0} % of its strain energy in the meshes must keep 10 % from the mesh harmonics and the shafts' 1x and 2x; gearsweep modes gives the forced response at a failing mode's resonance.",
        if check.pass { "pass" } else { "FAIL" },
        100.0 * s.analysis.critical_energy
    ));
    let mut orders = s.analysis.orders;
    orders.mesh_harmonics = s.simulation.options().harmonics;
    let diagram = campbell(&gearbox, &modal.natural_frequencies_hz(), range, orders);
    let weights = ModeWeights::of(modal, s.analysis.critical_energy);
    let title = format!(
        "Campbell diagram of the base design: modes against {}",
        orders.describe()
    );
    let foot = format!(
        "operating range {:.0}-{:.0} rpm shaded; line weight: the mode's mesh strain-energy share (dashed grey below {:.0} %: not critical)",
        range.min_rpm,
        range.max_rpm,
        100.0 * s.analysis.critical_energy
    );
    let png =
        crate::chart::render_png(|tmp| plot_campbell(tmp, &diagram, &weights, &[], &title, &foot))?;
    page.png_figure(
        &png,
        "Campbell diagram",
        &format!(
            "Natural frequencies of the base gearbox against the excitation orders over driver speed; the same figure as `gearsweep modes --speed-range {:.0}:{:.0} --out DIR` gives for this base.",
            range.min_rpm, range.max_rpm
        ),
    );
    Ok(())
}
