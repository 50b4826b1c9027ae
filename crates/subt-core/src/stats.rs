//! The workspace's one quantile rule, for the bench table (`subt bench`), the run metrics
//! (`metrics.json`), the figures and the campaign tables: **nearest rank** (Hyndman and Fan's
//! type 1, the inverse of the empirical distribution function).
//!
//! Of `n` sorted values the `q`-quantile is the `k`-th smallest with `k = ceil(q n)` clamped
//! to `1..=n`: always one of the values (never an interpolation), `q = 0` the minimum,
//! `q = 1` the maximum, and the median of an even count the lower of the two middle values.
//! (`tools/bench_compare.py` interpolates linearly, type 7, in its own table.)

/// The `q`-quantile (nearest rank) of `sorted`, which must be sorted ascending; `None` when
/// it is empty. `q` is clamped to [0, 1].
pub fn quantile_sorted(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let n = sorted.len();
    let rank = ((q.clamp(0.0, 1.0) * n as f64).ceil() as usize).clamp(1, n);
    Some(sorted[rank - 1])
}

/// The values of `values` that are not NaN, sorted ascending (`f64::total_cmp`).
pub fn sorted_without_nan(values: impl IntoIterator<Item = f64>) -> Vec<f64> {
    let mut v: Vec<f64> = values.into_iter().filter(|x| !x.is_nan()).collect();
    v.sort_by(f64::total_cmp);
    v
}

/// The `q`-quantile (nearest rank, see [`quantile_sorted`]) of `values` in any order, NaN
/// entries skipped; NaN when no value is left.
pub fn quantile(values: &[f64], q: f64) -> f64 {
    quantile_sorted(&sorted_without_nan(values.iter().copied()), q).unwrap_or(f64::NAN)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank() {
        let v = [5.0, 1.0, 4.0, 2.0, 3.0];
        assert_eq!(quantile(&v, 0.0), 1.0);
        assert_eq!(quantile(&v, 0.5), 3.0);
        assert_eq!(quantile(&v, 1.0), 5.0);
        assert_eq!(quantile(&v, 0.05), 1.0);
        assert_eq!(quantile(&v, 0.21), 2.0);
        assert!(quantile(&[], 0.5).is_nan());
        assert!(quantile(&[f64::NAN], 0.5).is_nan());
        // even count: the lower middle value; ranks as in the 200-instance bench table
        let s: Vec<f64> = (1..=200).map(f64::from).collect();
        assert_eq!(quantile_sorted(&s, 0.5), Some(100.0));
        assert_eq!(quantile_sorted(&s, 0.9), Some(180.0));
        assert_eq!(quantile_sorted(&s, 0.99), Some(198.0));
        assert_eq!(quantile_sorted(&s, 0.999), Some(200.0));
        assert_eq!(quantile_sorted(&[], 0.5), None);
        assert_eq!(quantile(&[2.0, f64::NAN, 1.0], 1.0), 2.0);
    }
}
