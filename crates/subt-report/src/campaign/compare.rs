//! The comparison figure of two runs on the same tunnel (`subt campaign compare A B`): both
//! trajectories over the tunnel map (walls at flight height), each coloured by its outcome
//! (success green-blue, failure red) with its end and any collision marked, and below it each
//! run's speed and nearest horizontal wall over time. Used for the README's "a failing and a
//! passing flight" figure (`docs/figures/baselines_*.png`).

use plotters::coord::Shift;
use plotters::prelude::*;

use super::merge::CampaignRow;
use crate::error::ReportError;
use crate::figures::style::*;
use crate::figures::Figure;
use crate::run::{finite_span, RunData, METRICS_FILE};

/// Figure width [px].
const WIDTH_PX: u32 = 1500;
/// Height of the map [px].
const MAP_PX: u32 = 620;
/// Height of each time plot [px].
const PLOT_PX: u32 = 300;

/// One run of the comparison.
struct Flight {
    data: RunData,
    row: CampaignRow,
}

impl Flight {
    fn label(&self) -> String {
        let r = &self.row;
        let outcome = if r.success() {
            "success".to_string()
        } else if r.collided {
            format!("COLLISION at {:.1} s", r.first_collision_s.unwrap_or(f64::NAN))
        } else {
            format!("FAILED, coverage {:.0}%", 100.0 * r.path_coverage.unwrap_or(0.0))
        };
        let wall = r
            .min_wall_true_m
            .map(|w| format!(", nearest wall {w:.2} m"))
            .unwrap_or_default();
        format!("{} (seed {}): {outcome}{wall}", r.controller, r.seed)
    }

    fn colour(&self) -> RGBColor {
        if self.row.success() {
            MEASURED
        } else {
            LIMIT
        }
    }
}

/// Two (or more) runs on one tunnel (`comparison.png`, `comparison.svg`).
pub struct ComparisonFigure {
    flights: Vec<Flight>,
    title: String,
}

impl ComparisonFigure {
    /// Reads the run directories (each with `log.csv`, `metrics.json` and
    /// `world_outline.csv`, i.e. flown with `--log`).
    pub fn read(dirs: &[std::path::PathBuf], title: &str) -> Result<Self, ReportError> {
        let flights = dirs
            .iter()
            .map(|d| {
                Ok(Flight {
                    data: RunData::read(d)?,
                    row: CampaignRow::read(&d.join(METRICS_FILE), None)?,
                })
            })
            .collect::<Result<Vec<_>, ReportError>>()?;
        Ok(ComparisonFigure {
            flights,
            title: title.to_string(),
        })
    }

    fn map_range(&self) -> ((f64, f64), (f64, f64)) {
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for f in &self.flights {
            let pts = f.data.log.x_m.iter().zip(&f.data.log.y_m).map(|(x, y)| [*x, *y]);
            let map = f
                .data
                .map
                .as_ref()
                .and_then(|m| m.bounds_m())
                .into_iter()
                .flat_map(|(a, b)| [a, b]);
            for p in pts.chain(map).filter(|p| p[0].is_finite() && p[1].is_finite()) {
                for k in 0..2 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
        }
        if !lo[0].is_finite() {
            return ((-1.0, 1.0), (-1.0, 1.0));
        }
        // Equal scale: the map's aspect decides the y span.
        let plot_w = WIDTH_PX as f64 - 120.0;
        let plot_h = MAP_PX as f64 - 110.0;
        let scale = ((hi[0] - lo[0] + 2.0) / plot_w).max((hi[1] - lo[1] + 2.0) / plot_h);
        let (cx, cy) = (0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]));
        (
            (cx - 0.5 * scale * plot_w, cx + 0.5 * scale * plot_w),
            (cy - 0.5 * scale * plot_h, cy + 0.5 * scale * plot_h),
        )
    }

    fn draw_map<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let (xr, yr) = self.map_range();
        let mut chart = ChartBuilder::on(area)
            .caption("top view (walls at flight height)", font(CAPTION_PX))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
        mesh(&mut chart).x_desc("x (world) [m]").y_desc("y [m]").draw()?;
        if let Some(map) = self.flights.first().and_then(|f| f.data.map.as_ref()) {
            chart
                .draw_series(map.walls_m.iter().map(|s| {
                    PathElement::new(vec![(s[0][0], s[0][1]), (s[1][0], s[1][1])], WALL.stroke_width(2))
                }))?
                .label("walls")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], WALL.stroke_width(2)));
        }
        for f in &self.flights {
            let log = &f.data.log;
            let colour = f.colour();
            let line: Vec<(f64, f64)> = log
                .x_m
                .iter()
                .zip(&log.y_m)
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .map(|(x, y)| (*x, *y))
                .collect();
            if let Some(&end) = line.last() {
                chart.draw_series(std::iter::once(
                    EmptyElement::at(end) + Rectangle::new([(-7, -7), (7, 7)], colour.filled()),
                ))?;
            }
            chart
                .draw_series(std::iter::once(PathElement::new(line, colour.stroke_width(3))))?
                .label(f.label())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(3)));
        }
        draw_legend(&mut chart, SeriesLabelPosition::UpperLeft, 0.9)?;
        Ok(())
    }

    fn draw_series<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        caption: &str,
        y_desc: &str,
        values: impl Fn(&Flight) -> Vec<f64>,
    ) -> Drawn<DB> {
        let t1 = self
            .flights
            .iter()
            .filter_map(|f| finite_span(&f.data.log.t_s).map(|s| s.1))
            .fold(1.0, f64::max);
        let all: Vec<f64> = self
            .flights
            .iter()
            .flat_map(&values)
            .filter(|v| v.is_finite())
            .collect();
        let hi = all.iter().copied().fold(0.1_f64, f64::max) * 1.1;
        let mut chart = ChartBuilder::on(area)
            .caption(caption, font(CAPTION_PX))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..t1, 0.0..hi)?;
        mesh(&mut chart).x_desc("time [s]").y_desc(y_desc).draw()?;
        for f in &self.flights {
            let v = values(f);
            let line: Vec<(f64, f64)> = f
                .data
                .log
                .t_s
                .iter()
                .zip(&v)
                .filter(|(t, v)| t.is_finite() && v.is_finite())
                .map(|(t, v)| (*t, v.clamp(0.0, hi)))
                .collect();
            chart.draw_series(std::iter::once(PathElement::new(
                decimate(line, MAX_LINE_POINTS),
                f.colour().stroke_width(2),
            )))?;
        }
        Ok(())
    }
}

impl Figure for ComparisonFigure {
    fn stem(&self) -> &'static str {
        "comparison"
    }

    fn size(&self) -> (u32, u32) {
        (WIDTH_PX, TITLE_BAND_PX + MAP_PX + 2 * PLOT_PX)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let (title, body) = root.split_vertically(TITLE_BAND_PX);
        draw_title(&title, &self.title)?;
        let (map, rest) = body.split_vertically(MAP_PX);
        self.draw_map(&map)?;
        let (speed, clearance) = rest.split_vertically(PLOT_PX);
        self.draw_series(&speed, "horizontal speed", "speed [m/s]", |f| {
            f.data.log.speed_mps.clone()
        })?;
        self.draw_series(
            &clearance,
            "nearest wall along x+, x-, y+, y- (true)",
            "distance [m]",
            |f| {
                let t = &f.data.log.true_m;
                (0..f.data.log.len())
                    .map(|k| t[..4].iter().map(|v| v[k]).fold(f64::INFINITY, f64::min))
                    .collect()
            },
        )
    }
}
