//! The campaign figure: per scenario, the distribution of the runs' minimum clearance (box
//! of the quartiles, every run as a dot, failures in red, `d_s` and `d_s - 0.15 m` drawn),
//! and the success rate as bars.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::merge::CampaignRow;
use super::summary::{quantile, ScenarioSummary, SUCCESS_COVERAGE};
use crate::figures::style::*;
use crate::figures::Figure;

/// Tolerance under `d_s` that the clearance should stay within (issue 3's "done when") [m].
pub const CLEARANCE_TOLERANCE_M: f64 = 0.15;

/// The campaign figure (`campaign.png`, `campaign.svg`).
pub struct CampaignFigure<'a> {
    rows: &'a [CampaignRow],
    summaries: &'a [ScenarioSummary],
}

impl<'a> CampaignFigure<'a> {
    /// The figure of `rows`, grouped as in `summaries`.
    pub fn new(rows: &'a [CampaignRow], summaries: &'a [ScenarioSummary]) -> Self {
        CampaignFigure { rows, summaries }
    }
}

/// A deterministic jitter in [-1, 1] for dot `i`.
fn jitter(i: usize) -> f64 {
    let z = (i as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    ((z >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

/// Splits a long category name into two lines: before ` (` if there is one, else after the
/// `_` (or before the space) nearest its middle.
fn label_lines(name: &str) -> Vec<String> {
    if name.chars().count() <= 16 {
        return vec![name.to_string()];
    }
    if let Some(i) = name.find(" (") {
        return vec![name[..i].to_string(), name[i + 1..].to_string()];
    }
    let mid = name.len() / 2;
    // Cut after an underscore, before a space or parenthesis.
    let cut = name
        .char_indices()
        .filter_map(|(i, c)| match c {
            '_' => Some(i + 1),
            ' ' | '(' => Some(i),
            _ => None,
        })
        .filter(|&i| i > 0 && i < name.len())
        .min_by_key(|i| i.abs_diff(mid));
    match cut {
        Some(i) => vec![
            name[..i].trim_end().to_string(),
            name[i..].trim_start().to_string(),
        ],
        None => vec![name.to_string()],
    }
}

impl Figure for CampaignFigure<'_> {
    fn stem(&self) -> &'static str {
        "campaign"
    }

    fn size(&self) -> (u32, u32) {
        let n = self.summaries.len().max(1) as u32;
        ((900 + 150 * n).min(2400), 820)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let runs = self.rows.len();
        let ok = self.rows.iter().filter(|r| r.success()).count();
        let (title, body) = root.split_vertically(TITLE_BAND_PX);
        draw_title(
            &title,
            &format!(
                "Campaign: {runs} runs, {ok} successes ({:.1}%) \u{2014} no collision and coverage \u{2265} {:.0}%",
                100.0 * ok as f64 / runs.max(1) as f64,
                100.0 * SUCCESS_COVERAGE
            ),
        )?;
        let (w, _) = body.dim_in_pixel();
        let (left, right) = body.split_horizontally((w as f64 * 0.62) as u32);
        self.draw_clearance(root, &left)?;
        self.draw_success(root, &right)
    }
}

impl CampaignFigure<'_> {
    /// Category names under a chart whose x is the group index, drawn on `root`.
    fn draw_categories<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        to_pixel: impl Fn(f64) -> (i32, i32),
    ) -> Drawn<DB> {
        let style = font(LABEL_PX).pos(Pos::new(HPos::Center, VPos::Top));
        for (k, g) in self.summaries.iter().enumerate() {
            let (x, y) = to_pixel(k as f64);
            for (line, text) in label_lines(&g.group).iter().enumerate() {
                root.draw_text(text, &style, (x, y + 8 + line as i32 * (LABEL_PX as i32 + 3)))?;
            }
        }
        Ok(())
    }

    fn draw_clearance<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        area: &DrawingArea<DB, Shift>,
    ) -> Drawn<DB> {
        let n = self.summaries.len().max(1);
        let all: Vec<f64> = self
            .summaries
            .iter()
            .flat_map(|g| g.clearances.iter().map(|c| c.0))
            .collect();
        let d_s = self
            .summaries
            .iter()
            .filter_map(|g| g.safety_distance_m)
            .reduce(f64::min);
        let lo = quantile(&all, 0.0)
            .min(d_s.map_or(f64::INFINITY, |d| d - CLEARANCE_TOLERANCE_M))
            .min(0.0);
        let hi = quantile(&all, 1.0).max(d_s.unwrap_or(0.0));
        let (lo, hi) = padded(lo, if hi.is_finite() { hi } else { 1.0 }, 0.06);
        let mut chart = ChartBuilder::on(area)
            .caption("minimum true clearance per run", font(CAPTION_PX))
            .margin_left(16)
            .margin_right(20)
            .margin_top(6)
            .x_label_area_size(70)
            .y_label_area_size(80)
            .build_cartesian_2d(-0.5..(n as f64 - 0.5), lo..hi)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(0)
            .bold_line_style(GRID)
            .light_line_style(GRID_LIGHT)
            .y_desc("clearance [m]")
            .axis_desc_style(font(AXIS_DESC_PX))
            .label_style(font(LABEL_PX))
            .y_label_formatter(&tick)
            .draw()?;
        if let Some(d) = d_s {
            chart
                .draw_series(DashedLineSeries::new(
                    [(-0.5, d), (n as f64 - 0.5, d)],
                    10,
                    6,
                    LIMIT.stroke_width(2),
                ))?
                .label(format!("d_s = {d:.2} m"))
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], LIMIT.stroke_width(2)));
            let t = d - CLEARANCE_TOLERANCE_M;
            chart
                .draw_series(DashedLineSeries::new(
                    [(-0.5, t), (n as f64 - 0.5, t)],
                    3,
                    4,
                    LIMIT.stroke_width(1),
                ))?
                .label(format!("d_s \u{2212} {CLEARANCE_TOLERANCE_M} m"))
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], LIMIT.stroke_width(1)));
        }
        let mut dot = 0;
        for (k, g) in self.summaries.iter().enumerate() {
            let x = k as f64;
            let v: Vec<f64> = g.clearances.iter().map(|c| c.0).collect();
            let (q1, q2, q3) = (quantile(&v, 0.25), quantile(&v, 0.5), quantile(&v, 0.75));
            let (vmin, vmax) = (quantile(&v, 0.0), quantile(&v, 1.0));
            chart.draw_series([
                PathElement::new(vec![(x, vmin), (x, q1)], WALL.stroke_width(1)),
                PathElement::new(vec![(x, q3), (x, vmax)], WALL.stroke_width(1)),
            ])?;
            chart.draw_series(std::iter::once(Rectangle::new(
                [(x - 0.3, q1), (x + 0.3, q3)],
                TRUTH.mix(0.5).filled(),
            )))?;
            chart.draw_series(std::iter::once(Rectangle::new(
                [(x - 0.3, q1), (x + 0.3, q3)],
                WALL.stroke_width(1),
            )))?;
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(x - 0.3, q2), (x + 0.3, q2)],
                WALL.stroke_width(3),
            )))?;
            for &(c, success) in &g.clearances {
                let color = if success {
                    MEASURED.mix(0.75)
                } else {
                    LIMIT.mix(0.9)
                };
                chart.draw_series(std::iter::once(Circle::new(
                    (x + 0.22 * jitter(dot), c),
                    3,
                    color.filled(),
                )))?;
                dot += 1;
            }
        }
        // Legend entries for the dots and the box.
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label("run, success")
            .legend(|(x, y)| Circle::new((x + 12, y), 4, MEASURED.filled()));
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label("run, failure")
            .legend(|(x, y)| Circle::new((x + 12, y), 4, LIMIT.filled()));
        chart
            .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())?
            .label("quartiles, median; whiskers min-max")
            .legend(|(x, y)| Rectangle::new([(x + 2, y - 6), (x + 22, y + 6)], TRUTH.filled()));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.9))
            .border_style(GUIDE)
            .label_font(font(LEGEND_PX))
            .draw()?;
        let bottom = lo;
        self.draw_categories(root, |x| chart.backend_coord(&(x, bottom)))
    }

    fn draw_success<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        area: &DrawingArea<DB, Shift>,
    ) -> Drawn<DB> {
        let n = self.summaries.len().max(1);
        let mut chart = ChartBuilder::on(area)
            .caption("success rate", font(CAPTION_PX))
            .margin_left(10)
            .margin_right(24)
            .margin_top(6)
            .x_label_area_size(70)
            .y_label_area_size(70)
            .build_cartesian_2d(-0.5..(n as f64 - 0.5), 0.0..110.0)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(0)
            .bold_line_style(GRID)
            .light_line_style(GRID_LIGHT)
            .y_desc("success [%]")
            .axis_desc_style(font(AXIS_DESC_PX))
            .label_style(font(LABEL_PX))
            .y_label_formatter(&|v| {
                if *v <= 100.0 {
                    format!("{v:.0}")
                } else {
                    String::new()
                }
            })
            .draw()?;
        for (k, g) in self.summaries.iter().enumerate() {
            let x = k as f64;
            let rate = 100.0 * g.success_rate();
            let color = if g.successes == g.runs { START } else { COMMAND };
            chart.draw_series(std::iter::once(Rectangle::new(
                [(x - 0.32, 0.0), (x + 0.32, rate)],
                color.filled(),
            )))?;
            chart.draw_series(std::iter::once(Text::new(
                format!("{}/{}", g.successes, g.runs),
                (x, rate + 1.5),
                font(LEGEND_PX).pos(Pos::new(HPos::Center, VPos::Bottom)),
            )))?;
        }
        self.draw_categories(root, |x| chart.backend_coord(&(x, 0.0)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_labels_split_near_the_middle() {
        assert_eq!(label_lines("short"), vec!["short"]);
        assert_eq!(
            label_lines("paper_blockage_return"),
            vec!["paper_", "blockage_return"]
        );
        assert_eq!(
            label_lines("paper_tunnel_6x4 (noise on)"),
            vec!["paper_tunnel_6x4", "(noise on)"]
        );
    }
}
