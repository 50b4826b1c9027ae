//! The tunnel map for the top view: wall segments cut at flight height and the centreline.
//!
//! Read from the run directory: `world_outline.csv` with one segment per row
//! (`kind,x0_m,y0_m,x1_m,y1_m`, `kind` = `wall` for the mesh cut at flight height or `path`
//! for the centreline; without a `kind` column every row is a wall), and optionally the
//! centreline as points from `centreline.csv` (`x_m,y_m`, in path order). A missing file
//! leaves that part of the map empty.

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
    /// The main tunnel's centreline [m] as polylines, each in path order.
    pub centreline_m: Vec<Vec<[f64; 2]>>,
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
            let (walls, path) = read_segments(&CsvTable::read(&outline)?)?;
            map.walls_m = walls;
            map.centreline_m = chain(&path);
        }
        if centreline.exists() {
            map.centreline_m.push(read_points(&CsvTable::read(&centreline)?)?);
        }
        map.centreline_m.retain(|line| line.len() >= 2);
        Ok(Some(map))
    }

    /// `(min, max)` corners of everything in the map, `None` when empty.
    pub fn bounds_m(&self) -> Option<([f64; 2], [f64; 2])> {
        let points = self
            .walls_m
            .iter()
            .flatten()
            .chain(self.centreline_m.iter().flatten());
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

type Segment = [[f64; 2]; 2];

/// Wall and path segments of an outline table.
fn read_segments(table: &CsvTable) -> Result<(Vec<Segment>, Vec<Segment>), ReportError> {
    let x0 = table.numbers("x0_m", MAP)?;
    let y0 = table.numbers("y0_m", MAP)?;
    let x1 = table.numbers("x1_m", MAP)?;
    let y1 = table.numbers("y1_m", MAP)?;
    let kinds = if table.has_column("kind") {
        Some(table.texts("kind", MAP)?)
    } else {
        None
    };
    let (mut walls, mut path) = (Vec::new(), Vec::new());
    for k in 0..x0.len() {
        let s = [[x0[k], y0[k]], [x1[k], y1[k]]];
        if !s.iter().flatten().all(|v| v.is_finite()) {
            continue;
        }
        match kinds.as_ref().map(|kinds| kinds[k]) {
            Some("path") | Some("centreline") => path.push(s),
            _ => walls.push(s),
        }
    }
    Ok((walls, path))
}

/// Joins consecutive segments that share an end into polylines.
fn chain(segments: &[Segment]) -> Vec<Vec<[f64; 2]>> {
    let mut lines: Vec<Vec<[f64; 2]>> = Vec::new();
    for s in segments {
        match lines.last_mut() {
            Some(line)
                if line
                    .last()
                    .is_some_and(|p| (p[0] - s[0][0]).hypot(p[1] - s[0][1]) < 1e-6) =>
            {
                line.push(s[1])
            }
            _ => lines.push(vec![s[0], s[1]]),
        }
    }
    lines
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_split_walls_from_the_path_and_the_path_is_chained() {
        let text = "kind,x0_m,y0_m,x1_m,y1_m\nwall,0,2,1,2\npath,0,0,1,0\npath,1,0,2,0\nwall,0,-2,1,-2\npath,5,5,6,5\n";
        let (walls, path) = read_segments(&CsvTable::parse(Path::new("o.csv"), text).unwrap()).unwrap();
        assert_eq!(walls.len(), 2);
        let lines = chain(&path);
        assert_eq!(
            lines,
            vec![
                vec![[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]],
                vec![[5.0, 5.0], [6.0, 5.0]]
            ]
        );
    }
}
