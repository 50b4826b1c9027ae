//! # subt-report
//!
//! Figures and tables from subt-sim runs, for people who would rather look than read a CSV.
//!
//! - [`render_run`]: from a run directory (`log.csv`, `metrics.json`, optionally
//!   `world_outline.csv` and `centreline.csv`), writes PNG and SVG of
//!   - `distances`: the five measured distances over time, one panel per axis, true
//!     distances lighter, `d_s` dashed (the paper's Fig. 5/7/9);
//!   - `heading_rate`: the yaw-rate command over time, with the true yaw underneath;
//!   - `top_view`: the trajectory over the tunnel map, coloured by speed, start, end and
//!     collisions marked;
//!   - `solver_time`: the solve time of every step (log scale) by status, with the budget.
//! - [`campaign`]: planning a campaign (seeds x scenarios, shards) and merging its
//!   `metrics.json` files into one table and a figure of clearance and success.
//!
//! Text is drawn with an embedded DejaVu Sans ([`font`]); no system font library is needed.
#![deny(missing_docs)]

pub mod campaign;
pub mod error;
pub mod figures;
pub mod font;
pub mod run;
pub mod table;
pub mod world_map;

use std::path::{Path, PathBuf};

pub use error::ReportError;
pub use run::{RunData, RunInfo, RunLog};
pub use world_map::WorldMap;

use figures::{write_figure, DistancesFigure, HeadingRateFigure, SolverTimeFigure, TopViewFigure};

/// Renders every figure of the run directory `dir` into `dir` (PNG and SVG each) and returns
/// the written paths. Errors name the file and, for the log, the column.
pub fn render_run(dir: &Path) -> Result<Vec<PathBuf>, ReportError> {
    render_run_to(dir, dir)
}

/// Like [`render_run`], but writes the figures into `out_dir`.
pub fn render_run_to(dir: &Path, out_dir: &Path) -> Result<Vec<PathBuf>, ReportError> {
    let run = RunData::read(dir)?;
    let mut written = Vec::new();
    written.extend(write_figure(out_dir, &DistancesFigure::new(&run))?);
    written.extend(write_figure(out_dir, &HeadingRateFigure::new(&run))?);
    written.extend(write_figure(out_dir, &TopViewFigure::new(&run))?);
    written.extend(write_figure(out_dir, &SolverTimeFigure::new(&run))?);
    Ok(written)
}
