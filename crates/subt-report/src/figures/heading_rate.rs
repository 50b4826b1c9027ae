//! The heading-rate command over time (the paper's yaw-rate figure), with what it steers by
//! underneath: the free-space direction `psi_k` of each scan and the filtered heading `h`
//! (body frame), and the vehicle's true yaw.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::output::Figure;
use super::style::*;
use crate::run::{finite_span, RunData};

/// The heading-rate figure of one run (`heading_rate.png`, `heading_rate.svg`).
pub struct HeadingRateFigure<'a> {
    run: &'a RunData,
}

impl<'a> HeadingRateFigure<'a> {
    /// The figure for `run`.
    pub fn new(run: &'a RunData) -> Self {
        HeadingRateFigure { run }
    }
}

/// `yaw` with the 2 pi jumps removed; NaN stays NaN and the unwrapping continues across it.
pub fn unwrap_angle(yaw: &[f64]) -> Vec<f64> {
    let tau = std::f64::consts::TAU;
    let mut out = Vec::with_capacity(yaw.len());
    let mut prev: Option<(f64, f64)> = None; // (raw, unwrapped)
    for &y in yaw {
        if !y.is_finite() {
            out.push(f64::NAN);
            continue;
        }
        let u = match prev {
            None => y,
            Some((raw, un)) => un + (y - raw + std::f64::consts::PI).rem_euclid(tau) - std::f64::consts::PI,
        };
        prev = Some((y, u));
        out.push(u);
    }
    out
}

/// A symmetric axis limit around 0 that holds every finite value of `series`.
fn symmetric_limit(series: &[&[f64]], at_least: f64) -> f64 {
    let m = series
        .iter()
        .filter_map(|v| finite_span(v))
        .map(|(lo, hi)| lo.abs().max(hi.abs()))
        .fold(0.0, f64::max);
    nice_ceil((m * 1.1).max(at_least))
}

impl Figure for HeadingRateFigure<'_> {
    fn stem(&self) -> &'static str {
        "heading_rate"
    }

    fn size(&self) -> (u32, u32) {
        (1400, 1050)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let log = &self.run.log;
        let (title, body) = root.split_vertically(TITLE_BAND_PX);
        draw_title(
            &title,
            &format!("Heading-rate command \u{2014} {}", self.run.info.label()),
        )?;
        let h = body.dim_in_pixel().1 as f64;
        let (upper, rest) = body.split_vertically((h * 0.42) as u32);
        let (middle, lower) = rest.split_vertically((h * 0.32) as u32);
        let (t0, t1) = log.time_span_s();
        let phases = log.phase_changes();

        // Yaw-rate command.
        let r = symmetric_limit(&[&log.cmd_yaw_rate_rps], 0.05);
        let mut chart = ChartBuilder::on(&upper)
            .caption("yaw-rate command r_cmd", font(CAPTION_PX))
            .margin_left(16)
            .margin_right(24)
            .margin_top(4)
            .x_label_area_size(30)
            .y_label_area_size(90)
            .build_cartesian_2d(t0..t1, -r..r)?;
        mesh(&mut chart).y_desc("yaw rate [rad/s]").draw()?;
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(t0, 0.0), (t1, 0.0)],
            GUIDE.stroke_width(1),
        )))?;
        for &(t, phase) in &phases {
            chart.draw_series(DashedLineSeries::new(
                [(t, -r), (t, r)],
                4,
                4,
                GUIDE.stroke_width(1),
            ))?;
            chart.draw_series(std::iter::once(Text::new(
                phase.to_string(),
                (t, r),
                font(LABEL_PX).color(&GUIDE).pos(label_anchor(t, t0, t1)),
            )))?;
        }
        chart
            .draw_series(
                finite_runs(&log.t_s, &log.cmd_yaw_rate_rps, MAX_BRIDGED_GAP_S)
                    .into_iter()
                    .map(|run| PathElement::new(run, COMMAND.stroke_width(2))),
            )?
            .label("commanded yaw rate")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], COMMAND.stroke_width(2)));
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight, 0.85)?;

        // Free-space direction and filtered heading.
        let a = symmetric_limit(&[&log.psi_rad, &log.heading_rad], 0.05);
        let mut chart = ChartBuilder::on(&middle)
            .caption(
                "free-space direction \u{3c8}_k and filtered heading h (body frame)",
                font(CAPTION_PX),
            )
            .margin_left(16)
            .margin_right(24)
            .x_label_area_size(30)
            .y_label_area_size(90)
            .build_cartesian_2d(t0..t1, -a..a)?;
        mesh(&mut chart).y_desc("angle [rad]").y_labels(5).draw()?;
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(t0, 0.0), (t1, 0.0)],
            GUIDE.stroke_width(1),
        )))?;
        let psi: Vec<(f64, f64)> = log
            .t_s
            .iter()
            .zip(&log.psi_rad)
            .filter(|(t, p)| t.is_finite() && p.is_finite())
            .map(|(t, p)| (*t, *p))
            .collect();
        chart
            .draw_series(psi.iter().map(|&p| Circle::new(p, 2, TRUTH.filled())))?
            .label("\u{3c8}_k (per scan)")
            .legend(|(x, y)| Circle::new((x + 12, y), 4, TRUTH.filled()));
        chart
            .draw_series(
                finite_runs(&log.t_s, &log.heading_rad, MAX_BRIDGED_GAP_S)
                    .into_iter()
                    .map(|run| PathElement::new(run, MEASURED.stroke_width(2))),
            )?
            .label("h (filtered)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], MEASURED.stroke_width(2)));
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight, 0.85)?;

        // True yaw.
        let yaw = unwrap_angle(&log.yaw_rad);
        let (lo, hi) = finite_span(&yaw).unwrap_or((-1.0, 1.0));
        let (lo, hi) = padded(lo, hi.max(lo + 0.2), 0.1);
        let mut chart = ChartBuilder::on(&lower)
            .caption("true yaw (unwrapped, world frame)", font(CAPTION_PX))
            .margin_left(16)
            .margin_right(24)
            .margin_bottom(8)
            .x_label_area_size(50)
            .y_label_area_size(90)
            .build_cartesian_2d(t0..t1, lo..hi)?;
        mesh(&mut chart)
            .x_desc("time [s]")
            .y_desc("yaw [rad]")
            .y_labels(5)
            .draw()?;
        chart.draw_series(
            finite_runs(&log.t_s, &yaw, MAX_BRIDGED_GAP_S)
                .into_iter()
                .map(|run| PathElement::new(run, WALL.stroke_width(2))),
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unwrap_removes_jumps() {
        let y = [3.0, -3.0, f64::NAN, 1.0];
        let u = unwrap_angle(&y);
        assert!((u[1] - (std::f64::consts::TAU - 3.0)).abs() < 1e-12);
        assert!(u[2].is_nan());
        assert_eq!(u[3], 1.0);
    }
}
