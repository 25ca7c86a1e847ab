//! The speed-response picture: per mesh the dynamic factor against speed (every continued
//! branch, coloured by its period, stable solid and unstable dashed, with the run-up and
//! run-down envelopes), the
//! load-speed RMS and the contact-loss fraction, with folds and Campbell crossings marked.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::campbell::CrossingKind;
use crate::nonlinear::{ResponseBranch, ResponsePoint, SpeedResponse, SpeedSweep};
use crate::orbit::BifurcationKind;

use super::canvas::{canvas_with_footnote, PlotResult, FONT};

const WIDTH: u32 = 1800;
const HEIGHT: u32 = 1250;
/// The branches' colours by period (1, 2, 3, 4, then again).
const PERIODS: [RGBColor; 6] = [
    RGBColor(20, 60, 160),
    RGBColor(230, 120, 0),
    RGBColor(0, 150, 170),
    RGBColor(140, 80, 30),
    RGBColor(200, 0, 120),
    RGBColor(100, 100, 20),
];
const UP: RGBColor = RGBColor(200, 30, 30);
const DOWN: RGBColor = RGBColor(20, 150, 60);
const CROSSING: RGBColor = RGBColor(150, 150, 150);
const FOLD: RGBColor = RGBColor(150, 0, 150);
const GREY: RGBColor = RGBColor(90, 90, 90);

/// What one panel shows.
struct Panel<'a> {
    y_desc: &'a str,
    branch: fn(&ResponsePoint) -> f64,
    sweep: Option<fn(&crate::nonlinear::SweepPoint) -> f64>,
}

/// Draws the four panels into `path`.
pub(crate) fn plot_response(
    path: &Path,
    r: &SpeedResponse,
    title: &str,
    footnote: &str,
) -> PlotResult {
    let root = canvas_with_footnote(path, (WIDTH, HEIGHT), footnote)?;
    let (head, body) = root.split_vertically(50);
    head.draw(&Text::new(
        title.to_string(),
        (20, 10),
        (FONT, 30).into_font(),
    ))?;
    let panels = [
        Panel {
            y_desc: "Dynamic factor, mesh 1",
            branch: |p| p.dynamic_factor[0],
            sweep: Some(|s| s.dynamic_factor[0]),
        },
        Panel {
            y_desc: "Dynamic factor, mesh 2",
            branch: |p| p.dynamic_factor[1],
            sweep: Some(|s| s.dynamic_factor[1]),
        },
        Panel {
            y_desc: "Load speed RMS [rad/s]",
            branch: |p| p.load_speed_rms,
            sweep: None,
        },
        Panel {
            y_desc: "Contact loss (share of period)",
            branch: |p| p.contact_loss[0].max(p.contact_loss[1]),
            sweep: Some(|s| s.contact_loss[0].max(s.contact_loss[1])),
        },
    ];
    let areas = body.split_evenly((2, 2));
    for (area, panel) in areas.iter().zip(&panels) {
        draw_panel(area, r, panel)?;
    }
    root.present()?;
    Ok(())
}

fn draw_panel(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    r: &SpeedResponse,
    panel: &Panel<'_>,
) -> PlotResult {
    let (lo, hi) = (r.range.min_rpm, r.range.max_rpm);
    let sweeps: Vec<&SpeedSweep> = [&r.run_up, &r.run_down].into_iter().flatten().collect();
    // The axis follows the branch: a sweep that ran into an instability is clipped at the
    // top rather than flattening everything else.
    let y_max = r
        .branches
        .iter()
        .flat_map(|b| b.points.iter())
        .map(panel.branch)
        .fold(0.0, f64::max);
    let y_max = if y_max > 0.0 { y_max * 1.25 } else { 1.0 };
    let mut chart = ChartBuilder::on(area)
        .margin(15)
        // Room for the last speed label, which is centred on the axis's end.
        .margin_right(40)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d(lo..hi, 0.0..y_max)?;
    chart
        .configure_mesh()
        .x_desc("Driver speed [rpm]")
        .y_desc(panel.y_desc)
        .axis_desc_style((FONT, 20))
        .label_style((FONT, 17))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    for c in r
        .crossings
        .iter()
        .filter(|c| c.kind == CrossingKind::Direct)
    {
        chart.draw_series(DashedLineSeries::new(
            [(c.speed_rpm, 0.0), (c.speed_rpm, y_max)],
            3,
            5,
            CROSSING.stroke_width(1),
        ))?;
        // Labels near the right edge go left of their line, so that they stay inside.
        let x = if c.speed_rpm > lo + 0.85 * (hi - lo) {
            c.speed_rpm - 0.1 * (hi - lo)
        } else {
            c.speed_rpm
        };
        chart.draw_series(std::iter::once(Text::new(
            c.description.clone(),
            (x, y_max * 0.97),
            (FONT, 14).into_font().color(&GREY),
        )))?;
    }
    if let Some(f) = panel.sweep {
        for s in &sweeps {
            let color = match s.direction {
                crate::nonlinear::SweepDirection::Up => UP,
                crate::nonlinear::SweepDirection::Down => DOWN,
            };
            chart
                .draw_series(LineSeries::new(
                    s.points.iter().map(|p| (p.speed_rpm, f(p))),
                    color.stroke_width(2),
                ))?
                .label(format!("run-{} in {:.0} s", s.direction, s.duration_s))
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 25, y)], color.stroke_width(2))
                });
        }
    }
    let mut labelled = Vec::new();
    for branch in &r.branches {
        let label = !labelled.contains(&branch.period_multiple);
        if label {
            labelled.push(branch.period_multiple);
        }
        let name = label.then(|| period_name(r, branch.period_multiple));
        draw_branch(&mut chart, branch, panel, name)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(GREY)
        .label_font((FONT, 15))
        .draw()?;
    Ok(())
}

/// The legend's entry for the branches of one period.
fn period_name(r: &SpeedResponse, period: usize) -> String {
    let count = r
        .branches
        .iter()
        .filter(|b| b.period_multiple == period)
        .count();
    let branches = if count == 1 { "branch" } else { "branches" };
    format!("period {period}: {count} {branches} (dashed: unstable)")
}

/// One branch in arclength order, split where stability changes (stable solid, unstable
/// dashed), with its bifurcations marked; in the legend as `name` when given.
fn draw_branch<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    branch: &ResponseBranch,
    panel: &Panel<'_>,
    mut name: Option<String>,
) -> PlotResult
where
    DB::ErrorType: 'static,
{
    let color = PERIODS[(branch.period_multiple - 1) % PERIODS.len()];
    for run in branch.points.chunk_by(|a, b| a.stable == b.stable) {
        let stable = run[0].stable;
        let pts: Vec<(f64, f64)> = run
            .iter()
            .map(|p| (p.speed_rpm, (panel.branch)(p)))
            .collect();
        let series = if stable {
            chart.draw_series(LineSeries::new(pts, color.stroke_width(3)))?
        } else {
            chart.draw_series(DashedLineSeries::new(pts, 7, 5, color.stroke_width(2)))?
        };
        if let Some(name) = name.take() {
            series.label(name).legend(move |(x, y)| {
                PathElement::new([(x, y), (x + 25, y)], color.stroke_width(3))
            });
        }
    }
    for b in &branch.bifurcations {
        let Some(p) = branch.points.get(b.point) else {
            continue;
        };
        let mark = if b.kind == BifurcationKind::Fold {
            FOLD
        } else {
            BLACK
        };
        chart.draw_series(std::iter::once(Circle::new(
            (b.parameter, (panel.branch)(p)),
            6,
            mark.filled(),
        )))?;
    }
    Ok(())
}
