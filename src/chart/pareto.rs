//! The Pareto front of a several-objective optimization: every evaluated feasible design,
//! the front joined by steps, and the recommended knee.

use std::path::Path;

use plotters::prelude::*;

use super::canvas::{canvas_with_footnote, plot_nothing, PlotResult, FONT};

const GREY: RGBColor = RGBColor(170, 170, 170);
const FRONT: RGBColor = RGBColor(20, 60, 160);
const KNEE: RGBColor = RGBColor(200, 30, 30);

/// What the chart shows, as (cost, metric) pairs.
pub struct FrontPlot<'a> {
    pub evaluated: &'a [(f64, f64)],
    pub front: &'a [(f64, f64)],
    pub knee: Option<(f64, f64)>,
    pub cost: &'a str,
    pub metric: &'a str,
}

pub(crate) fn plot_front(path: &Path, p: &FrontPlot, title: &str, footnote: &str) -> PlotResult {
    if p.front
        .iter()
        .all(|q| !(q.0.is_finite() && q.1.is_finite()))
    {
        let why = "no feasible design was evaluated: the front is empty";
        return plot_nothing(path, (1400, 900), title, why, footnote);
    }
    let root = canvas_with_footnote(path, (1400, 900), footnote)?;
    let span = |pick: fn(&(f64, f64)) -> f64, points: &[(f64, f64)]| {
        let lo = points.iter().map(pick).fold(f64::INFINITY, f64::min);
        let hi = points.iter().map(pick).fold(f64::NEG_INFINITY, f64::max);
        let pad = 0.05 * (hi - lo).abs().max(1e-12 * hi.abs().max(1.0));
        (lo - pad)..(hi + pad)
    };
    // The metric axis shows the front and a band above it: far-off evaluations would
    // flatten the front.
    let (front_lo, front_hi) = {
        let r = span(|q| q.1, p.front);
        (r.start, r.end)
    };
    let top = front_hi + (front_hi - front_lo).max(1e-9);
    let shown: Vec<(f64, f64)> = p.evaluated.iter().copied().filter(|q| q.1 <= top).collect();
    let all: Vec<(f64, f64)> = shown.iter().chain(p.front).copied().collect();
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FONT, 28))
        .margin(20)
        .margin_right(60)
        .x_label_area_size(60)
        .y_label_area_size(100)
        .build_cartesian_2d(span(|q| q.0, &all), span(|q| q.1, &all))?;
    chart
        .configure_mesh()
        .x_desc(p.cost)
        .x_label_formatter(&|v| format!("{v:.3e}"))
        .y_desc(p.metric)
        .axis_desc_style((FONT, 24))
        .label_style((FONT, 20))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    chart
        .draw_series(shown.iter().map(|q| Circle::new(*q, 3, GREY.filled())))?
        .label("evaluated feasible design")
        .legend(|(x, y)| Circle::new((x + 12, y), 3, GREY.filled()));
    let mut steps = Vec::new();
    for (k, q) in p.front.iter().enumerate() {
        if k > 0 {
            steps.push((q.0, p.front[k - 1].1));
        }
        steps.push(*q);
    }
    chart
        .draw_series(LineSeries::new(steps, FRONT.stroke_width(2)))?
        .label("Pareto front (non-dominated)")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 24, y)], FRONT.stroke_width(2)));
    chart.draw_series(p.front.iter().map(|q| Circle::new(*q, 5, FRONT.filled())))?;
    if let Some(k) = p.knee {
        chart
            .draw_series([Cross::new(k, 12, KNEE.stroke_width(4))])?
            .label("recommended: the knee")
            .legend(|(x, y)| Cross::new((x + 12, y), 8, KNEE.stroke_width(3)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(90, 90, 90))
        .label_font((FONT, 18))
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    root.present()?;
    Ok(())
}
