//! The scan as PX4 sees it: MAVLink `OBSTACLE_DISTANCE`, 72 bins of 5 deg around the body,
//! each the **minimum** range of the beams that fall in it (how the lidar drivers that feed
//! PX4 fill the message; PX4 then copies one message bin per internal bin,
//! `CollisionPrevention::_addObstacleSensorData`). Bin `i` points at `i * 5 deg`
//! counter-clockwise from body x (PX4 counts clockwise in FRD; the same directions, mirrored
//! indices) and collects the beams within +-2.5 deg of it.
//!
//! A return enters with its range, a no-return with the sensor's `range_max_m` (PX4's "no
//! obstacle within max range", still data); invalid beams and dropouts leave the bin empty
//! (PX4's `UINT16_MAX`, "no data"), by the perception rules of subt-core (`beam_classes`).

use std::f64::consts::TAU;

use subt_core::perception::{beam_classes, wrap_angle_rad, BeamClass, LaserScan, PerceptionSettings};

/// Number of bins (PX4 `BIN_COUNT`).
pub const BIN_COUNT: usize = 72;
/// Width of a bin [deg] (PX4 `BIN_SIZE`).
pub const BIN_SIZE_DEG: f64 = 5.0;

/// One scan in 72 bins.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObstacleBins {
    /// Distance per bin [m]; `None` = no data.
    pub distances_m: [Option<f64>; BIN_COUNT],
    /// The sensor's shortest range [m] (`OBSTACLE_DISTANCE.min_distance`).
    pub min_distance_m: f64,
    /// The sensor's longest range [m] (`OBSTACLE_DISTANCE.max_distance`).
    pub max_distance_m: f64,
}

impl Default for ObstacleBins {
    fn default() -> Self {
        ObstacleBins::empty()
    }
}

impl ObstacleBins {
    /// No data in any bin.
    pub const fn empty() -> Self {
        ObstacleBins {
            distances_m: [None; BIN_COUNT],
            min_distance_m: 0.0,
            max_distance_m: 0.0,
        }
    }

    /// The bins of `scan` (empty if the scan cannot be interpreted). No allocation.
    pub fn from_scan(scan: &LaserScan, perception: &PerceptionSettings) -> Self {
        let mut bins = ObstacleBins::empty();
        if scan.validate().is_err() {
            return bins;
        }
        bins.min_distance_m = scan.range_min_m;
        bins.max_distance_m = scan.range_max_m;
        for (i, class) in beam_classes(scan, perception) {
            let r = match class {
                BeamClass::Return(r) => r,
                BeamClass::NoReturn => scan.range_max_m,
                BeamClass::Invalid | BeamClass::Dropout => continue,
            };
            if !r.is_finite() {
                continue;
            }
            let bin = bin_of_angle(scan.beam_angle_rad(i));
            let slot = &mut bins.distances_m[bin];
            *slot = Some(slot.map_or(r, |d| d.min(r)));
        }
        bins
    }

    /// Whether any bin has data.
    pub fn has_data(&self) -> bool {
        self.distances_m.iter().any(Option::is_some)
    }

    /// The body-frame unit vector of bin `i` (`i * 5 deg`, counter-clockwise from x).
    pub fn direction(i: usize) -> [f64; 2] {
        let a = (i as f64 * BIN_SIZE_DEG).to_radians();
        [a.cos(), a.sin()]
    }
}

/// The bin whose direction is nearest to body angle `angle_rad` (counter-clockwise).
pub fn bin_of_angle(angle_rad: f64) -> usize {
    let a = wrap_angle_rad(angle_rad).rem_euclid(TAU).to_degrees();
    ((a / BIN_SIZE_DEG).round() as usize) % BIN_COUNT
}

/// The bin `floor(angle / 5 deg)` PX4 puts a setpoint direction in (`_transformSetpoint`).
pub fn setpoint_bin(angle_rad: f64) -> usize {
    let a = wrap_angle_rad(angle_rad).rem_euclid(TAU).to_degrees();
    ((a / BIN_SIZE_DEG).floor() as usize) % BIN_COUNT
}

/// `i` wrapped into `0..72`.
pub fn wrap_bin(i: i64) -> usize {
    i.rem_euclid(BIN_COUNT as i64) as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scan(ranges: Vec<f64>) -> LaserScan {
        let n = ranges.len() as f64;
        LaserScan {
            angle_min_rad: -std::f64::consts::PI,
            angle_increment_rad: TAU / n,
            range_min_m: 0.1,
            range_max_m: 15.0,
            ranges,
        }
    }

    #[test]
    fn each_bin_holds_the_minimum_of_its_beams() {
        let mut r = vec![5.0; 360];
        r[180] = 2.0; // 0 deg
        r[181] = 1.5; // 1 deg: same bin 0
        r[270] = 3.0; // 90 deg: bin 18
        let bins = ObstacleBins::from_scan(&scan(r), &PerceptionSettings::default());
        assert_eq!(bins.distances_m[0], Some(1.5));
        assert_eq!(bins.distances_m[18], Some(3.0));
        assert_eq!(bins.distances_m[36], Some(5.0));
        assert!(bins.distances_m.iter().all(Option::is_some));
    }

    #[test]
    fn invalid_beams_leave_bins_empty_and_a_bad_scan_is_empty() {
        let bins = ObstacleBins::from_scan(&scan(vec![f64::NAN; 360]), &PerceptionSettings::default());
        assert!(!bins.has_data());
        let mut bad = scan(vec![1.0; 360]);
        bad.angle_increment_rad = 0.0;
        assert!(!ObstacleBins::from_scan(&bad, &PerceptionSettings::default()).has_data());
    }

    #[test]
    fn angles_map_to_bins() {
        assert_eq!(bin_of_angle(0.0), 0);
        assert_eq!(bin_of_angle(-1f64.to_radians()), 0);
        assert_eq!(bin_of_angle(-5f64.to_radians()), 71);
        assert_eq!(setpoint_bin(-1f64.to_radians()), 71);
        assert_eq!(wrap_bin(-1), 71);
        assert_eq!(wrap_bin(72), 0);
    }
}
