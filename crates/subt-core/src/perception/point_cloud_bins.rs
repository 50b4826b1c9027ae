//! The azimuth bins of `cloud_to_scan` without an `atan2` per point, and exactly the bins
//! of the exact one: a point is tested against a guessed bin by two cross products with the
//! bins' edges ([`BinEdges`]), else binned by a polynomial `atan2` ([`azimuth_bin`]), and only
//! near an edge by the exact `atan2`.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// The edges of the azimuth bins as unit vectors: whether a point lies well inside a given
/// bin is two cross products, no `atan2` (see `cloud_to_scan`).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct BinEdges(pub(super) Vec<[f64; 2]>);

impl BinEdges {
    /// Relative distance (as `sin` of the angle) from an edge inside which
    /// [`BinEdges::contains`] says no: the edges' own rounding and that of the exact
    /// `atan2` bin are below 1e-15 rad.
    const TOLERANCE: f64 = 1e-9;

    pub(super) fn new(bins: usize) -> Self {
        let inc = TAU / bins as f64;
        BinEdges(
            (0..=bins)
                .map(|k| {
                    let a = -PI + k as f64 * inc;
                    [a.cos(), a.sin()]
                })
                .collect(),
        )
    }

    /// Whether `(x, y)` is in bin `k` by more than [`BinEdges::TOLERANCE`] from both its
    /// edges (then it is the bin of the exact `atan2`); `false` also when unsure. A bin is
    /// at most `pi / 4` wide (`cloud_bins >= 8`), so the two signs decide.
    #[inline]
    pub(super) fn contains(&self, k: usize, x: f64, y: f64) -> bool {
        let (Some(lo), Some(hi)) = (self.0.get(k), self.0.get(k + 1)) else {
            return false;
        };
        let tol = Self::TOLERANCE * (x.abs() + y.abs());
        lo[0] * y - lo[1] * x > tol && hi[0] * y - hi[1] * x < -tol
    }
}

/// The largest error of [`atan2_fast`] allowed for \[rad\]: 6 times the polynomial's
/// (1.67e-6 rad, measured on a dense grid by the tests), far below half a bin (8.7e-3 rad at
/// 360 bins, 7.7e-4 rad at the most, 4096).
const ATAN2_FAST_ERR_RAD: f64 = 1e-5;

/// `atan2(y, x)` within [`ATAN2_FAST_ERR_RAD`], without a libm call: the octant's ratio
/// `t = min / max` in `[0, 1]`, `atan(t)` by an odd polynomial of degree 11 (a minimax fit,
/// max error 1.67e-6 rad), then the octant's symmetries. `(0, 0)` gives 0 (as `atan2`), NaN
/// gives NaN.
#[inline]
fn atan2_fast(y: f64, x: f64) -> f64 {
    const C: [f64; 6] = [
        0.999_977_222_068_875_2,
        -0.332_622_900_428_212_63,
        0.193_540_852_895_062_65,
        -0.116_427_731_089_465_36,
        0.052_648_758_071_853_93,
        -0.011_719_703_939_281_82,
    ];
    let (ax, ay) = (x.abs(), y.abs());
    let (lo, hi) = if ay <= ax { (ay, ax) } else { (ax, ay) };
    let t = if hi == 0.0 { 0.0 } else { lo / hi };
    let t2 = t * t;
    let mut a = t * (C[0] + t2 * (C[1] + t2 * (C[2] + t2 * (C[3] + t2 * (C[4] + t2 * C[5])))));
    if ay > ax {
        a = FRAC_PI_2 - a;
    }
    if x < 0.0 {
        a = PI - a;
    }
    a.copysign(y)
}

/// How near a bin's edge (in bins) the fast azimuth must be for [`azimuth_bin`] to take the
/// exact `atan2`: the fast angle's error in bins, plus rounding.
pub(super) fn bin_margin(per_rad: f64) -> f64 {
    ATAN2_FAST_ERR_RAD * per_rad + 1e-9
}

/// The azimuth bin of `(x, y)` among `bins` (`per_rad` of them per radian), bin `k` being
/// `[-pi + k / per_rad, -pi + (k + 1) / per_rad)`, `pi` itself in the last: **the same bin
/// as `floor((atan2(y, x) + pi) per_rad)`** for every point. The bin comes from
/// [`atan2_fast`]; only where that angle is within `margin_bins` (see [`bin_margin`]) of an
/// edge, where its error could cross the edge (about 0.1 % of the points at 360 bins), is
/// the exact `atan2` taken.
///
/// Cold and out of line (most points of a ring fall in the bin of the point before or the
/// next, so the reduction's loop rarely comes here), so that the loop keeps its values in
/// registers instead of saving them around a call on every point's path.
#[cold]
#[inline(never)]
pub(super) fn azimuth_bin(y: f64, x: f64, per_rad: f64, margin_bins: f64, bins: usize) -> usize {
    let u = (atan2_fast(y, x) + PI) * per_rad;
    let k = u as usize; // saturating: a negative u is 0 and falls back below
    let f = u - k as f64;
    let k = if f > margin_bins && f < 1.0 - margin_bins {
        k
    } else {
        azimuth_bin_exact(y, x, per_rad)
    };
    k.min(bins - 1)
}

/// The bin from the exact `atan2` (the reference of [`azimuth_bin`], before the clamp).
pub(super) fn azimuth_bin_exact(y: f64, x: f64, per_rad: f64) -> usize {
    ((y.atan2(x) + PI) * per_rad) as usize
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SimRng;

    /// The fast path's guess: a point well inside bin `k` is in it (at any distance) and in
    /// neither neighbour; a point on an edge is in no bin (the exact `atan2` decides).
    #[test]
    fn a_point_inside_a_bin_is_contained_and_one_on_its_edge_is_not() {
        let bins = 360;
        let edges = BinEdges::new(bins);
        let inc = TAU / bins as f64;
        for k in [0, 1, 90, 179, 180, 359] {
            for r in [0.3, 1.0, 30.0] {
                let a = -PI + (k as f64 + 0.5) * inc;
                let (x, y) = (r * a.cos(), r * a.sin());
                assert!(edges.contains(k, x, y), "bin {k}, r {r}");
                assert!(k == 0 || !edges.contains(k - 1, x, y), "bin {k} in {}", k - 1);
                assert!(!edges.contains(k + 1, x, y), "bin {k} in {}", k + 1);
                let e = -PI + k as f64 * inc; // the bin's lower edge
                let (ex, ey) = (r * e.cos(), r * e.sin());
                assert!(!edges.contains(k, ex, ey) && (k == 0 || !edges.contains(k - 1, ex, ey)));
            }
        }
        assert!(!edges.contains(bins, 1.0, 0.0), "no bin past the last");
    }

    /// The polynomial's error, on a dense grid of the octant and on random points of every
    /// quadrant, is within a sixth of the bound the binning relies on.
    #[test]
    fn atan2_fast_error_is_bounded() {
        let mut worst: f64 = 0.0;
        for i in 0..=1_000_000 {
            let t = i as f64 / 1e6;
            worst = worst.max((atan2_fast(t, 1.0) - t.atan2(1.0)).abs());
        }
        let mut rng = SimRng::new(9, 1);
        for _ in 0..200_000 {
            let (x, y) = (rng.normal(10.0), rng.normal(10.0));
            worst = worst.max((atan2_fast(y, x) - y.atan2(x)).abs());
        }
        assert!(worst <= ATAN2_FAST_ERR_RAD / 6.0, "worst error {worst} rad");
        assert_eq!(atan2_fast(0.0, 0.0), 0.0);
        assert!(atan2_fast(f64::NAN, 1.0).is_nan());
    }

    /// The fast bin equals the exact one for random points, for points on and next to every
    /// bin edge (the worst case), on the axes and at signed zeros, for several bin counts.
    #[test]
    fn fast_bins_equal_exact_bins() {
        let mut rng = SimRng::new(10, 2);
        for bins in [8, 360, 1000, 4096] {
            let per_rad = bins as f64 / TAU;
            let margin = bin_margin(per_rad);
            let exact = |y: f64, x: f64| azimuth_bin_exact(y, x, per_rad).min(bins - 1);
            let check = |y: f64, x: f64| {
                assert_eq!(
                    azimuth_bin(y, x, per_rad, margin, bins),
                    exact(y, x),
                    "bins {bins} at ({x}, {y})"
                );
            };
            for _ in 0..100_000 {
                let r = 0.2 + 30.0 * rng.uniform();
                let a = -PI + TAU * rng.uniform();
                check(r * a.sin(), r * a.cos());
                check(rng.normal(1.0), rng.normal(1.0));
            }
            for k in 0..=bins {
                let edge = -PI + k as f64 / per_rad;
                for d in [-1e-5, -1e-9, -1e-12, 0.0, 1e-12, 1e-9, 1e-5] {
                    let a = edge + d;
                    check(a.sin(), a.cos());
                    check(7.0 * a.sin(), 7.0 * a.cos());
                }
            }
            for (y, x) in [
                (0.0, 1.0),
                (0.0, -1.0),
                (-0.0, -1.0),
                (1.0, 0.0),
                (-1.0, 0.0),
                (0.0, 0.0),
                (-0.0, 0.0),
            ] {
                check(y, x);
            }
        }
    }
}
