//! The report's own charts as inline SVG (plotters' SVG backend): a histogram, a metric
//! against an axis with every status visible, and a two-axis heat map with the resonance
//! lines. Markers differ by shape as well as colour, and the heat map's scale (viridis) is
//! monotone in lightness, so the charts survive greyscale printing.

use plotters::prelude::*;

use crate::chart::{register_font, FONT};

const OK: RGBColor = RGBColor(31, 78, 160);
const UNSTABLE: RGBColor = RGBColor(214, 110, 0);
const FAILED: RGBColor = RGBColor(200, 20, 20);
const SIZE: (u32, u32) = (720, 440);
/// A scatter's values (all positive) spanning more than this ratio get a log axis.
const LOG_SPAN: f64 = 30.0;

type Svg = Result<String, Box<dyn std::error::Error>>;

/// How a variant ended, as the charts show it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    Ok,
    Unstable,
    Failed,
}

fn span(values: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
    let lo = values.clone().fold(f64::INFINITY, f64::min);
    let hi = values.fold(f64::NEG_INFINITY, f64::max);
    if !lo.is_finite() || !hi.is_finite() {
        return (0.0, 1.0);
    }
    let pad = 0.04 * (hi - lo).abs().max(1e-12 * hi.abs().max(1.0));
    (lo - pad, hi + pad)
}

/// A short number for a tick.
pub(crate) fn tick(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-2..1e4).contains(&a) {
        format!("{v:.2e}")
    } else {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// A log-scale tick: two significant digits.
fn significant(v: f64) -> String {
    let digits = (1 - v.abs().log10().floor() as i32).max(0) as usize;
    format!("{v:.digits$}")
}

/// A value axis: linear, or log10 when all values are positive and span more than
/// [`LOG_SPAN`] (dynamic factors near resonance would squash the bulk under the peaks).
#[derive(Debug, Clone, Copy)]
struct Scale {
    log: bool,
}

impl Scale {
    fn of(values: impl Iterator<Item = f64> + Clone) -> Scale {
        let lo = values.clone().fold(f64::INFINITY, f64::min);
        let hi = values.fold(f64::NEG_INFINITY, f64::max);
        Scale {
            log: lo > 0.0 && hi / lo > LOG_SPAN,
        }
    }

    /// A value's coordinate on the axis.
    fn map(self, v: f64) -> f64 {
        if self.log {
            v.log10()
        } else {
            v
        }
    }

    fn label(self, name: &str) -> String {
        if self.log {
            format!("{name} (log scale)")
        } else {
            name.to_string()
        }
    }

    /// A coordinate's tick label.
    fn tick(self, v: &f64) -> String {
        if self.log {
            significant(10f64.powf(*v))
        } else {
            tick(*v)
        }
    }
}

/// Counts of `values` in `bins` equal bins over their range (of log10 values when they
/// span more than [`LOG_SPAN`]).
pub(crate) fn histogram(values: &[f64], bins: usize, label: &str) -> Svg {
    register_font();
    let scale = Scale::of(values.iter().copied());
    let values: Vec<f64> = values.iter().map(|v| scale.map(*v)).collect();
    let label = scale.label(label);
    let x_tick = |v: &f64| scale.tick(v);
    let (lo, hi) = span(values.iter().copied());
    let width = (hi - lo) / bins as f64;
    let mut counts = vec![0u32; bins];
    for v in values {
        let k = (((v - lo) / width) as usize).min(bins - 1);
        counts[k] += 1;
    }
    let top = counts.iter().copied().max().unwrap_or(1).max(1) as f64 * 1.08;
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, SIZE).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .margin(14)
            .x_label_area_size(56)
            .y_label_area_size(80)
            .build_cartesian_2d(lo..hi, 0.0..top)?;
        chart
            .configure_mesh()
            .x_desc(&label)
            .y_desc("variants")
            .x_label_formatter(&x_tick)
            .y_labels((top as usize).clamp(2, 10))
            .y_label_formatter(&|v| format!("{v:.0}"))
            .axis_desc_style((FONT, 20))
            .label_style((FONT, 17))
            .light_line_style(RGBColor(238, 238, 238))
            .draw()?;
        chart.draw_series(counts.iter().enumerate().map(|(k, c)| {
            let x0 = lo + k as f64 * width;
            Rectangle::new([(x0, 0.0), (x0 + width, *c as f64)], OK.mix(0.8).filled())
        }))?;
        root.present()?;
    }
    Ok(out)
}

/// `y` against `x`; a variant without `y` (failed, or unstable with no orbit) sits on the
/// chart's floor with its outcome's marker.
pub fn scatter(points: &[(f64, Option<f64>, Outcome)], x_label: &str, y_label: &str) -> Svg {
    register_font();
    let scale = Scale::of(points.iter().filter_map(|p| p.1));
    let points: Vec<(f64, Option<f64>, Outcome)> = points
        .iter()
        .map(|p| (p.0, p.1.map(|y| scale.map(y)), p.2))
        .collect();
    let y_label = scale.label(y_label);
    let y_tick = |v: &f64| scale.tick(v);
    let points = points.as_slice();
    let (x0, x1) = span(points.iter().map(|p| p.0));
    let (y0, y1) = span(points.iter().filter_map(|p| p.1));
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, SIZE).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .margin(14)
            .x_label_area_size(56)
            .y_label_area_size(86)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(&y_label)
            .x_label_formatter(&|v| tick(*v))
            .y_label_formatter(&y_tick)
            .axis_desc_style((FONT, 20))
            .label_style((FONT, 17))
            .light_line_style(RGBColor(238, 238, 238))
            .draw()?;
        // A point without a value sits on the floor, with its outcome's marker.
        let at = |p: &(f64, Option<f64>, Outcome)| (p.0, p.1.unwrap_or(y0));
        let of = |o: Outcome| points.iter().filter(move |p| p.2 == o);
        chart
            .draw_series(of(Outcome::Ok).map(|p| Circle::new(at(p), 3, OK.mix(0.7).filled())))?
            .label("ok")
            .legend(|(x, y)| Circle::new((x + 8, y), 3, OK.filled()));
        chart
            .draw_series(
                of(Outcome::Unstable).map(|p| TriangleMarker::new(at(p), 5, UNSTABLE.filled())),
            )?
            .label("unstable (Floquet); on the floor: no value")
            .legend(|(x, y)| TriangleMarker::new((x + 8, y), 5, UNSTABLE.filled()));
        chart
            .draw_series(of(Outcome::Failed).map(|p| Cross::new(at(p), 5, FAILED.stroke_width(2))))?
            .label("failed (on the floor)")
            .legend(|(x, y)| Cross::new((x + 8, y), 4, FAILED.stroke_width(2)));
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(150, 150, 150))
            .label_font((FONT, 16))
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
        root.present()?;
    }
    Ok(out)
}

/// A grid's metric per cell, with which cells have a resonance crossing in the range.
pub struct Heat<'a> {
    /// Grid values of each axis, ascending.
    pub xs: &'a [f64],
    pub ys: &'a [f64],
    /// cells[j][i]: the metric at (xs[i], ys[j]) (None: no usable variant).
    pub cells: &'a [Vec<Option<f64>>],
    /// crossing[j][i]: a natural frequency meets an excitation in the speed range.
    pub crossing: &'a [Vec<bool>],
    pub x_label: &'a str,
    pub y_label: &'a str,
}

/// Viridis at t in [0, 1] (five anchors, linear in between): dark to light.
fn viridis(t: f64) -> RGBColor {
    const ANCHORS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let x = t.clamp(0.0, 1.0) * 4.0;
    let k = (x as usize).min(3);
    let f = x - k as f64;
    let (a, b) = (ANCHORS[k], ANCHORS[k + 1]);
    let mix = |p: f64, q: f64| (p + f * (q - p)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The heat map on cell indices, tick labels the grid values, a colour bar, and white
/// (black-edged) lines on the cell edges between crossing and clear cells.
pub(crate) fn heatmap(h: &Heat, metric: &str) -> Svg {
    register_font();
    let values = h.cells.iter().flatten().filter_map(|v| *v);
    let lo = values.clone().fold(f64::INFINITY, f64::min);
    let hi = values.fold(f64::NEG_INFINITY, f64::max).max(lo + 1e-12);
    let (nx, ny) = (h.xs.len(), h.ys.len());
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (820, 560)).into_drawing_area();
        root.fill(&WHITE)?;
        let (plot, bar) = root.split_horizontally(700);
        let mut chart = ChartBuilder::on(&plot)
            .caption(format!("{metric} per cell"), (FONT, 18))
            .margin(14)
            .x_label_area_size(56)
            .y_label_area_size(80)
            .build_cartesian_2d(0.0..nx as f64, 0.0..ny as f64)?;
        let (xs, ys) = (h.xs, h.ys);
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(h.x_label)
            .y_desc(h.y_label)
            .x_labels(nx.min(8))
            .y_labels(ny.min(8))
            .x_label_formatter(&|v| xs.get(*v as usize).map_or(String::new(), |x| tick(*x)))
            .y_label_formatter(&|v| ys.get(*v as usize).map_or(String::new(), |y| tick(*y)))
            .axis_desc_style((FONT, 20))
            .label_style((FONT, 17))
            .draw()?;
        for (j, row) in h.cells.iter().enumerate() {
            chart.draw_series(row.iter().enumerate().map(|(i, v)| {
                let colour = match v {
                    Some(v) => viridis((v - lo) / (hi - lo)).filled(),
                    None => RGBColor(200, 200, 200).filled(),
                };
                Rectangle::new(
                    [(i as f64, j as f64), (i as f64 + 1.0, j as f64 + 1.0)],
                    colour,
                )
            }))?;
        }
        // Cell edges where the crossing flag changes: the resonance lines.
        let mut edges = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                if i + 1 < nx && h.crossing[j][i] != h.crossing[j][i + 1] {
                    let x = i as f64 + 1.0;
                    edges.push([(x, j as f64), (x, j as f64 + 1.0)]);
                }
                if j + 1 < ny && h.crossing[j][i] != h.crossing[j + 1][i] {
                    let y = j as f64 + 1.0;
                    edges.push([(i as f64, y), (i as f64 + 1.0, y)]);
                }
            }
        }
        for width in [(5, BLACK), (2, WHITE)] {
            chart.draw_series(
                edges
                    .iter()
                    .map(|e| PathElement::new(e.to_vec(), width.1.stroke_width(width.0))),
            )?;
        }
        let mut scale = ChartBuilder::on(&bar)
            .margin_top(40)
            .margin_bottom(62)
            .margin_right(40)
            .y_label_area_size(0)
            .right_y_label_area_size(60)
            .build_cartesian_2d(0.0..1.0, lo..hi)?;
        scale
            .configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_label_formatter(&|v| tick(*v))
            .label_style((FONT, 15))
            .draw()?;
        let steps = 64;
        scale.draw_series((0..steps).map(|k| {
            let a = lo + (hi - lo) * k as f64 / steps as f64;
            let b = lo + (hi - lo) * (k + 1) as f64 / steps as f64;
            Rectangle::new(
                [(0.0, a), (1.0, b)],
                viridis(k as f64 / steps as f64).filled(),
            )
        }))?;
        root.present()?;
    }
    Ok(out)
}
