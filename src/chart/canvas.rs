//! What every chart shares: the embedded font, a canvas with its footnote, a padded axis span
//! that never hangs plotters, and the chart drawn when there is nothing to draw.

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

/// The font family every chart draws with (embedded DejaVu Sans).
pub const FONT: &str = "sans-serif";

pub(crate) fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // Embedded DejaVu Sans: readable text without system font libraries.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
    });
}

pub type PlotResult = Result<(), Box<dyn std::error::Error>>;

/// A white PNG canvas of `size` pixels at `path`, with `footnote` in grey at its foot (one
/// line per '\n'); returns the drawing area above the footnote. Every chart starts here.
pub(crate) fn canvas_with_footnote<'a>(
    path: &'a Path,
    size: (u32, u32),
    footnote: &str,
) -> Result<DrawingArea<BitMapBackend<'a>, Shift>, Box<dyn std::error::Error>> {
    register_font();
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE)?;
    let lines: Vec<&str> = footnote.lines().collect();
    for (k, line) in lines.iter().rev().enumerate() {
        root.draw(&Text::new(
            line.to_string(),
            (20, size.1 as i32 - 28 - 24 * k as i32),
            (FONT, 18).into_font().color(&RGBColor(90, 90, 90)),
        ))?;
    }
    Ok(root.margin(0, 30 + 24 * (lines.len() as u32).saturating_sub(1), 0, 0))
}

/// The span of the finite `values`, padded by `pad` of its width on each side (a single
/// value gets a small span), or `None` when no value is finite: a chart built on an empty or
/// infinite range would hang plotters.
pub(crate) fn padded_span(values: impl IntoIterator<Item = f64>, pad: f64) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if lo > hi {
        return None;
    }
    let width = (hi - lo).max(1e-12 * hi.abs().max(1.0));
    Some((lo - pad * width, hi + pad * width))
}

/// A chart with nothing to draw: its title and why, where the figure would have been.
pub(crate) fn plot_nothing(
    path: &Path,
    size: (u32, u32),
    title: &str,
    why: &str,
    footnote: &str,
) -> PlotResult {
    let root = canvas_with_footnote(path, size, footnote)?;
    root.draw(&Text::new(
        title.to_string(),
        (40, 40),
        (FONT, 28).into_font(),
    ))?;
    root.draw(&Text::new(
        why.to_string(),
        (40, size.1 as i32 / 2),
        (FONT, 26).into_font().color(&RGBColor(150, 30, 30)),
    ))?;
    root.present()?;
    Ok(())
}
