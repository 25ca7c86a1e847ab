//! The pictures every frontend draws the same way: PNG charts of spectra, Campbell diagrams,
//! margin maps, speed responses, sensitivity indices and optimization histories, with the
//! embedded font. Each `plot_*` draws to the path it is given; [`save`] writes a chart
//! atomically through [`crate::dataset`], so a failed drawing leaves nothing behind.

pub mod campbell;
mod canvas;
pub mod margin_map;
pub mod optimize;
pub mod pareto;
pub mod response;
pub mod sensitivity;
pub mod spectrum;

use crate::util::error_kind::ErrorKind;
use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::dataset::{write_with, DatasetError};

pub(crate) use canvas::register_font;
pub use canvas::{PlotResult, FONT};

/// A chart that could not be drawn or written.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ChartError {
    /// plotters failed to draw (a font, an encoder, a range it cannot handle).
    #[error("plotting {path}: {message}")]
    Draw { path: PathBuf, message: String },
    /// The drawn file could not be written into place.
    #[error(transparent)]
    Write(#[from] DatasetError),
}

impl ChartError {
    /// A file that could not be written is the dataset layer's kind; a drawing that failed
    /// is gearsweep's own.
    pub fn kind(&self) -> ErrorKind {
        match self {
            ChartError::Write(e) => e.kind(),
            ChartError::Draw { .. } => ErrorKind::Internal,
        }
    }
}

/// Draws a chart into `path` atomically: `draw` gets a temporary path beside it.
pub(crate) fn save(path: &Path, draw: impl FnOnce(&Path) -> PlotResult) -> Result<(), ChartError> {
    write_with(path, |tmp| {
        draw(tmp).map_err(|e| ChartError::Draw {
            path: path.to_path_buf(),
            message: e.to_string(),
        })
    })
}

/// A chart drawn into PNG bytes (for a page that embeds it).
pub(crate) fn render_png(draw: impl FnOnce(&Path) -> PlotResult) -> Result<Vec<u8>, ChartError> {
    crate::dataset::through_scratch_file(".png", |tmp| {
        draw(tmp).map_err(|e| ChartError::Draw {
            path: PathBuf::from("(a page's chart)"),
            message: e.to_string(),
        })
    })
}
