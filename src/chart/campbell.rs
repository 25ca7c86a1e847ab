//! Design charts: the Campbell diagram with a Floquet stability strip, and the optimizer's
//! predicted-against-true parity plot.

use std::path::Path;

use plotters::prelude::*;

use crate::campbell::{CampbellDiagram, CrossingKind, Excitation};
use crate::model::FrequencyKind;

use super::canvas::{canvas_with_footnote, padded_span, plot_nothing, PlotResult, FONT};

const WIDTH: u32 = 1600;
const HEIGHT: u32 = 1100;
const MODE: RGBColor = RGBColor(20, 60, 160);
/// A Floquet scan of fewer speeds than this draws each as a dot (a line alone would hide
/// a lone one).
const SPARSE_SCAN: usize = 30;
const MESH: [RGBColor; 2] = [RGBColor(200, 30, 30), RGBColor(230, 120, 0)];
const GREY: RGBColor = RGBColor(90, 90, 90);

/// Floquet max |mu| at a speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StabilityPoint {
    /// Driver speed, rpm.
    pub rpm: f64,
    pub max_modulus: f64,
}

/// How each mode line is drawn: its share of strain energy in the meshes (line weight) and
/// whether that makes it critical (solid blue; dashed grey when not).
pub struct ModeWeights {
    pub mesh_share: Vec<f64>,
    pub critical_energy: f64,
}

impl ModeWeights {
    /// Each mode's mesh strain-energy share, critical from `critical_energy`.
    pub fn of(modal: &crate::modal::ModalAnalysis, critical_energy: f64) -> ModeWeights {
        ModeWeights {
            mesh_share: modal
                .modes
                .iter()
                .map(|m| m.strain_energy.mesh_total())
                .collect(),
            critical_energy,
        }
    }
}

/// Pixel width of a mode line: 1 for no mesh energy, up to 1 + this for all of it.
const MESH_SHARE_WIDTH: f64 = 7.0;

/// The Campbell chart's speed and frequency axis ends: 15 % beyond the range and the top mode.
pub(crate) fn campbell_axes(d: &CampbellDiagram) -> (f64, f64) {
    let f_top = d.natural_hz.iter().copied().fold(0.0, f64::max) * 1.15;
    (d.range.max_rpm * 1.15, f_top)
}

/// Rays ending below this fraction of the frequency axis are not labelled.
pub const LOW_RAY: f64 = 0.05;

/// A ray's colour: mesh 1 red, mesh 2 orange (their sidebands too), shaft orders green,
/// tooth repeat brown.
fn ray_colour(e: &Excitation) -> RGBColor {
    match e.kind {
        FrequencyKind::Rotational => RGBColor(20, 130, 60),
        FrequencyKind::ToothRepeat => RGBColor(120, 70, 20),
        _ if e.order.contains("f_m2") => MESH[1],
        _ => MESH[0],
    }
}

/// The Campbell diagram (top) and, when given, max |mu| against speed (bottom).
pub(crate) fn plot_campbell(
    path: &Path,
    d: &CampbellDiagram,
    weights: &ModeWeights,
    stability: &[StabilityPoint],
    title: &str,
    footnote: &str,
) -> PlotResult {
    let root = canvas_with_footnote(path, (WIDTH, HEIGHT), footnote)?;
    let (top, bottom) = if stability.is_empty() {
        (root.clone(), None)
    } else {
        let (a, b) = root.split_vertically((HEIGHT as f64 * 0.68) as u32);
        (a, Some(b))
    };
    let (x_max, f_top) = campbell_axes(d);
    let mut chart = ChartBuilder::on(&top)
        .caption(title, (FONT, 30))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(100)
        .build_cartesian_2d(0.0..x_max, 0.0..f_top)?;
    chart
        .configure_mesh()
        .x_desc("Driver speed [rpm]")
        .y_desc("Frequency [Hz]")
        .axis_desc_style((FONT, 24))
        .label_style((FONT, 20))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    // The operating range, shaded.
    chart.draw_series(std::iter::once(Rectangle::new(
        [
            (d.range.min_rpm, 0.0),
            (d.range.max_rpm.max(d.range.min_rpm + x_max * 2e-3), f_top),
        ],
        RGBColor(120, 200, 120).mix(0.18).filled(),
    )))?;
    // The height of a label's text in Hz, from the chart's pixel mapping.
    let px = |hz: f64| chart.as_coord_spec().translate(&(0.0, hz)).1;
    let label_hz = 18.0 * f_top / f64::from((px(0.0) - px(f_top)).max(1));
    for (j, f) in d.natural_hz.iter().enumerate() {
        let share = weights.mesh_share.get(j).copied().unwrap_or(0.0);
        let width = 1 + (MESH_SHARE_WIDTH * share).round() as u32;
        let critical = share >= weights.critical_energy;
        let colour = if critical { MODE } else { GREY };
        if critical {
            chart.draw_series(LineSeries::new(
                [(0.0, *f), (x_max, *f)],
                colour.stroke_width(width),
            ))?;
        } else {
            chart.draw_series(DashedLineSeries::new(
                [(0.0, *f), (x_max, *f)],
                12,
                6,
                colour.stroke_width(width),
            ))?;
        }
        // Above its line, or below it when the next mode up is too close for the text.
        let next = d.natural_hz.get(j + 1).copied().unwrap_or(f64::INFINITY);
        let y = if next - f > 2.5 * label_hz {
            f + 1.3 * label_hz
        } else {
            f - 0.55 * label_hz
        };
        chart.draw_series(std::iter::once(Text::new(
            format!(
                "f_n{} = {:.1} Hz, {:.0} % of its strain energy in the meshes{}",
                j + 1,
                f,
                100.0 * share,
                if critical { "" } else { " (not critical)" }
            ),
            (x_max * 0.005, y),
            (FONT, 18).into_font().color(&colour),
        )))?;
    }
    for e in &d.excitations {
        let s = e.hz_per_rpm;
        // Clip the ray at the top of the chart.
        let x_end = (f_top / s).min(x_max);
        let colour = ray_colour(e);
        let end = (x_end, s * x_end);
        if e.kind == FrequencyKind::Sideband {
            // Sidebands hug their carrier: thin dots, unlabelled (named in the crossings list).
            chart.draw_series(DottedLineSeries::new([(0.0, 0.0), end], 3, 7, move |c| {
                Circle::new(c, 1, colour.filled())
            }))?;
            continue;
        }
        chart.draw_series(DashedLineSeries::new(
            [(0.0, 0.0), end],
            8,
            5,
            colour.stroke_width(1),
        ))?;
        if s * x_end < LOW_RAY * f_top {
            // Shaft orders and tooth repeat hug the axis: named in the footnote instead.
            continue;
        }
        chart.draw_series(std::iter::once(Text::new(
            e.order.clone(),
            (x_end * 0.97, s * x_end * 0.97),
            (FONT, 17).into_font().color(&colour),
        )))?;
    }
    for c in &d.crossings {
        let style = match c.kind {
            CrossingKind::Direct => BLACK.filled(),
            CrossingKind::Parametric | CrossingKind::Combination => RGBColor(150, 0, 150).filled(),
        };
        // Parametric crossings sit at f_m = 2 f_n or a sum: mark them on the mode line.
        let y = match c.kind {
            CrossingKind::Direct => c.freq_hz,
            _ => d.natural_hz[c.modes[0] - 1],
        };
        chart.draw_series(std::iter::once(Circle::new((c.speed_rpm, y), 6, style)))?;
    }
    if let Some(bottom) = bottom {
        let m_max = stability
            .iter()
            .map(|p| p.max_modulus)
            .fold(1.05, f64::max)
            .min(10.0);
        let m_min = stability.iter().map(|p| p.max_modulus).fold(1.0, f64::min) * 0.95;
        let mut chart = ChartBuilder::on(&bottom)
            .margin(20)
            .x_label_area_size(50)
            .y_label_area_size(100)
            .build_cartesian_2d(0.0..x_max, m_min..m_max)?;
        chart
            .configure_mesh()
            .x_desc("Driver speed [rpm]")
            .y_desc("Floquet max |mu|")
            .axis_desc_style((FONT, 24))
            .label_style((FONT, 20))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        chart.draw_series(LineSeries::new(
            [(0.0, 1.0), (x_max, 1.0)],
            RGBColor(200, 30, 30).stroke_width(1),
        ))?;
        chart.draw_series(LineSeries::new(
            stability.iter().map(|p| (p.rpm, p.max_modulus.min(m_max))),
            MODE.stroke_width(2),
        ))?;
        // Unstable speeds red; a sparse scan's stable speeds dots too, so that a scan of one
        // speed (or one left between skipped ones) still shows.
        let sparse = stability.len() < SPARSE_SCAN;
        chart.draw_series(
            stability
                .iter()
                .filter(|p| sparse || p.max_modulus >= 1.0)
                .map(|p| {
                    let colour = if p.max_modulus >= 1.0 { RED } else { MODE };
                    Circle::new((p.rpm, p.max_modulus.min(m_max)), 4, colour.filled())
                }),
        )?;
    }
    root.present()?;
    Ok(())
}

/// Predicted against true metric: fitting samples (grey) and candidates (by round, coloured).
pub(crate) fn plot_parity(
    path: &Path,
    samples: &[(f64, f64)],
    candidates: &[(f64, f64, usize)],
    metric: &str,
    title: &str,
    footnote: &str,
) -> PlotResult {
    let all = samples
        .iter()
        .map(|p| [p.0, p.1])
        .chain(candidates.iter().map(|c| [c.0, c.1]))
        .flatten();
    let Some((lo, hi)) = padded_span(all, 0.05) else {
        let why = "no design has both a prediction and a true value: nothing to compare";
        return plot_nothing(path, (1200, 1000), title, why, footnote);
    };
    let root = canvas_with_footnote(path, (1200, 1000), footnote)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FONT, 28))
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(100)
        .build_cartesian_2d(lo..hi, lo..hi)?;
    chart
        .configure_mesh()
        .x_desc(format!("True {metric}"))
        .y_desc(format!("Surrogate {metric}"))
        .axis_desc_style((FONT, 24))
        .label_style((FONT, 20))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    chart.draw_series(LineSeries::new([(lo, lo), (hi, hi)], BLACK.stroke_width(1)))?;
    chart.draw_series(
        samples
            .iter()
            .map(|(t, p)| Circle::new((*t, *p), 3, RGBColor(150, 150, 150).filled())),
    )?;
    let palette = [
        RGBColor(200, 30, 30),
        RGBColor(20, 60, 160),
        RGBColor(20, 140, 60),
        RGBColor(150, 0, 150),
        RGBColor(230, 120, 0),
    ];
    for (t, p, round) in candidates {
        let c = palette[(round.saturating_sub(1)) % palette.len()];
        chart.draw_series(std::iter::once(TriangleMarker::new(
            (*t, *p),
            9,
            c.filled(),
        )))?;
    }
    root.present()?;
    Ok(())
}
