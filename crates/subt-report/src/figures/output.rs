//! One drawing, two files: every [`Figure`] is drawn once on a bitmap (PNG) and once on an
//! SVG backend, from the same code.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::style::Drawn;
use crate::error::ReportError;
use crate::font::ensure_font;

/// A figure that can be drawn on any plotters backend.
pub trait Figure {
    /// File stem, e.g. `distances` for `distances.png` and `distances.svg`.
    fn stem(&self) -> &'static str;
    /// Size in pixels (width, height).
    fn size(&self) -> (u32, u32);
    /// Draws the whole figure on `root` (already filled white).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB>;
}

fn draw_error(file: &Path, e: impl std::fmt::Display) -> ReportError {
    ReportError::Draw {
        file: file.to_path_buf(),
        message: e.to_string(),
    }
}

fn draw_on<DB: DrawingBackend>(
    figure: &impl Figure,
    root: DrawingArea<DB, Shift>,
    file: &Path,
) -> Result<(), ReportError> {
    root.fill(&WHITE).map_err(|e| draw_error(file, e))?;
    figure.draw(&root).map_err(|e| draw_error(file, e))?;
    root.present().map_err(|e| draw_error(file, e))
}

/// Writes `dir/<stem>.png` and `dir/<stem>.svg`; returns both paths.
pub fn write_figure(dir: &Path, figure: &impl Figure) -> Result<Vec<PathBuf>, ReportError> {
    ensure_font()?;
    std::fs::create_dir_all(dir).map_err(|e| ReportError::io(dir, e))?;
    let size = figure.size();
    let png = dir.join(format!("{}.png", figure.stem()));
    draw_on(figure, BitMapBackend::new(&png, size).into_drawing_area(), &png)?;
    let svg = dir.join(format!("{}.svg", figure.stem()));
    draw_on(figure, SVGBackend::new(&svg, size).into_drawing_area(), &svg)?;
    Ok(vec![png, svg])
}
