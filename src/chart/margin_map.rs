//! The margin map of two keys: forbidden cells shaded by the mode and order that forbid
//! them, the traced boundary, the base design marked.

use std::path::Path;

use plotters::prelude::*;

use crate::intervals::MarginMap;

use super::canvas::{canvas_with_footnote, PlotResult, FONT};

const WIDTH: u32 = 1400;
const HEIGHT: u32 = 1150;
const SAFE: RGBColor = RGBColor(255, 255, 255);
/// Shades of the forbidden regions, one per limiting (mode, order), light enough for the
/// boundary and labels to read on top.
const SHADES: [RGBColor; 10] = [
    RGBColor(244, 170, 160),
    RGBColor(160, 190, 240),
    RGBColor(250, 205, 140),
    RGBColor(170, 220, 170),
    RGBColor(215, 180, 230),
    RGBColor(240, 225, 130),
    RGBColor(150, 215, 215),
    RGBColor(230, 170, 200),
    RGBColor(200, 200, 160),
    RGBColor(190, 190, 190),
];
/// Regions of fewer cells than this get no label (they would cover their neighbours).
const LABEL_MIN_CELLS: usize = 6;
/// Grid cells a label's centre keeps from the left and right sides of the map.
const LABEL_HALF_WIDTH: usize = 4;

/// The map as a PNG.
pub(crate) fn plot_margin_map(
    path: &Path,
    map: &MarginMap,
    title: &str,
    footnote: &str,
) -> PlotResult {
    let root = canvas_with_footnote(path, (WIDTH, HEIGHT), footnote)?;
    let r = &map.request;
    let [xr, yr] = r.ranges;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FONT, 28))
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(110)
        .build_cartesian_2d(xr[0].log10()..xr[1].log10(), yr[0].log10()..yr[1].log10())?;
    // Drawn in log10 of the values (plotters' log axes label only the decades).
    chart
        .configure_mesh()
        .x_desc(format!(
            "{} [{}], log scale",
            r.keys[0].name(),
            r.keys[0].unit()
        ))
        .y_desc(format!(
            "{} [{}], log scale",
            r.keys[1].name(),
            r.keys[1].unit()
        ))
        .axis_desc_style((FONT, 24))
        .label_style((FONT, 20))
        .x_labels(8)
        .y_labels(8)
        .x_label_formatter(&|v| format!("{:.3e}", 10f64.powf(*v)))
        .y_label_formatter(&|v| format!("{:.3e}", 10f64.powf(*v)))
        .disable_mesh()
        .draw()?;
    let at = |x: f64, y: f64| (x.log10(), y.log10());
    // Cell (i, j) spans the geometric midpoints around grid node (x_i, y_j).
    let edges = |v: &[f64], k: usize| {
        let lo = if k == 0 {
            v[0]
        } else {
            (v[k - 1] * v[k]).sqrt()
        };
        let hi = if k + 1 == v.len() {
            v[k]
        } else {
            (v[k] * v[k + 1]).sqrt()
        };
        (lo, hi)
    };
    let shade_of = |k: usize| SHADES[k % SHADES.len()];
    for (j, row) in map.margin.iter().enumerate() {
        for (i, m) in row.iter().enumerate() {
            let colour = if m.is_nan() {
                RGBColor(60, 60, 60)
            } else if *m >= r.margin {
                SAFE
            } else {
                shade_of(map.limit[j][i])
            };
            let (x0, x1) = edges(&map.x, i);
            let (y0, y1) = edges(&map.y, j);
            chart.draw_series(std::iter::once(Rectangle::new(
                [at(x0, y0), at(x1, y1)],
                colour.filled(),
            )))?;
        }
    }
    for [a, b] in &map.boundary {
        chart.draw_series(LineSeries::new(
            [at(a[0], a[1]), at(b[0], b[1])],
            BLACK.stroke_width(2),
        ))?;
    }
    for (k, limit) in map.limits.iter().enumerate() {
        let Some((x, y)) = label_point(map, k) else {
            continue;
        };
        chart.draw_series(std::iter::once(Text::new(
            format!("f_n{} ~ {}", limit.mode, limit.order),
            at(x, y),
            (FONT, 17)
                .into_font()
                .color(&BLACK)
                .pos(text_anchor_centre()),
        )))?;
    }
    let [bx, by] = map.base;
    chart.draw_series(std::iter::once(Cross::new(
        at(bx, by),
        9,
        BLACK.stroke_width(3),
    )))?;
    chart.draw_series(std::iter::once(Text::new(
        format!("base (margin {:.3})", map.base_margin.margin),
        at(bx * 1.03, by * 1.03),
        (FONT, 19).into_font().color(&BLACK),
    )))?;
    root.present()?;
    Ok(())
}

fn text_anchor_centre() -> plotters::style::text_anchor::Pos {
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    Pos::new(HPos::Center, VPos::Center)
}

/// Where to write limit `k`'s name: its forbidden cell nearest the (log) centroid of its
/// forbidden cells, so the label sits inside its own region; `None` for a small region or
/// one pressed against a side (the JSON names every limit).
fn label_point(map: &MarginMap, k: usize) -> Option<(f64, f64)> {
    let cells: Vec<(usize, usize)> = map
        .limit
        .iter()
        .enumerate()
        .flat_map(|(j, row)| row.iter().enumerate().map(move |(i, l)| (i, j, *l)))
        .filter(|&(i, j, l)| l == k && map.margin[j][i] < map.request.margin)
        .map(|(i, j, _)| (i, j))
        .collect();
    if cells.len() < LABEL_MIN_CELLS {
        return None;
    }
    let n = cells.len() as f64;
    let ci = cells.iter().map(|c| c.0 as f64).sum::<f64>() / n;
    let cj = cells.iter().map(|c| c.1 as f64).sum::<f64>() / n;
    // Labels are about eight cells wide: keep their centre that far from the sides.
    let n_x = map.x.len();
    let inner = |c: &&(usize, usize)| c.0 >= LABEL_HALF_WIDTH && c.0 + LABEL_HALF_WIDTH < n_x;
    let d = |c: &&(usize, usize)| (c.0 as f64 - ci).powi(2) + (c.1 as f64 - cj).powi(2);
    let &(i, j) = cells
        .iter()
        .filter(inner)
        .min_by(|a, b| d(a).total_cmp(&d(b)))?;
    Some((map.x[i], map.y[j]))
}
