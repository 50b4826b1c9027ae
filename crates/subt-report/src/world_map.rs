//! The tunnel map for the top view: wall segments cut at flight height and the centreline.
//!
//! Read from the run directory: `world_outline.csv` with one wall segment per row
//! (`x0_m,y0_m,x1_m,y1_m`), and the centreline from `centreline.csv` (`x_m,y_m`, in path
//! order). Both are optional; a missing file leaves that part of the map empty.

use std::path::Path;

use crate::error::ReportError;
use crate::table::CsvTable;

/// Wall segments file inside a run directory.
pub const OUTLINE_FILE: &str = "world_outline.csv";
/// Centreline file inside a run directory.
pub const CENTRELINE_FILE: &str = "centreline.csv";

/// A 2D map of the tunnel, world frame, metres.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WorldMap {
    /// Wall segments at flight height, `[[x0, y0], [x1, y1]]` [m].
    pub walls_m: Vec<[[f64; 2]; 2]>,
    /// The main tunnel's centreline [m], in path order.
    pub centreline_m: Vec<[f64; 2]>,
}

impl WorldMap {
    /// Reads the map files of `dir`; `None` when neither exists.
    pub fn read_dir(dir: &Path) -> Result<Option<Self>, ReportError> {
        let outline = dir.join(OUTLINE_FILE);
        let centreline = dir.join(CENTRELINE_FILE);
        if !outline.exists() && !centreline.exists() {
            return Ok(None);
        }
        let mut map = WorldMap::default();
        if outline.exists() {
            map.walls_m = read_walls(&CsvTable::read(&outline)?)?;
        }
        if centreline.exists() {
            map.centreline_m = read_points(&CsvTable::read(&centreline)?)?;
        }
        Ok(Some(map))
    }

    /// `(min, max)` corners of everything in the map, `None` when empty.
    pub fn bounds_m(&self) -> Option<([f64; 2], [f64; 2])> {
        let points = self.walls_m.iter().flatten().chain(self.centreline_m.iter());
        points
            .filter(|p| p[0].is_finite() && p[1].is_finite())
            .fold(None, |acc, p| match acc {
                None => Some((*p, *p)),
                Some((lo, hi)) => Some((
                    [lo[0].min(p[0]), lo[1].min(p[1])],
                    [hi[0].max(p[0]), hi[1].max(p[1])],
                )),
            })
    }
}

const MAP: &str = "the top view's tunnel map";

fn read_walls(table: &CsvTable) -> Result<Vec<[[f64; 2]; 2]>, ReportError> {
    let x0 = table.numbers("x0_m", MAP)?;
    let y0 = table.numbers("y0_m", MAP)?;
    let x1 = table.numbers("x1_m", MAP)?;
    let y1 = table.numbers("y1_m", MAP)?;
    Ok((0..x0.len())
        .map(|k| [[x0[k], y0[k]], [x1[k], y1[k]]])
        .filter(|s| s.iter().flatten().all(|v| v.is_finite()))
        .collect())
}

fn read_points(table: &CsvTable) -> Result<Vec<[f64; 2]>, ReportError> {
    let x = table.numbers("x_m", MAP)?;
    let y = table.numbers("y_m", MAP)?;
    Ok(x.into_iter()
        .zip(y)
        .map(|(x, y)| [x, y])
        .filter(|p| p[0].is_finite() && p[1].is_finite())
        .collect())
}
