//! `campaign_clearance.png`/`.svg`: the histogram of the runs' smallest wall clearance
//! (`min_wall_clearance_m`) in passable worlds, clean runs and failures stacked, with `d_s`
//! and `d_s - 0.1 m` drawn (the fault campaign, `faults.rs`).

use plotters::coord::Shift;
use plotters::prelude::*;

use super::faults::WALL_TOLERANCE_M;
use super::merge::CampaignRow;
use crate::figures::style::*;
use crate::figures::Figure;

/// Bin width of the histogram, m.
const BIN_M: f64 = 0.05;

/// The clearance histogram of a fault campaign.
pub struct ClearanceHistogram {
    /// `(wall clearance, clean)` of every passable run that has one.
    values: Vec<(f64, bool)>,
    d_s: Option<f64>,
}

impl ClearanceHistogram {
    /// The histogram of `rows` (passable worlds only).
    pub fn new(rows: &[CampaignRow]) -> Self {
        ClearanceHistogram {
            values: rows
                .iter()
                .filter(|r| r.passable())
                .filter_map(|r| {
                    r.fault
                        .min_wall_clearance_m
                        .map(|w| (w, r.fault_failures().is_empty()))
                })
                .collect(),
            d_s: rows.iter().filter_map(|r| r.safety_distance_m).reduce(f64::min),
        }
    }

    /// Counts per bin from `lo`: `(clean, failed)`.
    fn bins(&self, lo: f64, n: usize) -> Vec<(u32, u32)> {
        let mut bins = vec![(0, 0); n];
        for &(v, clean) in &self.values {
            let k = (((v - lo) / BIN_M).floor().max(0.0) as usize).min(n - 1);
            if clean {
                bins[k].0 += 1;
            } else {
                bins[k].1 += 1;
            }
        }
        bins
    }
}

impl Figure for ClearanceHistogram {
    fn stem(&self) -> &'static str {
        "campaign_clearance"
    }

    fn size(&self) -> (u32, u32) {
        (1200, 700)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let (title, body) = root.split_vertically(TITLE_BAND_PX);
        let failed = self.values.iter().filter(|v| !v.1).count();
        draw_title(
            &title,
            &format!(
                "Smallest wall clearance per run: {} runs in passable worlds, {failed} not clean",
                self.values.len()
            ),
        )?;
        let finite: Vec<f64> = self
            .values
            .iter()
            .map(|v| v.0)
            .filter(|v| v.is_finite())
            .collect();
        let d = self.d_s.unwrap_or(1.0);
        let vmin = finite.iter().copied().fold(d - 2.0 * WALL_TOLERANCE_M, f64::min);
        let vmax = finite.iter().copied().fold(d + 0.5, f64::max);
        let lo = (vmin / BIN_M).floor() * BIN_M;
        let n = (((vmax - lo) / BIN_M).ceil() as usize).clamp(1, 400);
        let hi = lo + n as f64 * BIN_M;
        let bins = self.bins(lo, n);
        let top = bins.iter().map(|b| b.0 + b.1).max().unwrap_or(1).max(1) as f64;
        let mut chart = ChartBuilder::on(&body)
            .margin(20)
            .x_label_area_size(60)
            .y_label_area_size(70)
            .build_cartesian_2d(lo..hi, 0.0..top * 1.1)?;
        mesh(&mut chart)
            .x_desc("smallest wall clearance in flight (walls and roof) [m]")
            .y_desc("runs")
            .draw()?;
        for (k, &(clean, bad)) in bins.iter().enumerate() {
            let x0 = lo + k as f64 * BIN_M;
            let x1 = x0 + BIN_M * 0.95;
            let (c, b) = (f64::from(clean), f64::from(bad));
            if clean > 0 {
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(x0, 0.0), (x1, c)],
                    MEASURED.mix(0.8).filled(),
                )))?;
            }
            if bad > 0 {
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(x0, c), (x1, c + b)],
                    LIMIT.mix(0.9).filled(),
                )))?;
            }
        }
        if let Some(d) = self.d_s {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(d, 0.0), (d, top * 1.1)],
                    LIMIT.stroke_width(2),
                )))?
                .label(format!("d_s = {d:.2} m"))
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], LIMIT.stroke_width(2)));
            let t = d - WALL_TOLERANCE_M;
            chart
                .draw_series(DashedLineSeries::new(
                    [(t, 0.0), (t, top * 1.1)],
                    6,
                    4,
                    LIMIT.stroke_width(1),
                ))?
                .label(format!("d_s \u{2212} {WALL_TOLERANCE_M} m"))
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], LIMIT.stroke_width(1)));
        }
        chart
            .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())?
            .label("clean runs")
            .legend(|(x, y)| Rectangle::new([(x + 2, y - 6), (x + 22, y + 6)], MEASURED.filled()));
        chart
            .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())?
            .label("failures (collision, clearance, mission)")
            .legend(|(x, y)| Rectangle::new([(x + 2, y - 6), (x + 22, y + 6)], LIMIT.filled()));
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight, 0.9)?;
        Ok(())
    }
}
