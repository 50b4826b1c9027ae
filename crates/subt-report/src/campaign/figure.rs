//! The campaign figure: per scenario, the distributions of the runs' minimum body clearance
//! and nearest horizontal wall (boxes of the quartiles, whiskers min-max, every run as a dot,
//! failures in red, `d_s` and `d_s - 0.15 m` drawn), and the success rate as bars.

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::merge::CampaignRow;
use super::summary::{quantile, ScenarioSummary, SUCCESS_COVERAGE};
use crate::figures::style::*;
use crate::figures::Figure;

/// Tolerance under `d_s` that the clearance should stay within [m]: the margin that
/// `crates/subt-sim/tests/closed_loop_paper.rs` asserts (`CLEARANCE_MARGIN_M`).
pub const CLEARANCE_TOLERANCE_M: f64 = 0.15;

/// Fill of the nearest-wall boxes: light orange.
const WALL_BOX: RGBColor = RGBColor(245, 200, 150);

/// Box (quartiles, median) and whiskers (min to max) of `values` at `x`, 0.28 wide.
fn draw_box<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    x: f64,
    values: &[(f64, bool)],
    fill: RGBColor,
) -> Drawn<DB> {
    let v: Vec<f64> = values.iter().map(|c| c.0).collect();
    let (q1, q2, q3) = (quantile(&v, 0.25), quantile(&v, 0.5), quantile(&v, 0.75));
    let (vmin, vmax) = (quantile(&v, 0.0), quantile(&v, 1.0));
    let w = 0.14;
    chart.draw_series([
        PathElement::new(vec![(x, vmin), (x, q1)], WALL.stroke_width(1)),
        PathElement::new(vec![(x, q3), (x, vmax)], WALL.stroke_width(1)),
        PathElement::new(
            vec![(x - 0.5 * w, vmin), (x + 0.5 * w, vmin)],
            WALL.stroke_width(1),
        ),
        PathElement::new(
            vec![(x - 0.5 * w, vmax), (x + 0.5 * w, vmax)],
            WALL.stroke_width(1),
        ),
    ])?;
    chart.draw_series(std::iter::once(Rectangle::new(
        [(x - w, q1), (x + w, q3)],
        fill.mix(0.6).filled(),
    )))?;
    chart.draw_series(std::iter::once(Rectangle::new(
        [(x - w, q1), (x + w, q3)],
        WALL.stroke_width(1),
    )))?;
    chart.draw_series(std::iter::once(PathElement::new(
        vec![(x - w, q2), (x + w, q2)],
        WALL.stroke_width(3),
    )))?;
    Ok(())
}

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

/// Wraps a category name into lines of at most `max_chars` (when it can): breaks after an
/// `_` and at spaces; a trailing ` (...)` stays in one piece.
fn label_lines(name: &str, max_chars: usize) -> Vec<String> {
    let (head, suffix) = match name.find(" (") {
        Some(i) => (&name[..i], Some(name[i + 1..].to_string())),
        None => (name, None),
    };
    let mut tokens: Vec<String> = Vec::new();
    let mut token = String::new();
    for c in head.chars() {
        if c == ' ' {
            if !token.is_empty() {
                tokens.push(std::mem::take(&mut token));
            }
            continue;
        }
        token.push(c);
        if c == '_' {
            tokens.push(std::mem::take(&mut token));
        }
    }
    if !token.is_empty() {
        tokens.push(token);
    }
    tokens.extend(suffix);
    let mut lines: Vec<String> = Vec::new();
    for t in tokens {
        match lines.last_mut() {
            Some(line) if line.chars().count() + t.chars().count() < max_chars.max(1) => {
                if !line.ends_with('_') {
                    line.push(' ');
                }
                line.push_str(&t);
            }
            _ => lines.push(t),
        }
    }
    lines
}

impl Figure for CampaignFigure<'_> {
    fn stem(&self) -> &'static str {
        "campaign"
    }

    fn size(&self) -> (u32, u32) {
        let n = self.summaries.len().max(1) as u32;
        ((900 + 150 * n).clamp(1300, 2400), 860)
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
        // Room per category [px], and so characters per line (DejaVu Sans ~0.55 em).
        let spacing = if self.summaries.len() > 1 {
            (to_pixel(1.0).0 - to_pixel(0.0).0).abs()
        } else {
            400
        };
        let max_chars = ((spacing as f64 - 8.0) / (0.56 * LABEL_PX as f64))
            .floor()
            .max(4.0) as usize;
        for (k, g) in self.summaries.iter().enumerate() {
            let (x, y) = to_pixel(k as f64);
            for (line, text) in label_lines(&g.group, max_chars).iter().enumerate() {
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
            .flat_map(|g| g.clearances.iter().chain(&g.walls).map(|c| c.0))
            .collect();
        let d_s = self
            .summaries
            .iter()
            .filter_map(|g| g.safety_distance_m)
            .reduce(f64::min);
        let lo = quantile(&all, 0.0).min(d_s.map_or(f64::INFINITY, |d| d - CLEARANCE_TOLERANCE_M));
        let hi = quantile(&all, 1.0).max(d_s.unwrap_or(0.0));
        let hi = if hi.is_finite() { hi } else { 1.0 };
        // Room at the bottom for the legend.
        // (not below 0 m when every distance is positive).
        let floor = if quantile(&all, 0.0) >= 0.0 {
            0.0
        } else {
            f64::NEG_INFINITY
        };
        let (lo, hi) = padded(lo - 0.45 * (hi - lo), hi, 0.05);
        let lo = lo.max(floor);
        let mut chart = ChartBuilder::on(area)
            .caption("minimum true distance per run", font(CAPTION_PX))
            .margin_left(16)
            .margin_right(20)
            .margin_top(6)
            .x_label_area_size(96)
            .y_label_area_size(80)
            .build_cartesian_2d(-0.5..(n as f64 - 0.5), lo..hi)?;
        mesh(&mut chart)
            .disable_x_mesh()
            .x_labels(0)
            .y_desc("distance [m]")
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
            for (values, offset, fill) in [(&g.clearances, -0.2, TRUTH), (&g.walls, 0.2, WALL_BOX)] {
                if values.is_empty() {
                    continue;
                }
                draw_box(&mut chart, x + offset, values, fill)?;
                for &(c, success) in values.iter() {
                    let color = if success {
                        MEASURED.mix(0.75)
                    } else {
                        LIMIT.mix(0.9)
                    };
                    let p = (x + offset + 0.11 * jitter(dot), c);
                    chart.draw_series(std::iter::once(Circle::new(p, 3, color.filled())))?;
                    dot += 1;
                }
            }
        }
        // Legend entries for the boxes and the dots.
        chart
            .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())?
            .label("body clearance, all directions (left box)")
            .legend(|(x, y)| Rectangle::new([(x + 2, y - 6), (x + 22, y + 6)], TRUTH.filled()));
        chart
            .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())?
            .label("nearest wall, x\u{b1} and y\u{b1} axes (right box)")
            .legend(|(x, y)| Rectangle::new([(x + 2, y - 6), (x + 22, y + 6)], WALL_BOX.filled()));
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label("one run: success / failure")
            .legend(|(x, y)| {
                EmptyElement::at((x, y))
                    + Circle::new((6, 0), 4, MEASURED.filled())
                    + Circle::new((18, 0), 4, LIMIT.filled())
            });
        draw_legend(&mut chart, SeriesLabelPosition::LowerRight, 0.9)?;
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
            .x_label_area_size(96)
            .y_label_area_size(70)
            .build_cartesian_2d(-0.5..(n as f64 - 0.5), 0.0..110.0)?;
        mesh(&mut chart)
            .disable_x_mesh()
            .x_labels(0)
            .y_desc("success [%]")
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
    fn long_labels_wrap_at_underscores_and_spaces() {
        assert_eq!(label_lines("short", 20), vec!["short"]);
        assert_eq!(
            label_lines("paper_blockage_return (noise on)", 16),
            vec!["paper_blockage_", "return", "(noise on)"]
        );
        assert_eq!(
            label_lines("paper_tunnel_6x4 (noise on)", 18),
            vec!["paper_tunnel_6x4", "(noise on)"]
        );
        assert_eq!(
            label_lines("averyveryverylongname", 5),
            vec!["averyveryverylongname"]
        );
    }
}
