//! PNG spectra in the style of the seed's figures 4 and 5: relative amplitude against
//! frequency, characteristic frequencies marked and labelled.

use std::path::Path;

use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;

use super::canvas::{canvas_with_footnote, PlotResult, FONT};

use crate::model::FrequencyKind;
use crate::simulation::CharacteristicAmplitude;
use crate::spectrum::{AmplitudeSpectrum, Peak};

const WIDTH: u32 = 1600;
const HEIGHT: u32 = 900;
/// Floor of the logarithmic amplitude axis (relative amplitude).
const LOG_FLOOR: f64 = 1e-7;
/// Label rows above the spectrum, so neighbouring labels do not overlap.
const LABEL_ROWS: usize = 7;

crate::named_enum! {
/// The amplitude axis of a spectrum plot.
pub enum AmplitudeScale ("plot scale") {
    /// Logarithmic relative amplitude (small components stay visible).
    Log = "log",
    /// Linear relative amplitude, as the seed's figures.
    Linear = "linear",
}
}

/// What one plot shows.
pub struct SpectrumPlot<'a> {
    pub spectrum: &'a AmplitudeSpectrum,
    pub characteristic: &'a [CharacteristicAmplitude],
    pub peaks: &'a [Peak],
    pub f_max: f64,
    pub title: String,
    /// Small print under the axis: assumptions and analysis settings.
    pub footnote: String,
    /// Which characteristic frequencies to mark (all, or only mesh harmonics).
    pub marks: MarkSet,
    pub scale: AmplitudeScale,
}

/// The characteristic frequencies a plot marks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MarkSet {
    /// Mesh frequencies and harmonics only (the wide view, as the seed's Fig. 4).
    Mesh,
    /// Every characteristic frequency in range (the close view, as the seed's Fig. 5).
    All,
}

fn colour(kind: FrequencyKind) -> RGBColor {
    match kind {
        FrequencyKind::Mesh => RGBColor(200, 30, 30),
        FrequencyKind::Rotational => RGBColor(20, 140, 60),
        FrequencyKind::AssemblyPhasePassage => RGBColor(220, 130, 0),
        FrequencyKind::ToothRepeat => RGBColor(130, 50, 170),
        FrequencyKind::Sideband => RGBColor(0, 150, 170),
    }
}

/// Draws `plot` to a PNG at `path`.
pub(crate) fn plot_spectrum(path: &Path, plot: &SpectrumPlot) -> PlotResult {
    let root = canvas_with_footnote(path, (WIDTH, HEIGHT), &plot.footnote)?;
    match plot.scale {
        AmplitudeScale::Log => {
            let range = (LOG_FLOOR..30.0).log_scale();
            draw(&root, plot, range, (LOG_FLOOR, 30.0), |r| r.max(LOG_FLOOR))?
        }
        AmplitudeScale::Linear => draw(&root, plot, 0.0..1.45, (0.0, 1.45), |r| r)?,
    }
    root.present()?;
    Ok(())
}

fn draw<Y>(
    root: &DrawingArea<BitMapBackend, Shift>,
    plot: &SpectrumPlot,
    y_range: Y,
    (y_bottom, y_top): (f64, f64),
    clamp: impl Fn(f64) -> f64,
) -> PlotResult
where
    Y: AsRangedCoord<Value = f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let spec = plot.spectrum;
    let rel = spec.relative();
    let mut chart = ChartBuilder::on(root)
        .caption(&plot.title, (FONT, 30))
        .margin(20)
        .x_label_area_size(70)
        .y_label_area_size(110)
        .build_cartesian_2d(0.0..plot.f_max, y_range)?;
    let log = matches!(plot.scale, AmplitudeScale::Log);
    chart
        .configure_mesh()
        .y_label_formatter(&|v| {
            if log {
                format!("{v:.0e}")
            } else {
                format!("{v:.2}")
            }
        })
        .x_label_formatter(&|v| format!("{v:.0}"))
        .x_desc("Frequency [Hz]")
        .y_desc("Amplitude relative to largest")
        .axis_desc_style((FONT, 26))
        .label_style((FONT, 22))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;

    // Characteristic frequencies: a dashed line each, labels staggered over LABEL_ROWS rows.
    let marks: Vec<&CharacteristicAmplitude> = plot
        .characteristic
        .iter()
        .filter(|c| c.freq_hz > 0.0 && c.freq_hz <= plot.f_max)
        .filter(|c| plot.marks == MarkSet::All || c.kind == FrequencyKind::Mesh)
        // Sidebands are many; only those really there are marked.
        .filter(|c| c.kind != FrequencyKind::Sideband || c.present)
        .collect();
    let hz_per_px = plot.f_max / f64::from(WIDTH - 150);
    let mut row_end = [f64::NEG_INFINITY; LABEL_ROWS];
    for mark in marks {
        // Present: solid. Absent (below the floor or only leakage): faint dashes.
        let c = colour(mark.kind);
        let faint = RGBColor(
            ((u16::from(c.0) + 2 * 235) / 3) as u8,
            ((u16::from(c.1) + 2 * 235) / 3) as u8,
            ((u16::from(c.2) + 2 * 235) / 3) as u8,
        );
        let line = [(mark.freq_hz, y_bottom), (mark.freq_hz, y_top)];
        if mark.present {
            chart.draw_series(LineSeries::new(line, c.stroke_width(1)))?;
        } else {
            chart.draw_series(DashedLineSeries::new(line, 6, 4, faint.stroke_width(1)))?;
        }
        let c = if mark.present { c } else { faint };
        let width_hz = (mark.name.len() as f64 * 12.0 + 10.0) * hz_per_px;
        let row = row_end
            .iter()
            .position(|end| *end < mark.freq_hz)
            .unwrap_or(LABEL_ROWS - 1);
        row_end[row] = mark.freq_hz + width_hz;
        let y = label_height(
            y_bottom,
            y_top,
            row,
            matches!(plot.scale, AmplitudeScale::Log),
        );
        chart.draw_series(std::iter::once(Text::new(
            mark.name.clone(),
            (mark.freq_hz, y),
            (FONT, 20).into_font().color(&c),
        )))?;
    }

    let top_bin = ((plot.f_max / spec.resolution_hz()).ceil() as usize).min(rel.len() - 1);
    chart.draw_series(LineSeries::new(
        (0..=top_bin).map(|k| (spec.freq(k), clamp(rel[k]))),
        RGBColor(20, 60, 160).stroke_width(2),
    ))?;
    let top = plot.peaks.first().map_or(1.0, |p| p.amplitude)
        / spec.max_amplitude().max(f64::MIN_POSITIVE);
    chart.draw_series(
        plot.peaks
            .iter()
            .filter(|p| p.freq_hz <= plot.f_max)
            .map(|p| Circle::new((p.freq_hz, clamp(p.rel_amplitude * top)), 4, BLACK.filled())),
    )?;
    // Peaks explained by a frequency that has no mark of its own (mesh combinations, natural
    // frequencies) get their label beside the dot.
    let marked: Vec<&str> = plot
        .characteristic
        .iter()
        .map(|c| c.name.as_str())
        .collect();
    chart.draw_series(
        plot.peaks
            .iter()
            .filter(|p| p.freq_hz <= plot.f_max)
            .filter_map(|p| p.label.as_ref().map(|l| (p, l)))
            .filter(|(_, l)| !marked.contains(&l.as_str()))
            .map(|(p, l)| {
                Text::new(
                    l.clone(),
                    (
                        p.freq_hz,
                        clamp(p.rel_amplitude * top) * if log { 1.6 } else { 1.0 },
                    ),
                    (FONT, 16).into_font().color(&RGBColor(60, 60, 60)),
                )
            }),
    )?;
    Ok(())
}

/// Height of label row `row` in data units, just under the top of the axis.
fn label_height(bottom: f64, top: f64, row: usize, log: bool) -> f64 {
    let fraction = 0.03 + 0.034 * row as f64;
    if log {
        let (lb, lt) = (bottom.log10(), top.log10());
        10f64.powf(lt - fraction * (lt - lb))
    } else {
        top - fraction * (top - bottom)
    }
}
