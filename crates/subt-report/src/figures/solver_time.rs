//! The solver time of every control step on a log scale, coloured by the solver's status,
//! with the time budget drawn and the fallback steps marked; the thread CPU time of each step
//! (when logged) as grey crosses underneath, so a wall time far above its CPU time shows the
//! scheduler, not the solver; and (when logged) the solver's iterations per step in a strip
//! below, in the status colours.

use plotters::coord::Shift;
use plotters::prelude::*;
use subt_core::stats::quantile_sorted;

use super::output::Figure;
use super::style::*;
use crate::run::RunData;

/// The solver-time figure of one run (`solver_time.png`, `solver_time.svg`).
pub struct SolverTimeFigure<'a> {
    run: &'a RunData,
}

impl<'a> SolverTimeFigure<'a> {
    /// The figure for `run`.
    pub fn new(run: &'a RunData) -> Self {
        SolverTimeFigure { run }
    }
}

/// Colour of a solver status word.
fn status_color(status: &str) -> RGBColor {
    match status {
        "converged" | "ok" | "solved" => MEASURED,
        "acceptable" => RGBColor(40, 150, 80),
        "not_converged" | "max_iterations" => COMMAND,
        "out_of_time" | "timeout" => LIMIT,
        "infeasible" => RGBColor(130, 60, 170),
        "error" => RGBColor(20, 20, 20),
        _ => GUIDE,
    }
}

impl Figure for SolverTimeFigure<'_> {
    fn stem(&self) -> &'static str {
        "solver_time"
    }

    fn size(&self) -> (u32, u32) {
        (1400, 700)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let log = &self.run.log;
        let info = &self.run.info;
        let budget = info.solve_budget_us;
        let mut times: Vec<f64> = log
            .solve_us
            .iter()
            .copied()
            .filter(|v| v.is_finite() && *v > 0.0)
            .collect();
        times.sort_by(f64::total_cmp);
        let (median, p99, max) = match info.solver_us {
            Some([a, b, c]) => (Some(a), Some(b), Some(c)),
            None => (
                quantile_sorted(&times, 0.5),
                quantile_sorted(&times, 0.99),
                times.last().copied(),
            ),
        };
        let misses = info
            .budget_misses
            .unwrap_or_else(|| times.iter().filter(|&&t| t > budget).count() as u64);
        let fmt = |v: Option<f64>| v.map(|v| format!("{v:.0}")).unwrap_or_else(|| "-".into());
        let (title, body) = root.split_vertically(TITLE_BAND_PX);
        draw_title(&title, &format!("Solver time per step \u{2014} {}", info.label()))?;
        let iterations = log
            .solver_iterations
            .as_ref()
            .filter(|it| it.iter().any(|v| v.is_finite()));
        let (body, strip) = match iterations {
            Some(_) => {
                let h = body.dim_in_pixel().1;
                let (top, bottom) = body.split_vertically(h * 7 / 10);
                (top, Some(bottom))
            }
            None => (body, None),
        };
        let caption = format!(
            "median {} \u{b5}s, p99 {} \u{b5}s, max {} \u{b5}s; {misses} steps over budget",
            fmt(median),
            fmt(p99),
            fmt(max)
        );
        let lo = times.first().copied().unwrap_or(budget / 100.0).min(budget) / 2.0;
        let hi = times.last().copied().unwrap_or(budget).max(budget) * 2.0;
        let (t0, t1) = log.time_span_s();
        let mut chart = ChartBuilder::on(&body)
            .caption(caption, font(CAPTION_PX))
            .margin_left(16)
            .margin_right(24)
            .margin_top(8)
            .margin_bottom(8)
            .x_label_area_size(50)
            .y_label_area_size(100)
            .build_cartesian_2d(t0..t1, (lo..hi).log_scale())?;
        chart
            .configure_mesh()
            .bold_line_style(GRID)
            .light_line_style(GRID_LIGHT)
            .x_desc("time [s]")
            .y_desc("solve time [\u{b5}s] (log scale)")
            .axis_desc_style(font(AXIS_DESC_PX))
            .label_style(font(LABEL_PX))
            .x_label_formatter(&tick)
            .y_label_formatter(&|v| {
                if *v >= 10.0 {
                    format!("{v:.0}")
                } else {
                    format!("{v:.1}")
                }
            })
            .draw()?;

        if let Some(cpu) = &log.solve_cpu_us {
            let points: Vec<(f64, f64)> = log
                .t_s
                .iter()
                .zip(cpu)
                .filter(|(t, v)| t.is_finite() && v.is_finite() && **v > lo)
                .map(|(t, v)| (*t, *v))
                .collect();
            if !points.is_empty() {
                let n = points.len();
                chart
                    .draw_series(
                        points
                            .into_iter()
                            .map(|p| Cross::new(p, 3, GUIDE.stroke_width(1))),
                    )?
                    .label(format!("thread CPU time ({n})"))
                    .legend(|(x, y)| Cross::new((x + 12, y), 4, GUIDE.stroke_width(1)));
            }
        }
        // One series per status, in order of first appearance, so the legend counts them.
        let mut statuses: Vec<&str> = Vec::new();
        for s in &log.solver_status {
            if !statuses.contains(&s.as_str()) {
                statuses.push(s.as_str());
            }
        }
        for status in statuses {
            let points: Vec<(f64, f64)> = (0..log.len())
                .filter(|&k| log.solver_status[k] == status)
                .map(|k| (log.t_s[k], log.solve_us[k]))
                .filter(|(t, v)| t.is_finite() && v.is_finite() && *v > 0.0)
                .collect();
            if points.is_empty() {
                continue;
            }
            let color = status_color(status);
            let name = if status.is_empty() { "(no status)" } else { status };
            chart
                .draw_series(points.iter().map(|&p| Circle::new(p, 2, color.filled())))?
                .label(format!("{name} ({})", points.len()))
                .legend(move |(x, y)| Circle::new((x + 12, y), 4, color.filled()));
        }
        chart
            .draw_series(DashedLineSeries::new(
                [(t0, budget), (t1, budget)],
                10,
                6,
                LIMIT.stroke_width(2),
            ))?
            .label(format!("budget {:.0} \u{b5}s ({})", budget, info.budget_source))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], LIMIT.stroke_width(2)));
        let fallback: Vec<f64> = (0..log.len())
            .filter(|&k| log.fallback[k])
            .map(|k| log.t_s[k])
            .collect();
        if !fallback.is_empty() {
            let y = lo * 1.15;
            let color = RGBColor(120, 40, 140);
            chart
                .draw_series(
                    fallback
                        .iter()
                        .map(|&t| TriangleMarker::new((t, y), 5, color.filled())),
                )?
                .label(format!("fallback command ({} steps)", fallback.len()))
                .legend(move |(x, y)| TriangleMarker::new((x + 12, y), 5, color.filled()));
        }
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight, 0.85)?;
        if let (Some(strip), Some(iterations)) = (strip, iterations) {
            draw_iterations(&strip, self.run, iterations)?;
        }
        Ok(())
    }
}

/// The strip of solver iterations per step (linear axis), one colour per status.
fn draw_iterations<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    run: &RunData,
    iterations: &[f64],
) -> Drawn<DB> {
    let log = &run.log;
    let top = iterations
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold(1.0, f64::max);
    let (t0, t1) = log.time_span_s();
    let mut chart = ChartBuilder::on(area)
        .margin_left(16)
        .margin_right(24)
        .margin_top(4)
        .margin_bottom(12)
        .x_label_area_size(46)
        .y_label_area_size(100)
        .build_cartesian_2d(t0..t1, 0.0..top * 1.1)?;
    mesh(&mut chart)
        .x_desc("time [s]")
        .y_desc("iterations")
        .y_label_formatter(&|v| format!("{v:.0}"))
        .draw()?;
    chart.draw_series((0..log.len().min(iterations.len())).filter_map(|k| {
        let (t, v) = (log.t_s[k], iterations[k]);
        (t.is_finite() && v.is_finite())
            .then(|| Circle::new((t, v), 2, status_color(&log.solver_status[k]).filled()))
    }))?;
    Ok(())
}
