//! Range-spike rejection: a lidar beam (or a range finder's reading) that jumps away from
//! its neighbours and is not confirmed by the previous scan is no reading, never an obstacle
//! and never free space.
//!
//! A driver-side filter in the spirit of ROS `laser_filters`' speckle filter
//! (`LaserScanSpeckleFilter`, its "distance" mode: a reading far from its neighbours is
//! removed) with a temporal check added: a real thin obstacle (a pipe, a cable) is in the
//! next scan too, a spike is drawn anew each scan. With `perception.spike_filter = true`:
//! - scan beam `i` with a return `r` is a **spike** when both neighbours (`i +- 1`, wrapping
//!   round on a full turn; a no-return counts as `range_max`) are usable and both differ
//!   from `r` by more than `spike_min_jump_m` on the same side (much shorter than both, or
//!   much longer than both), and no beam `i-1..=i+1` of the previous scan (same beam count)
//!   read within `spike_confirm_tolerance_m` of `r`. A spike becomes a reading of `-1`
//!   (always invalid: skipped like a dropout, whatever `nan_reading` says);
//! - a range finder's reading (the upward one, the downward one of the estimator) that
//!   differs from the previous reading by more than `spike_min_jump_m` is skipped once: the
//!   next reading that agrees with it (within the tolerance) is taken.
//!
//! The first scan after the filter starts (and the first of a new beam count) has nothing to
//! confirm by: nothing is rejected. A thin obstacle seen first is rejected in its first scan
//! and kept from the second on: one scan period of delay. Buffers are made once
//! ([`MAX_SCAN_BEAMS`]); filtering never allocates.

use super::beam_class::{classify_reading, BeamClass};
use super::laser_scan::{LaserScan, RangeReading};
use super::planes_from_scan::MAX_SCAN_BEAMS;
use super::settings::PerceptionSettings;

/// The reading a rejected spike gets: negative, so always invalid.
pub const SPIKE_READING_M: f64 = -1.0;

/// The scan spike filter's memory of the previous scan, and its count.
#[derive(Debug, Clone)]
pub struct SpikeFilter {
    /// The last scan's raw readings (empty before the first).
    previous: Vec<f64>,
    /// Beams rejected so far.
    rejected: u64,
}

impl Default for SpikeFilter {
    fn default() -> Self {
        Self::new()
    }
}

/// A usable beam's range for the neighbour test (no-return: `range_max`), else `None`.
fn usable_range_m(scan: &LaserScan, j: usize, settings: &PerceptionSettings) -> Option<f64> {
    match classify_reading(scan.ranges[j], scan.range_min_m, scan.range_max_m, settings) {
        BeamClass::Return(r) => Some(r),
        BeamClass::NoReturn => Some(scan.range_max_m),
        BeamClass::Invalid | BeamClass::Dropout => None,
    }
}

impl SpikeFilter {
    /// Room for up to [`MAX_SCAN_BEAMS`] beams (the one allocation).
    pub fn new() -> Self {
        SpikeFilter {
            previous: Vec::with_capacity(MAX_SCAN_BEAMS),
            rejected: 0,
        }
    }

    /// A scan to filter into ([`SpikeFilter::filter`]) with room for [`MAX_SCAN_BEAMS`]
    /// beams, so that filtering never allocates.
    pub fn buffer() -> LaserScan {
        LaserScan {
            ranges: Vec::with_capacity(MAX_SCAN_BEAMS),
            ..LaserScan::default()
        }
    }

    /// Beams rejected as spikes so far.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// Whether beam `i` of `scan` is a spike (see the module doc).
    fn is_spike(&self, scan: &LaserScan, i: usize, settings: &PerceptionSettings) -> bool {
        let n = scan.ranges.len();
        let BeamClass::Return(r) =
            classify_reading(scan.ranges[i], scan.range_min_m, scan.range_max_m, settings)
        else {
            return false;
        };
        let wrap = scan.is_full_turn();
        let (left, right) = match (i, i + 1 == n) {
            _ if n < 3 => return false,
            (0, _) if !wrap => return false,
            (_, true) if !wrap => return false,
            _ => ((i + n - 1) % n, (i + 1) % n),
        };
        let jump = settings.spike_min_jump_m;
        let (Some(a), Some(b)) = (
            usable_range_m(scan, left, settings),
            usable_range_m(scan, right, settings),
        ) else {
            return false;
        };
        let isolated = (r + jump < a && r + jump < b) || (r - jump > a && r - jump > b);
        if !isolated || self.previous.len() != n {
            return false;
        }
        let tol = settings.spike_confirm_tolerance_m;
        let confirmed = [left, i, right]
            .iter()
            .any(|&j| (self.previous[j] - r).abs() <= tol);
        !confirmed
    }

    /// Filters `scan` into `out` (made by [`SpikeFilter::buffer`]) and remembers it for the
    /// next one; returns how many beams it rejected. A scan of more than [`MAX_SCAN_BEAMS`]
    /// beams is copied unfiltered (`out` grows: the one case that allocates).
    pub fn filter(&mut self, scan: &LaserScan, settings: &PerceptionSettings, out: &mut LaserScan) -> usize {
        let n = scan.ranges.len();
        out.angle_min_rad = scan.angle_min_rad;
        out.angle_increment_rad = scan.angle_increment_rad;
        out.range_min_m = scan.range_min_m;
        out.range_max_m = scan.range_max_m;
        out.ranges.clear();
        if n > MAX_SCAN_BEAMS {
            self.previous.clear();
            out.ranges.extend_from_slice(&scan.ranges);
            return 0;
        }
        let mut rejected = 0;
        for i in 0..n {
            if self.is_spike(scan, i, settings) {
                out.ranges.push(SPIKE_READING_M);
                rejected += 1;
            } else {
                out.ranges.push(scan.ranges[i]);
            }
        }
        self.previous.clear();
        self.previous.extend_from_slice(&scan.ranges);
        self.rejected += rejected as u64;
        rejected
    }
}

/// The temporal check of one range finder: a reading that jumps from the last one taken is
/// skipped unless the previous reading confirms it (see the module doc).
#[derive(Debug, Clone, Copy, Default)]
pub struct RangeSpikeGate {
    /// The last reading taken (no-return: `range_max`).
    taken_m: Option<f64>,
    /// The previous raw reading, if usable.
    previous_m: Option<f64>,
    /// Readings rejected so far.
    rejected: u64,
}

impl RangeSpikeGate {
    /// Readings rejected as spikes so far.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// Whether `reading` may be used (`false`: a spike, skip it); remembers it.
    pub fn accept(&mut self, reading: &RangeReading, settings: &PerceptionSettings) -> bool {
        let now_m = match classify_reading(
            reading.range_m,
            reading.range_min_m,
            reading.range_max_m,
            settings,
        ) {
            BeamClass::Return(r) => r,
            BeamClass::NoReturn => reading.range_max_m,
            BeamClass::Invalid | BeamClass::Dropout => return true,
        };
        let near = |m: Option<f64>, tol: f64| m.is_some_and(|m| (now_m - m).abs() <= tol);
        let spike = self.taken_m.is_some()
            && !near(self.taken_m, settings.spike_min_jump_m)
            && !near(self.previous_m, settings.spike_confirm_tolerance_m);
        self.previous_m = Some(now_m);
        if spike {
            self.rejected += 1;
        } else {
            self.taken_m = Some(now_m);
        }
        !spike
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// A full turn of `ranges.len()` beams from -pi.
    fn turn(ranges: Vec<f64>) -> LaserScan {
        LaserScan {
            angle_min_rad: -PI,
            angle_increment_rad: 2.0 * PI / ranges.len() as f64,
            range_min_m: 0.1,
            range_max_m: 15.0,
            ranges,
        }
    }

    fn corridor(n: usize) -> LaserScan {
        turn(vec![2.0; n])
    }

    fn on() -> PerceptionSettings {
        PerceptionSettings {
            spike_filter: true,
            ..PerceptionSettings::default()
        }
    }

    #[test]
    fn a_single_short_spike_is_no_reading_and_a_thin_obstacle_seen_twice_is_kept() {
        let s = on();
        let mut f = SpikeFilter::new();
        let mut out = SpikeFilter::buffer();
        assert_eq!(f.filter(&corridor(360), &s, &mut out), 0);
        let mut spiked = corridor(360);
        spiked.ranges[100] = 0.4;
        assert_eq!(f.filter(&spiked, &s, &mut out), 1);
        assert_eq!(out.ranges[100], SPIKE_READING_M);
        assert_eq!(
            classify_reading(SPIKE_READING_M, 0.1, 15.0, &s),
            BeamClass::Invalid,
            "a rejected spike must be neither an obstacle nor free"
        );
        // the same thin obstacle again (moved by a few cm): confirmed, kept
        let mut again = corridor(360);
        again.ranges[101] = 0.45;
        assert_eq!(f.filter(&again, &s, &mut out), 0);
        assert_eq!(out.ranges[101], 0.45);
        assert_eq!(f.rejected(), 1);
    }

    #[test]
    fn long_spikes_are_rejected_and_edges_are_not() {
        let s = on();
        let mut f = SpikeFilter::new();
        let mut out = SpikeFilter::buffer();
        f.filter(&corridor(360), &s, &mut out);
        let mut scan = corridor(360);
        scan.ranges[10] = 9.0;
        // an edge: a step from 2 m to 5 m is not isolated
        for r in &mut scan.ranges[200..260] {
            *r = 5.0;
        }
        assert_eq!(f.filter(&scan, &s, &mut out), 1);
        assert_eq!(out.ranges[10], SPIKE_READING_M);
        assert_eq!(out.ranges[200], 5.0);
    }

    /// On a full turn the first and last beams are each other's neighbours: spikes there are
    /// rejected; a partial scan's end beams have one neighbour and are never judged.
    #[test]
    fn the_ends_of_a_full_turn_wrap_and_a_partial_scans_ends_are_kept() {
        let s = on();
        let mut f = SpikeFilter::new();
        let mut out = SpikeFilter::buffer();
        f.filter(&corridor(360), &s, &mut out);
        for (beam, r) in [(0, 0.4), (359, 1.2)] {
            let mut scan = corridor(360);
            scan.ranges[beam] = r;
            assert_eq!(f.filter(&scan, &s, &mut out), 1, "beam {beam}");
            assert_eq!(out.ranges[beam], SPIKE_READING_M, "beam {beam}");
        }
        assert_eq!(f.rejected(), 2);
        // 270 deg of a 1 deg scan
        let partial = |ranges: Vec<f64>| LaserScan {
            angle_min_rad: -0.75 * PI,
            angle_increment_rad: PI / 180.0,
            range_min_m: 0.1,
            range_max_m: 15.0,
            ranges,
        };
        // one end at a time (wrapped, the other end would be its neighbour)
        for end in [0, 269] {
            let mut f = SpikeFilter::new();
            f.filter(&partial(vec![2.0; 270]), &s, &mut out);
            let mut ranges = vec![2.0; 270];
            ranges[end] = 0.4;
            ranges[100] = 0.3;
            assert_eq!(f.filter(&partial(ranges), &s, &mut out), 1, "end {end}");
            assert_eq!(
                (out.ranges[end], out.ranges[100]),
                (0.4, SPIKE_READING_M),
                "end {end}"
            );
        }
    }

    /// Fewer than three beams have no pair of neighbours to judge by; three on a full turn do.
    #[test]
    fn scans_of_two_beams_are_not_judged_and_three_are() {
        let s = on();
        let mut out = SpikeFilter::buffer();
        let mut f = SpikeFilter::new();
        f.filter(&turn(vec![2.0, 2.0]), &s, &mut out);
        assert_eq!(f.filter(&turn(vec![2.0, 0.4]), &s, &mut out), 0);
        let mut f = SpikeFilter::new();
        f.filter(&turn(vec![2.0; 3]), &s, &mut out);
        assert_eq!(f.filter(&turn(vec![2.0, 2.0, 0.4]), &s, &mut out), 1);
    }

    /// The module doc's rule, restated: a return `r` between returns `a` and `b` is a spike
    /// when both differ from it by more than the jump on the same side and the previous scan
    /// does not confirm it. Checked on every triple of a grid of ranges (quarter metres, so
    /// that differences of exactly the jump occur and are not spikes), as the middle beam of a
    /// three-beam full turn, after a scan whose middle beam read far from `r`.
    #[test]
    fn the_rule_on_every_triple_of_a_grid() {
        let s = on();
        let (jump, tol) = (s.spike_min_jump_m, s.spike_confirm_tolerance_m);
        let grid: Vec<f64> = (1..=16).map(|k| 0.25 * k as f64).collect();
        let mut out = SpikeFilter::buffer();
        let (mut spikes, mut kept) = (0, 0);
        for &a in &grid {
            for &r in &grid {
                for &b in &grid {
                    let mut f = SpikeFilter::new();
                    f.filter(&turn(vec![a, 12.0, b]), &s, &mut out);
                    f.filter(&turn(vec![a, r, b]), &s, &mut out);
                    let same_side = (a - r > jump && b - r > jump) || (r - a > jump && r - b > jump);
                    let confirmed = [a, 12.0, b].iter().any(|p| (p - r).abs() <= tol);
                    let want = same_side && !confirmed;
                    assert_eq!(out.ranges[1] == SPIKE_READING_M, want, "a {a}, r {r}, b {b}");
                    if want {
                        spikes += 1;
                    } else {
                        kept += 1;
                    }
                }
            }
        }
        assert!(spikes > 300 && kept > 300, "{spikes} spikes, {kept} kept");
    }

    /// A scan of exactly `MAX_SCAN_BEAMS` beams is filtered (one more is copied unfiltered).
    #[test]
    fn the_largest_scan_is_filtered() {
        let s = on();
        for (n, want) in [(MAX_SCAN_BEAMS, 1), (MAX_SCAN_BEAMS + 1, 0)] {
            let mut f = SpikeFilter::new();
            let mut out = SpikeFilter::buffer();
            f.filter(&corridor(n), &s, &mut out);
            let mut scan = corridor(n);
            scan.ranges[n / 2] = 0.4;
            assert_eq!(f.filter(&scan, &s, &mut out), want, "{n} beams");
        }
    }

    /// The buffer holds the largest scan, so that filtering into it never allocates.
    #[test]
    fn the_buffer_has_room_for_the_largest_scan() {
        assert!(SpikeFilter::buffer().ranges.capacity() >= MAX_SCAN_BEAMS);
    }

    #[test]
    fn range_gate_skips_one_jump_and_takes_a_confirmed_step() {
        let s = on();
        let mut g = RangeSpikeGate::default();
        let r = |m| RangeReading {
            range_m: m,
            range_min_m: 0.1,
            range_max_m: 12.0,
        };
        assert!(g.accept(&r(2.0), &s));
        assert!(!g.accept(&r(0.3), &s), "a short spike");
        assert!(g.accept(&r(2.0), &s), "back to the last reading taken");
        assert!(!g.accept(&r(9.0), &s), "a long spike");
        assert!(g.accept(&r(2.02), &s));
        assert!(!g.accept(&r(1.0), &s), "a real step: first reading skipped");
        assert!(g.accept(&r(1.01), &s), "then taken");
        assert!(g.accept(&r(1.0), &s));
        assert_eq!(g.rejected(), 3);
    }
}
