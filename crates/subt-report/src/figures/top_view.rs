//! A top view of the flown trajectory over the tunnel map, with the start, the end and any
//! collision marked. x and y have the same scale. The trajectory is coloured by speed, or by
//! time when the vehicle turns back (a `turn` or `return` phase, or an end much closer to the
//! start than its farthest point), so that the way out and the way back can be told apart.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::output::Figure;
use super::style::*;
use crate::run::{finite_span, RunData};

/// Width of the whole figure [px].
const WIDTH_PX: u32 = 1500;
/// Width of the colour-bar strip on the right [px].
const COLORBAR_PX: u32 = 140;
/// Outer margin of the map chart [px].
const MARGIN_PX: u32 = 20;
/// Left label area of the map chart [px].
const Y_LABEL_PX: u32 = 70;
/// Bottom label area of the map chart [px].
const X_LABEL_PX: u32 = 55;
/// Height limits of the figure [px].
const HEIGHT_RANGE_PX: (u32, u32) = (440, 1400);

/// The top view of one run (`top_view.png`, `top_view.svg`).
pub struct TopViewFigure<'a> {
    run: &'a RunData,
    /// Map x range, y range [m] (equal scale) and the figure height [px].
    x_range_m: (f64, f64),
    y_range_m: (f64, f64),
    height_px: u32,
    /// What the trajectory's colour shows.
    colour: ColourBy,
}

/// The quantity the trajectory's colour shows, with its scale.
#[derive(Debug, Clone, Copy, PartialEq)]
enum ColourBy {
    /// Speed, scale `0..max` [m/s].
    Speed { max_mps: f64 },
    /// Time, scale `t0..t1` [s].
    Time { t0_s: f64, t1_s: f64 },
}

impl ColourBy {
    /// `(low, high)` of the scale.
    fn range(&self) -> (f64, f64) {
        match *self {
            ColourBy::Speed { max_mps } => (0.0, max_mps),
            ColourBy::Time { t0_s, t1_s } => (t0_s, t1_s),
        }
    }

    /// The colour-bar caption.
    fn caption(&self) -> &'static str {
        match self {
            ColourBy::Speed { .. } => "speed [m/s]",
            ColourBy::Time { .. } => "time [s]",
        }
    }

    /// The legend text of the trajectory.
    fn legend(&self) -> &'static str {
        match self {
            ColourBy::Speed { .. } => "trajectory (colour = speed)",
            ColourBy::Time { .. } => "trajectory (colour = time)",
        }
    }
}

impl<'a> TopViewFigure<'a> {
    /// The figure for `run`; picks ranges and height so that x and y share one scale.
    pub fn new(run: &'a RunData) -> Self {
        let log = &run.log;
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        let mut grow = |p: [f64; 2]| {
            if p[0].is_finite() && p[1].is_finite() {
                for k in 0..2 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
        };
        for (&x, &y) in log.x_m.iter().zip(&log.y_m) {
            grow([x, y]);
        }
        if let Some((a, b)) = run.map.as_ref().and_then(|m| m.bounds_m()) {
            grow(a);
            grow(b);
        }
        if !lo[0].is_finite() {
            lo = [-1.0, -1.0];
            hi = [1.0, 1.0];
        }
        let pad = 1.0;
        let (dx, dy) = (
            (hi[0] - lo[0]).max(1.0) + 2.0 * pad,
            (hi[1] - lo[1]).max(1.0) + 2.0 * pad,
        );
        let plot_w = (WIDTH_PX - COLORBAR_PX - 2 * MARGIN_PX - Y_LABEL_PX) as f64;
        let fixed_h = TITLE_BAND_PX + 2 * MARGIN_PX + X_LABEL_PX;
        let wanted_h = fixed_h as f64 + plot_w * dy / dx;
        let height_px = (wanted_h.round() as u32).clamp(HEIGHT_RANGE_PX.0, HEIGHT_RANGE_PX.1);
        let plot_h = (height_px - fixed_h) as f64;
        let scale = (dx / plot_w).max(dy / plot_h); // metres per pixel
        let (cx, cy) = (0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]));
        let (hx, hy) = (0.5 * scale * plot_w, 0.5 * scale * plot_h);
        // Colour scale 0..max speed, rounded up to 0.1 m/s (a wider one washes the colours out).
        let top_speed = finite_span(&log.speed_mps)
            .map(|(_, h)| h)
            .unwrap_or(1.0)
            .max(0.1);
        let turns_back = log.mission_phase.iter().any(|p| p == "return" || p == "turn") || comes_back(log);
        let colour = if turns_back {
            let (t0_s, t1_s) = log.time_span_s();
            ColourBy::Time { t0_s, t1_s }
        } else {
            ColourBy::Speed {
                max_mps: (top_speed * 10.0).ceil() / 10.0,
            }
        };
        TopViewFigure {
            run,
            x_range_m: (cx - hx, cx + hx),
            y_range_m: (cy - hy, cy + hy),
            height_px,
            colour,
        }
    }

    /// Position [m] at time `t` (nearest logged step at or after it).
    fn position_at(&self, t: f64) -> Option<(f64, f64)> {
        let log = &self.run.log;
        let k = log
            .t_s
            .iter()
            .position(|&s| s >= t)
            .unwrap_or(log.len().saturating_sub(1));
        let (x, y) = (*log.x_m.get(k)?, *log.y_m.get(k)?);
        (x.is_finite() && y.is_finite()).then_some((x, y))
    }

    /// The legend corner that covers the fewest trajectory and wall points.
    fn legend_corner(&self) -> SeriesLabelPosition {
        let (x0, x1) = self.x_range_m;
        let (y0, y1) = self.y_range_m;
        let (w, h) = (0.3 * (x1 - x0), 0.4 * (y1 - y0));
        let corners = [
            (SeriesLabelPosition::UpperLeft, x0, y1 - h),
            (SeriesLabelPosition::UpperRight, x1 - w, y1 - h),
            (SeriesLabelPosition::LowerLeft, x0, y0),
            (SeriesLabelPosition::LowerRight, x1 - w, y0),
        ];
        let log = &self.run.log;
        let walls = self
            .run
            .map
            .iter()
            .flat_map(|m| m.walls_m.iter().flatten().map(|p| (p[0], p[1])));
        let points: Vec<(f64, f64)> = log
            .x_m
            .iter()
            .copied()
            .zip(log.y_m.iter().copied())
            .chain(walls)
            .collect();
        let mut best = (usize::MAX, SeriesLabelPosition::UpperLeft);
        for (pos, cx, cy) in corners {
            let n = points
                .iter()
                .filter(|p| p.0 >= cx && p.0 <= cx + w && p.1 >= cy && p.1 <= cy + h)
                .count();
            if n < best.0 {
                best = (n, pos);
            }
        }
        best.1
    }

    fn title(&self) -> String {
        let info = &self.run.info;
        let clearance = info
            .min_clearance_m
            .or_else(|| finite_span(&self.run.log.clearance_m).map(|(lo, _)| lo))
            .map(|c| format!(", min clearance {c:.2} m"))
            .unwrap_or_default();
        let outcome = match (info.collided, info.first_collision_s) {
            (true, Some(t)) => format!(", COLLISION at {t:.1} s"),
            (true, None) => ", COLLISION".to_string(),
            (false, _) => ", no collision".to_string(),
        };
        format!("Top view \u{2014} {}{clearance}{outcome}", info.label())
    }
}

impl Figure for TopViewFigure<'_> {
    fn stem(&self) -> &'static str {
        "top_view"
    }

    fn size(&self) -> (u32, u32) {
        (WIDTH_PX, self.height_px)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let log = &self.run.log;
        let (title, body) = root.split_vertically(TITLE_BAND_PX);
        draw_title(&title, &self.title())?;
        let (map_area, bar_area) = body.split_horizontally(WIDTH_PX - COLORBAR_PX);
        let mut chart = ChartBuilder::on(&map_area)
            .margin(MARGIN_PX)
            .x_label_area_size(X_LABEL_PX)
            .y_label_area_size(Y_LABEL_PX)
            .build_cartesian_2d(
                self.x_range_m.0..self.x_range_m.1,
                self.y_range_m.0..self.y_range_m.1,
            )?;
        mesh(&mut chart)
            .x_desc("x (world) [m]")
            .y_desc("y (world) [m]")
            .draw()?;

        if let Some(map) = &self.run.map {
            if !map.walls_m.is_empty() {
                chart
                    .draw_series(map.walls_m.iter().map(|s| {
                        PathElement::new(vec![(s[0][0], s[0][1]), (s[1][0], s[1][1])], WALL.stroke_width(2))
                    }))?
                    .label("walls at flight height")
                    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], WALL.stroke_width(2)));
            }
            if !map.centreline_m.is_empty() {
                for (i, line) in map.centreline_m.iter().enumerate() {
                    let series = chart.draw_series(DashedLineSeries::new(
                        line.iter().map(|p| (p[0], p[1])),
                        8,
                        6,
                        GUIDE.stroke_width(1),
                    ))?;
                    if i == 0 {
                        series.label("tunnel centreline").legend(|(x, y)| {
                            PathElement::new(vec![(x, y), (x + 24, y)], GUIDE.stroke_width(1))
                        });
                    }
                }
            }
        }

        let (c0, c1) = self.colour.range();
        let colour_values = match self.colour {
            ColourBy::Speed { .. } => &log.speed_mps,
            ColourBy::Time { .. } => &log.t_s,
        };
        let mut segments = Vec::with_capacity(log.len());
        // Consecutive steps whose colour falls in the same one of COLOUR_LEVELS levels share
        // one polyline (a few hundred elements instead of one per step).
        let points: Vec<(f64, f64)> = log.x_m.iter().copied().zip(log.y_m.iter().copied()).collect();
        let mut current: Option<(usize, Vec<(f64, f64)>)> = None;
        for (pair, value) in points.windows(2).zip(colour_values.iter().skip(1)) {
            let (a, b) = (pair[0], pair[1]);
            if ![a.0, a.1, b.0, b.1].iter().all(|v| v.is_finite()) {
                if let Some((level, line)) = current.take() {
                    segments.push(PathElement::new(line, level_colour(level).stroke_width(3)));
                }
                continue;
            }
            let u = ((value - c0) / (c1 - c0).max(1e-9)).clamp(0.0, 1.0);
            let level = if u.is_finite() {
                (u * (COLOUR_LEVELS - 1) as f64).round() as usize
            } else {
                0
            };
            match &mut current {
                Some((l, line)) if *l == level => line.push(b),
                _ => {
                    if let Some((l, line)) = current.take() {
                        segments.push(PathElement::new(line, level_colour(l).stroke_width(3)));
                    }
                    current = Some((level, vec![a, b]));
                }
            }
        }
        if let Some((level, line)) = current.take() {
            segments.push(PathElement::new(line, level_colour(level).stroke_width(3)));
        }
        chart
            .draw_series(segments)?
            .label(self.colour.legend())
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], colormap(0.5).stroke_width(3)));

        let first = (0..log.len()).find(|&k| log.x_m[k].is_finite() && log.y_m[k].is_finite());
        let last = (0..log.len())
            .rev()
            .find(|&k| log.x_m[k].is_finite() && log.y_m[k].is_finite());
        if let Some(k) = first {
            chart
                .draw_series(std::iter::once(Circle::new(
                    (log.x_m[k], log.y_m[k]),
                    9,
                    START.filled(),
                )))?
                .label("start")
                .legend(|(x, y)| Circle::new((x + 12, y), 6, START.filled()));
        }
        if let Some(k) = last {
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at((log.x_m[k], log.y_m[k]))
                        + Rectangle::new([(-7, -7), (7, 7)], BLACK.filled()),
                ))?
                .label("end")
                .legend(|(x, y)| Rectangle::new([(x + 6, y - 6), (x + 18, y + 6)], BLACK.filled()));
        }

        // Contacts: steps whose true clearance is below the body radius, and the reported
        // first collision.
        let mut contacts: Vec<(f64, f64)> = Vec::new();
        if let Some(radius) = self.run.info.body_radius_m {
            for k in 0..log.len() {
                if log.clearance_m[k].is_finite() && log.clearance_m[k] < radius {
                    contacts.push((log.x_m[k], log.y_m[k]));
                }
            }
        }
        if let Some(p) = self.run.info.first_collision_s.and_then(|t| self.position_at(t)) {
            contacts.push(p);
        }
        contacts.retain(|p| p.0.is_finite() && p.1.is_finite());
        if !contacts.is_empty() {
            chart
                .draw_series(
                    contacts
                        .into_iter()
                        .map(|p| Cross::new(p, 11, LIMIT.stroke_width(4))),
                )?
                .label("collision")
                .legend(|(x, y)| Cross::new((x + 12, y), 7, LIMIT.stroke_width(3)));
        }
        draw_legend(&mut chart, self.legend_corner(), 0.9)?;

        draw_colorbar(&bar_area, self.colour)
    }
}

/// Number of distinct trajectory colours.
const COLOUR_LEVELS: usize = 64;

/// The colour of level `level` of [`COLOUR_LEVELS`].
fn level_colour(level: usize) -> RGBColor {
    colormap(level as f64 / (COLOUR_LEVELS - 1) as f64)
}

/// Whether the vehicle ended much closer to its start than it once was (it turned back, by
/// mission or not): then the way out and the way back overlap and time tells them apart.
fn comes_back(log: &crate::run::RunLog) -> bool {
    let Some(k0) = (0..log.len()).find(|&k| log.x_m[k].is_finite() && log.y_m[k].is_finite()) else {
        return false;
    };
    let d: Vec<f64> = (0..log.len())
        .map(|k| (log.x_m[k] - log.x_m[k0]).hypot(log.y_m[k] - log.y_m[k0]))
        .filter(|d| d.is_finite())
        .collect();
    let far = d.iter().copied().fold(0.0, f64::max);
    let last = d.last().copied().unwrap_or(0.0);
    far > 2.0 && last < 0.7 * far
}

/// A vertical colour bar for the trajectory's colour scale.
fn draw_colorbar<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, colour: ColourBy) -> Drawn<DB> {
    let (lo, hi) = colour.range();
    let h = area.dim_in_pixel().1;
    let area = area.margin(MARGIN_PX, X_LABEL_PX + MARGIN_PX, 0, 10);
    let mut chart = ChartBuilder::on(&area)
        .caption(colour.caption(), font(LABEL_PX))
        .y_label_area_size(0)
        .right_y_label_area_size(60)
        .build_cartesian_2d(0.0..1.0, lo..hi)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .disable_y_mesh()
        .disable_x_axis()
        .label_style(font(LABEL_PX))
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .y_labels(((h / 120) as usize).max(3))
        .draw()?;
    let steps = 100;
    chart.draw_series((0..steps).map(|i| {
        let (a, b) = (i as f64 / steps as f64, (i + 1) as f64 / steps as f64);
        Rectangle::new(
            [(0.0, lo + a * (hi - lo)), (1.0, lo + b * (hi - lo))],
            colormap(0.5 * (a + b)).filled(),
        )
    }))?;
    Ok(())
}
