//! Top views of the junction passes of `subt_simple_tunnel_loop` (issue 9): the 4-way at
//! (40, 0), where the route turns north, and the T at (80, 0), where it goes on south, with
//! the walls at flight height and the trajectories of runs flown in different modes (e.g.
//! `planes` and `paper-axes`, both with the scenario's route hints; optionally a third run
//! without hints). Each panel's legend gives the run's smallest wall clearance inside it.
//!
//! ```sh
//! subt sim --scenario subt_simple_tunnel_loop --out /tmp/loop_planes
//! # ... the same with [controller.perception] mode = "paper-axes" -> /tmp/loop_axes
//! cargo run --release -p subt-report --example junction_pass -- docs/figures \
//!     planes=/tmp/loop_planes paper-axes=/tmp/loop_axes
//! ```
//!
//! Writes `junction_pass.png` and `junction_pass.svg` into the first argument's directory.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use subt_report::figures::style::*;
use subt_report::figures::{write_figure, Figure};
use subt_report::table::CsvTable;
use subt_report::{ReportError, RunData};

/// One panel: a square window of the world, `(centre x, centre y, half-width)` [m], and its
/// caption.
const PANELS: [(f64, f64, f64, &str); 2] = [
    (40.0, 0.0, 11.0, "4-way at (40, 0): the route turns north"),
    (80.0, 0.0, 11.0, "T at (80, 0): the route goes on south"),
];
/// Colours of the runs, in argument order.
const RUN_COLOURS: [RGBColor; 3] = [MEASURED, COMMAND, GUIDE];
const PANEL_PX: u32 = 760;

struct Run {
    label: String,
    data: RunData,
    wall_clearance_m: Option<Vec<f64>>,
}

struct JunctionFigure {
    runs: Vec<Run>,
}

impl Run {
    fn read(label: &str, dir: &Path) -> Result<Self, ReportError> {
        let data = RunData::read(dir)?;
        let table = CsvTable::read(&dir.join("log.csv"))?;
        let wall_clearance_m = table.optional_numbers("wall_clearance_m")?;
        Ok(Run {
            label: label.to_string(),
            data,
            wall_clearance_m,
        })
    }

    /// Smallest wall clearance [m] while inside the window, in flight.
    fn min_wall_clearance_in(&self, (cx, cy, hw): (f64, f64, f64)) -> Option<f64> {
        let log = &self.data.log;
        let wall = self.wall_clearance_m.as_ref()?;
        (0..log.len())
            .filter(|&k| (log.x_m[k] - cx).abs() <= hw && (log.y_m[k] - cy).abs() <= hw)
            .filter(|&k| !matches!(log.mission_phase[k].as_str(), "takeoff" | "land" | "landed"))
            .map(|k| wall[k])
            .filter(|c| c.is_finite())
            .reduce(f64::min)
    }
}

impl Figure for JunctionFigure {
    fn stem(&self) -> &'static str {
        "junction_pass"
    }

    fn size(&self) -> (u32, u32) {
        (2 * PANEL_PX, PANEL_PX + TITLE_BAND_PX)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let (title, body) = root.split_vertically(TITLE_BAND_PX);
        let scenario = self.runs[0].data.info.label();
        draw_title(&title, &format!("Junction passes \u{2014} {scenario}"))?;
        let (left, right) = body.split_horizontally(PANEL_PX);
        for (area, panel) in [left, right].iter().zip(PANELS) {
            self.draw_panel(area, panel)?;
        }
        Ok(())
    }
}

impl JunctionFigure {
    fn draw_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        (cx, cy, hw, caption): (f64, f64, f64, &str),
    ) -> Drawn<DB> {
        let mut chart = ChartBuilder::on(area)
            .caption(caption, font(CAPTION_PX))
            .margin(16)
            .x_label_area_size(50)
            .y_label_area_size(60)
            .build_cartesian_2d(cx - hw..cx + hw, cy - hw..cy + hw)?;
        mesh(&mut chart)
            .x_desc("x (world) [m]")
            .y_desc("y (world) [m]")
            .draw()?;
        let inside = |p: &[f64; 2]| (p[0] - cx).abs() <= hw + 1.0 && (p[1] - cy).abs() <= hw + 1.0;
        if let Some(map) = &self.runs[0].data.map {
            let walls = map.walls_m.iter().filter(|s| inside(&s[0]) || inside(&s[1]));
            chart
                .draw_series(walls.map(|s| {
                    PathElement::new(vec![(s[0][0], s[0][1]), (s[1][0], s[1][1])], WALL.stroke_width(2))
                }))?
                .label("walls at flight height")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], WALL.stroke_width(2)));
            for line in &map.centreline_m {
                chart.draw_series(DashedLineSeries::new(
                    line.iter().map(|p| (p[0], p[1])),
                    8,
                    6,
                    GUIDE.stroke_width(1),
                ))?;
            }
        }
        for (run, colour) in self.runs.iter().zip(RUN_COLOURS) {
            let log = &run.data.log;
            // the parts of the trajectory inside the window, each a polyline
            let mut lines: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
            for (&x, &y) in log.x_m.iter().zip(&log.y_m) {
                if inside(&[x, y]) && x.is_finite() && y.is_finite() {
                    lines.last_mut().expect("one line").push((x, y));
                } else if !lines.last().expect("one line").is_empty() {
                    lines.push(Vec::new());
                }
            }
            let label = match run.min_wall_clearance_in((cx, cy, hw)) {
                Some(c) => format!("{} (nearest wall here {c:.2} m)", run.label),
                None => run.label.clone(),
            };
            let style = colour.stroke_width(3);
            let mut first = true;
            for line in lines.into_iter().filter(|l| l.len() >= 2) {
                let series = chart.draw_series(LineSeries::new(line, style))?;
                if first {
                    series
                        .label(label.clone())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style));
                    first = false;
                }
            }
        }
        draw_legend(&mut chart, SeriesLabelPosition::LowerLeft, 0.9)
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(
        args.next()
            .ok_or("usage: junction_pass OUT_DIR LABEL=RUN_DIR...")?,
    );
    let mut runs = Vec::new();
    for arg in args {
        let (label, dir) = arg.split_once('=').ok_or("runs are given as LABEL=RUN_DIR")?;
        runs.push(Run::read(label, Path::new(dir))?);
    }
    if runs.is_empty() || runs.len() > RUN_COLOURS.len() {
        return Err(format!("give 1 to {} runs", RUN_COLOURS.len()).into());
    }
    for path in write_figure(&out, &JunctionFigure { runs })? {
        println!("{}", path.display());
    }
    Ok(())
}
