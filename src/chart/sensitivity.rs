//! Sensitivity bar charts: two bars per axis (first-order and total Sobol index with their
//! bootstrap intervals, or Morris's mu* and sigma).

use std::path::Path;

use plotters::prelude::*;

use crate::sensitivity::{Estimate, MorrisEffect, SobolIndices, CONFIDENCE};

use super::canvas::{canvas_with_footnote, PlotResult, FONT};

/// First-order bars: dark; total: light, so the pair survives greyscale printing.
const FIRST: RGBColor = RGBColor(20, 60, 160);
const TOTAL: RGBColor = RGBColor(150, 180, 230);
const GREY: RGBColor = RGBColor(90, 90, 90);
/// Width of each bar, in slots of one axis.
const BAR: f64 = 0.35;

/// The Sobol indices of `metric`.
pub(crate) fn plot_indices(
    path: &Path,
    inputs: &[String],
    indices: &SobolIndices,
    metric: &str,
    footnote: &str,
) -> PlotResult {
    let title = format!(
        "Sobol indices of {metric} ({:.0} % bootstrap intervals)",
        100.0 * CONFIDENCE
    );
    let series = [
        ("first order S_i", indices.first.clone()),
        ("total ST_i", indices.total.clone()),
    ];
    plot_pairs(
        path,
        inputs,
        &series,
        &title,
        "Index (share of the variance)",
        footnote,
    )
}

/// Morris's mu* and sigma of `metric` (no intervals).
pub(crate) fn plot_effects(
    path: &Path,
    inputs: &[String],
    effects: &[MorrisEffect],
    metric: &str,
    footnote: &str,
) -> PlotResult {
    let bare = |v: f64| Estimate {
        value: v,
        low: v,
        high: v,
    };
    let series = [
        (
            "mu* (mean |EE|)",
            effects.iter().map(|e| bare(e.mu_star)).collect(),
        ),
        (
            "sigma (std EE)",
            effects.iter().map(|e| bare(e.sigma)).collect(),
        ),
    ];
    let title = format!("Morris elementary effects of {metric}");
    let y = format!("{metric} per whole axis range");
    plot_pairs(path, inputs, &series, &title, &y, footnote)
}

/// Two bars per input with whiskers from each estimate's interval.
fn plot_pairs(
    path: &Path,
    inputs: &[String],
    series: &[(&str, Vec<Estimate>); 2],
    title: &str,
    y_desc: &str,
    footnote: &str,
) -> PlotResult {
    let (w, h) = (1700u32, 900u32);
    let root = canvas_with_footnote(path, (w, h), footnote)?;
    let all = || series.iter().flat_map(|s| s.1.iter());
    let top = all()
        .map(|e| e.high)
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max);
    let top = if top > 0.0 { top } else { 1.0 };
    let bottom = all()
        .map(|e| e.low)
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::min);
    let n = inputs.len();
    let names = inputs.to_vec();
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FONT, 28))
        .margin(20)
        .x_label_area_size(70)
        .y_label_area_size(90)
        .build_cartesian_2d(-0.5..(n as f64 - 0.5), bottom..top * 1.05)?;
    chart
        .configure_mesh()
        .x_labels(n)
        .x_label_formatter(&|x| category_label(&names, *x, 1))
        .y_desc(y_desc)
        .x_desc("Axis")
        .axis_desc_style((FONT, 24))
        .label_style((FONT, 17))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    let bars = |estimates: &[Estimate], offset: f64, colour: RGBColor| {
        estimates
            .iter()
            .enumerate()
            .map(|(i, e)| {
                let x = i as f64 + offset;
                Rectangle::new(
                    [(x - BAR / 2.0, 0.0), (x + BAR / 2.0, e.value)],
                    colour.filled(),
                )
            })
            .collect::<Vec<_>>()
    };
    let whiskers = |estimates: &[Estimate], offset: f64| {
        estimates
            .iter()
            .enumerate()
            .map(|(i, e)| {
                let x = i as f64 + offset;
                PathElement::new(vec![(x, e.low), (x, e.high)], BLACK.stroke_width(2))
            })
            .collect::<Vec<_>>()
    };
    let [(first_label, first), (second_label, second)] = series;
    chart
        .draw_series(bars(first, -BAR / 2.0, FIRST))?
        .label(*first_label)
        .legend(|(x, y)| Rectangle::new([(x, y - 8), (x + 20, y + 8)], FIRST.filled()));
    chart
        .draw_series(bars(second, BAR / 2.0, TOTAL))?
        .label(*second_label)
        .legend(|(x, y)| Rectangle::new([(x, y - 8), (x + 20, y + 8)], TOTAL.filled()));
    chart.draw_series(whiskers(first, -BAR / 2.0))?;
    chart.draw_series(whiskers(second, BAR / 2.0))?;
    chart
        .configure_series_labels()
        .label_font((FONT, 22))
        .border_style(BLACK)
        .background_style(WHITE)
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    root.present()?;
    Ok(())
}

/// The name of category `x` (slots at whole numbers) on a categorical axis, every `every`-th
/// one; blank between slots.
fn category_label(names: &[String], x: f64, every: usize) -> String {
    let i = x.round();
    let on_slot = (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < names.len();
    if on_slot && (i as usize).is_multiple_of(every) {
        names[i as usize].clone()
    } else {
        String::new()
    }
}

/// A vector metric's indices: per input, one value per element.
pub struct FamilySeries<'a> {
    pub elements: &'a [String],
    pub inputs: &'a [String],
    /// Total indices (Morris: mu*), `[input][element]`.
    pub solid: &'a [Vec<f64>],
    /// First-order indices (Morris: mu), `[input][element]`.
    pub dashed: &'a [Vec<f64>],
    pub morris: bool,
}

/// Lines across the elements, one colour per input: solid the total index (mu*), dashed the
/// first-order one (mu).
pub(crate) fn plot_family(
    path: &Path,
    f: &FamilySeries,
    pattern: &str,
    footnote: &str,
) -> PlotResult {
    let (w, h) = (1700u32, 950u32);
    let root = canvas_with_footnote(path, (w, h), footnote)?;
    let values = || {
        f.solid
            .iter()
            .chain(f.dashed)
            .flatten()
            .filter(|v| v.is_finite())
    };
    let top = values().copied().fold(0.0f64, f64::max);
    let top = if top > 0.0 { top * 1.05 } else { 1.0 };
    let bottom = values().copied().fold(0.0f64, f64::min);
    let n = f.elements.len();
    let names = f.elements.to_vec();
    let (title, y_desc, solid, dashed) = if f.morris {
        (
            format!("Morris elementary effects of {pattern}, per element"),
            "per whole axis range",
            "mu*",
            "mu",
        )
    } else {
        (
            format!("Sobol indices of {pattern}, per element"),
            "Index (share of the variance)",
            "total ST_i",
            "first order S_i",
        )
    };
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FONT, 28))
        .margin(20)
        .x_label_area_size(70)
        .y_label_area_size(90)
        .build_cartesian_2d(-0.5..(n as f64 - 0.5), bottom..top)?;
    // At most about 16 element names fit under the axis.
    let every = n.div_ceil(16).max(1);
    chart
        .configure_mesh()
        .x_labels(n)
        .x_label_formatter(&|x| category_label(&names, *x, every))
        .y_desc(y_desc)
        .x_desc("Element")
        .axis_desc_style((FONT, 24))
        .label_style((FONT, 15))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    for (k, input) in f.inputs.iter().enumerate() {
        let colour = Palette99::pick(k).to_rgba();
        let points = |row: &[f64]| -> Vec<(f64, f64)> {
            row.iter()
                .enumerate()
                .filter(|(_, v)| v.is_finite())
                .map(|(e, v)| (e as f64, *v))
                .collect()
        };
        chart
            .draw_series(LineSeries::new(points(&f.solid[k]), colour.stroke_width(3)))?
            .label(format!("{input}: {solid}"))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 24, y)], colour.stroke_width(3)));
        chart.draw_series(
            points(&f.solid[k])
                .into_iter()
                .map(|p| Circle::new(p, 4, colour.filled())),
        )?;
        chart
            .draw_series(DashedLineSeries::new(
                points(&f.dashed[k]),
                6,
                4,
                colour.stroke_width(1),
            ))?
            .label(format!("{input}: {dashed}"))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 24, y)], colour.stroke_width(1)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(GREY)
        .label_font((FONT, 16))
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    root.present()?;
    Ok(())
}
