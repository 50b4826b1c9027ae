//! The five measured obstacle distances over time, one panel per axis, with the safety
//! distance `d_s` dashed and the true distances lighter underneath (the paper's Fig. 5/7/9).

use plotters::coord::Shift;
use plotters::prelude::*;

use super::output::Figure;
use super::style::*;
use crate::run::{finite_span, RunData, AXES};

/// Largest distance drawn [m] (the lidar's range); farther values are clipped to it.
const MAX_DRAWN_M: f64 = 15.0;

/// The distance figure of one run (`distances.png`, `distances.svg`).
pub struct DistancesFigure<'a> {
    run: &'a RunData,
}

impl<'a> DistancesFigure<'a> {
    /// The figure for `run`.
    pub fn new(run: &'a RunData) -> Self {
        DistancesFigure { run }
    }
}

/// Minimum of the finite values and the time [s] spent below `limit` (steps times the median
/// step), for the panel captions.
fn below_stats(t: &[f64], v: &[f64], limit: f64) -> (Option<f64>, f64) {
    let min = v
        .iter()
        .copied()
        .filter(|x| x.is_finite())
        .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.min(x))));
    let mut dts: Vec<f64> = t
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| d.is_finite() && *d > 0.0)
        .collect();
    dts.sort_by(f64::total_cmp);
    let dt = dts.get(dts.len() / 2).copied().unwrap_or(0.0);
    let below = v.iter().filter(|x| x.is_finite() && **x < limit).count() as f64 * dt;
    (min, below)
}

impl Figure for DistancesFigure<'_> {
    fn stem(&self) -> &'static str {
        "distances"
    }

    fn size(&self) -> (u32, u32) {
        (1400, 1500)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let log = &self.run.log;
        let info = &self.run.info;
        let d_s = info.safety_distance_m;
        let (title, body) = root.split_vertically(TITLE_BAND_PX);
        draw_title(
            &title,
            &format!(
                "Obstacle distances per axis \u{2014} {} (d_s = {d_s:.2} m)",
                info.label()
            ),
        )?;
        let (t0, t1) = log.time_span_s();
        let phases = log.phase_changes();
        let panels = body.split_evenly((AXES.len(), 1));
        for (k, (panel, (_, name))) in panels.iter().zip(AXES).enumerate() {
            let measured = &log.measured_m[k];
            let truth = &log.true_m[k];
            // Nothing in range (inf) and beyond the drawn range are drawn at its top.
            let clip = |v: &[f64]| -> Vec<f64> {
                v.iter()
                    .map(|x| if x.is_nan() { f64::NAN } else { x.min(MAX_DRAWN_M) })
                    .collect()
            };
            let (measured, truth) = (clip(measured), clip(truth));
            let top = finite_span(&measured)
                .into_iter()
                .chain(finite_span(&truth))
                .map(|(_, hi)| hi)
                .fold(2.0 * d_s, f64::max);
            let y_max = nice_ceil(top * 1.08).min(MAX_DRAWN_M * 1.05);
            let (min, below_s) = below_stats(&log.t_s, &measured, d_s);
            let mut caption = match min {
                Some(m) => format!("{name}: min measured {m:.2} m, {below_s:.1} s below d_s"),
                None => format!("{name}: no measurement"),
            };
            if k == 0 {
                caption.push_str(&format!(
                    " (no return or beyond {MAX_DRAWN_M:.0} m: drawn at {MAX_DRAWN_M:.0} m)"
                ));
            }
            let last = k + 1 == AXES.len();
            let mut chart = ChartBuilder::on(panel)
                .caption(caption, font(CAPTION_PX))
                .margin_left(16)
                .margin_right(24)
                .margin_top(4)
                .margin_bottom(6)
                .x_label_area_size(if last { 50 } else { 28 })
                .y_label_area_size(80)
                .build_cartesian_2d(t0..t1, 0.0..y_max)?;
            mesh(&mut chart)
                .x_desc(if last { "time [s]" } else { "" })
                .y_desc("distance [m]")
                .y_labels(5)
                .draw()?;
            for &(t, phase) in &phases {
                chart.draw_series(DashedLineSeries::new(
                    [(t, 0.0), (t, y_max)],
                    4,
                    4,
                    GUIDE.stroke_width(1),
                ))?;
                chart.draw_series(std::iter::once(Text::new(
                    phase.to_string(),
                    (t, y_max),
                    font(LABEL_PX).color(&GUIDE).pos(label_anchor(t, t0, t1)),
                )))?;
            }
            chart
                .draw_series(
                    finite_runs(&log.t_s, &truth, MAX_BRIDGED_GAP_S)
                        .into_iter()
                        .map(|r| PathElement::new(r, TRUTH.stroke_width(3))),
                )?
                .label("true distance")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], TRUTH.stroke_width(3)));
            chart
                .draw_series(
                    finite_runs(&log.t_s, &measured, MAX_BRIDGED_GAP_S)
                        .into_iter()
                        .map(|r| PathElement::new(r, MEASURED.stroke_width(2))),
                )?
                .label("measured (lidar)")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], MEASURED.stroke_width(2)));
            chart
                .draw_series(DashedLineSeries::new(
                    [(t0, d_s), (t1, d_s)],
                    10,
                    6,
                    LIMIT.stroke_width(2),
                ))?
                .label("safety distance d_s")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], LIMIT.stroke_width(2)));
            if k == 0 {
                draw_legend(&mut chart, SeriesLabelPosition::UpperRight, 0.85)?;
            }
        }
        Ok(())
    }
}
