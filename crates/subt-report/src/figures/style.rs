//! Shared look of the figures: fonts, colours, sizes, and small data helpers.

use plotters::chart::{ChartContext, MeshStyle};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::CoordTranslate;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::font::FONT_FAMILY;

/// What the drawing functions return: plotters' error for the backend in use.
pub type Drawn<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// Figure title size [px].
pub const TITLE_PX: u32 = 30;
/// Panel caption size [px].
pub const CAPTION_PX: u32 = 22;
/// Axis description size [px].
pub const AXIS_DESC_PX: u32 = 20;
/// Tick label size [px].
pub const LABEL_PX: u32 = 17;
/// Legend text size [px].
pub const LEGEND_PX: u32 = 17;
/// Height of the band that holds the figure title [px].
pub const TITLE_BAND_PX: u32 = 56;

/// The font at `px` pixels.
pub fn font(px: u32) -> TextStyle<'static> {
    (FONT_FAMILY, px).into_font().into()
}

/// Measured quantities: a strong blue.
pub const MEASURED: RGBColor = RGBColor(31, 90, 180);
/// True quantities: a light blue, drawn under the measured ones.
pub const TRUTH: RGBColor = RGBColor(150, 190, 235);
/// Limits (`d_s`, budget): red.
pub const LIMIT: RGBColor = RGBColor(205, 40, 40);
/// Commands: dark orange.
pub const COMMAND: RGBColor = RGBColor(210, 110, 20);
/// Walls in the top view: dark grey.
pub const WALL: RGBColor = RGBColor(70, 70, 70);
/// Guides (centreline, phase marks): mid grey.
pub const GUIDE: RGBColor = RGBColor(150, 150, 150);
/// Start marker: green.
pub const START: RGBColor = RGBColor(20, 150, 60);
/// Grid lines: very light grey.
pub const GRID: RGBColor = RGBColor(232, 232, 232);
/// Lighter grid lines.
pub const GRID_LIGHT: RGBColor = RGBColor(245, 245, 245);

/// Draws `text` centred in the band `area` (the figure title).
pub fn draw_title<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    text: &str,
) -> Drawn<DB> {
    let (w, h) = area.dim_in_pixel();
    let style = font(TITLE_PX).pos(Pos::new(HPos::Center, VPos::Center));
    area.draw_text(text, &style, ((w / 2) as i32, (h / 2) as i32))
}

/// A chart on linear axes in metres, seconds, radians, ...
pub type LinearChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The mesh of the figures' linear charts: light grid, axis descriptions and tick labels in
/// the figures' fonts, [`tick`] labels; the caller adds descriptions and label counts.
pub fn mesh<'a, 'b, DB: DrawingBackend>(
    chart: &'b mut LinearChart<'a, DB>,
) -> MeshStyle<'a, 'b, RangedCoordf64, RangedCoordf64, DB> {
    let mut style = chart.configure_mesh();
    style
        .bold_line_style(GRID)
        .light_line_style(GRID_LIGHT)
        .axis_desc_style(font(AXIS_DESC_PX))
        .label_style(font(LABEL_PX))
        .x_label_formatter(&tick)
        .y_label_formatter(&tick);
    style
}

/// Draws the legend of `chart`: the figures' legend font on white of `opacity`, framed in
/// [`GUIDE`], at `position`.
pub fn draw_legend<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
    opacity: f64,
) -> Drawn<DB>
where
    DB: DrawingBackend + 'a,
    CT: CoordTranslate,
{
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(opacity))
        .border_style(GUIDE)
        .label_font(font(LEGEND_PX))
        .draw()
}

/// Largest time gap [s] a line bridges: sensors slower than the control loop leave unknown
/// cells between their samples, which are joined; longer gaps (dropouts) stay gaps.
pub const MAX_BRIDGED_GAP_S: f64 = 0.5;

/// Splits `(t, v)` into lines through the finite points; a line breaks where consecutive
/// finite points are more than `max_gap_s` apart.
pub fn finite_runs(t: &[f64], v: &[f64], max_gap_s: f64) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut run: Vec<(f64, f64)> = Vec::new();
    for (&a, &b) in t.iter().zip(v) {
        if !(a.is_finite() && b.is_finite()) {
            continue;
        }
        if run.last().is_some_and(|&(last, _)| a - last > max_gap_s) {
            runs.push(std::mem::take(&mut run));
        }
        run.push((a, b));
    }
    if !run.is_empty() {
        runs.push(run);
    }
    runs.into_iter().map(|r| decimate(r, MAX_LINE_POINTS)).collect()
}

/// Most points a drawn line keeps; longer lines are thinned, keeping each bucket's minimum
/// and maximum (the envelope a pixel column would show), so long runs stay light in SVG.
pub const MAX_LINE_POINTS: usize = 4000;

/// `line` thinned to at most about `max_points`: per bucket of consecutive points, the first,
/// the lowest and the highest (in their order), and always the last point.
pub fn decimate(line: Vec<(f64, f64)>, max_points: usize) -> Vec<(f64, f64)> {
    if line.len() <= max_points.max(4) {
        return line;
    }
    let bucket = line.len().div_ceil(max_points.max(4) / 3);
    let mut out = Vec::with_capacity(max_points + 1);
    for chunk in line.chunks(bucket) {
        let lo = chunk
            .iter()
            .enumerate()
            .min_by(|a, b| a.1 .1.total_cmp(&b.1 .1))
            .map(|(i, _)| i)
            .unwrap_or(0);
        let hi = chunk
            .iter()
            .enumerate()
            .max_by(|a, b| a.1 .1.total_cmp(&b.1 .1))
            .map(|(i, _)| i)
            .unwrap_or(0);
        let mut keep = [0, lo.min(hi), lo.max(hi)];
        keep.sort_unstable();
        let mut last = usize::MAX;
        for i in keep {
            if i != last {
                out.push(chunk[i]);
                last = i;
            }
        }
    }
    if out.last() != line.last() {
        out.push(line[line.len() - 1]);
    }
    out
}

/// The anchor of a label at time `t` on an axis `t0..t1`: left of the label at the mark,
/// except near the right edge, where the label ends at the mark.
pub fn label_anchor(t: f64, t0: f64, t1: f64) -> plotters::style::text_anchor::Pos {
    let h = if t > t0 + 0.85 * (t1 - t0) {
        HPos::Right
    } else {
        HPos::Left
    };
    Pos::new(h, VPos::Top)
}

/// Viridis-like colour map, `u` in [0, 1] (clamped; NaN is grey).
pub fn colormap(u: f64) -> RGBColor {
    const STOPS: [(f64, [f64; 3]); 6] = [
        (0.0, [68.0, 1.0, 84.0]),
        (0.2, [65.0, 68.0, 135.0]),
        (0.4, [42.0, 120.0, 142.0]),
        (0.6, [34.0, 168.0, 132.0]),
        (0.8, [122.0, 209.0, 81.0]),
        (1.0, [253.0, 231.0, 37.0]),
    ];
    if !u.is_finite() {
        return GUIDE;
    }
    let u = u.clamp(0.0, 1.0);
    for w in STOPS.windows(2) {
        let ((u0, c0), (u1, c1)) = (w[0], w[1]);
        if u <= u1 {
            let s = (u - u0) / (u1 - u0);
            let mix = |k: usize| (c0[k] + s * (c1[k] - c0[k])).round() as u8;
            return RGBColor(mix(0), mix(1), mix(2));
        }
    }
    RGBColor(253, 231, 37)
}

/// A "nice" upper axis limit at or above `v` (1, 2, 2.5, 5 times a power of ten).
pub fn nice_ceil(v: f64) -> f64 {
    if !(v.is_finite() && v > 0.0) {
        return 1.0;
    }
    let p = 10f64.powf(v.log10().floor());
    for m in [1.0, 2.0, 2.5, 5.0, 10.0] {
        if m * p >= v * (1.0 - 1e-12) {
            return m * p;
        }
    }
    10.0 * p
}

/// `[lo, hi]` widened by `frac` of its width on each side (and to width 1 if degenerate).
pub fn padded(lo: f64, hi: f64, frac: f64) -> (f64, f64) {
    let w = hi - lo;
    if w.is_finite() && w > 1e-9 {
        (lo - frac * w, hi + frac * w)
    } else {
        (lo - 0.5, hi + 0.5)
    }
}

/// Tick label: at most two decimals, trailing zeros dropped (`10`, `2.5`, `-0.25`).
pub fn tick(v: &f64) -> String {
    let s = format!("{v:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_string()
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_bridge_short_gaps_only() {
        let t = [0.0, 0.1, 0.2, 0.3, 1.5, 1.6];
        let v = [1.0, f64::NAN, 2.0, 3.0, 4.0, f64::INFINITY];
        let runs = finite_runs(&t, &v, 0.5);
        assert_eq!(
            runs,
            vec![vec![(0.0, 1.0), (0.2, 2.0), (0.3, 3.0)], vec![(1.5, 4.0)]]
        );
    }

    #[test]
    fn decimation_keeps_the_envelope_and_the_ends() {
        let line: Vec<(f64, f64)> = (0..10_000)
            .map(|i| (i as f64, ((i * 7919) % 1000) as f64))
            .collect();
        let thin = decimate(line.clone(), 300);
        assert!(thin.len() <= 301, "{}", thin.len());
        assert_eq!(thin.first(), line.first());
        assert_eq!(thin.last(), line.last());
        assert!(thin.windows(2).all(|w| w[0].0 < w[1].0));
        let max = thin.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        let min = thin.iter().map(|p| p.1).fold(f64::MAX, f64::min);
        assert_eq!((min, max), (0.0, 999.0));
        let short: Vec<(f64, f64)> = (0..10).map(|i| (i as f64, 1.0)).collect();
        assert_eq!(decimate(short.clone(), 300), short);
    }

    #[test]
    fn nice_limits() {
        assert_eq!(nice_ceil(3.2), 5.0);
        assert_eq!(nice_ceil(1.0), 1.0);
        assert_eq!(nice_ceil(0.013), 0.02);
        assert_eq!(nice_ceil(f64::NAN), 1.0);
    }

    #[test]
    fn colormap_ends() {
        assert_eq!(colormap(0.0), RGBColor(68, 1, 84));
        assert_eq!(colormap(2.0), RGBColor(253, 231, 37));
        assert_eq!(colormap(f64::NAN), GUIDE);
    }
}
