//! The Kriging loop's history: every proposal's true value in evaluation order, the best
//! feasible value so far, and the brute force's best when one was compared.

use std::path::Path;

use plotters::prelude::*;

use super::canvas::{canvas_with_footnote, padded_span, plot_nothing, PlotResult, FONT};

const GREY: RGBColor = RGBColor(90, 90, 90);
const PROPOSAL: RGBColor = RGBColor(20, 60, 160);
const BEST: RGBColor = RGBColor(200, 30, 30);
const REFERENCE: RGBColor = RGBColor(20, 140, 60);

/// What the history shows.
pub struct History<'a> {
    /// (evaluation number, true value) of each completed proposal.
    pub proposals: &'a [(usize, f64)],
    /// The best feasible value known before the loop (the study's runs).
    pub start: f64,
    /// (evaluation number, best feasible value after it).
    pub best: &'a [(usize, f64)],
    /// A reference line: the brute force's best, with its label.
    pub reference: Option<(f64, String)>,
    pub metric: &'a str,
}

/// The history as a PNG.
pub(crate) fn plot_history(path: &Path, h: &History, title: &str, footnote: &str) -> PlotResult {
    let n = h.best.last().map_or(1, |b| b.0).max(1);
    let values = h
        .proposals
        .iter()
        .map(|p| p.1)
        .chain([h.start])
        .chain(h.reference.iter().map(|r| r.0));
    let Some((lo, hi)) = padded_span(values, 0.0) else {
        let why = "no design had a true value: nothing to show";
        return plot_nothing(path, (1400, 900), title, why, footnote);
    };
    // The proposals' spread can dwarf the improvement: cap the axis at three times the
    // start's distance above the lowest value (when the start has a value).
    let hi = match h.start.is_finite() {
        true => hi.min(h.start + 3.0 * (h.start - lo).abs().max(1e-9)),
        false => hi,
    };
    let pad = 0.05 * (hi - lo).max(1e-12);
    let root = canvas_with_footnote(path, (1400, 900), footnote)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FONT, 28))
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(100)
        .build_cartesian_2d(0.0..n as f64 + 0.5, (lo - pad)..(hi + pad))?;
    chart
        .configure_mesh()
        .x_desc("True evaluations by the loop")
        .y_desc(format!("True {}", h.metric))
        .axis_desc_style((FONT, 24))
        .label_style((FONT, 20))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    chart
        .draw_series(
            h.proposals
                .iter()
                .filter(|p| p.1 <= hi + pad)
                .map(|(i, v)| Circle::new((*i as f64, *v), 4, PROPOSAL.filled())),
        )?
        .label("proposal (true value; above the axis: not drawn)")
        .legend(|(x, y)| Circle::new((x + 12, y), 4, PROPOSAL.filled()));
    let mut steps = vec![(0.0, h.start)];
    for (i, v) in h.best {
        let last = steps.last().expect("started").1;
        steps.push((*i as f64, last));
        steps.push((*i as f64, *v));
    }
    // Before the first feasible value there is no best to draw.
    steps.retain(|s| s.1.is_finite());
    chart
        .draw_series(LineSeries::new(steps, BEST.stroke_width(3)))?
        .label("best feasible so far")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 24, y)], BEST.stroke_width(3)));
    if let Some((value, label)) = &h.reference {
        chart
            .draw_series(DashedLineSeries::new(
                [(0.0, *value), (n as f64 + 0.5, *value)],
                10,
                6,
                REFERENCE.stroke_width(2),
            ))?
            .label(label.clone())
            .legend(|(x, y)| PathElement::new([(x, y), (x + 24, y)], REFERENCE.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(GREY)
        .label_font((FONT, 18))
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    root.present()?;
    Ok(())
}
