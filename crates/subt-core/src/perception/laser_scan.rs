//! The scan and range-reading inputs of perception, and their checks.

use std::f64::consts::{PI, TAU};

/// One sweep of a planar lidar, in the shape of ROS `sensor_msgs/LaserScan` (REP-117 for the
/// meaning of special readings).
///
/// Beam `i` points at `angle_min_rad + i * angle_increment_rad` in the body frame (REP-103:
/// x forward, y left, z up; angles counter-clockwise positive, 0 = body x axis). ROS's
/// `angle_max` is implied (`angle_min + (n - 1) * increment`), so it can never disagree
/// with the number of beams. The angles need not lie in `[-pi, pi)`: they are wrapped.
/// Ranges are `f64` (ROS uses `f32`; converting from it is lossless). `clone_from` reuses the
/// destination's `ranges` buffer (a derived `Clone` would allocate a new one), so holding the
/// latest scan in a preallocated one allocates nothing in the hot loop.
#[derive(Debug, PartialEq, Default)]
pub struct LaserScan {
    /// Angle of beam 0 \[rad\], counter-clockwise from body x.
    pub angle_min_rad: f64,
    /// Angle between consecutive beams \[rad\]; negative for a clockwise sweep, never 0.
    pub angle_increment_rad: f64,
    /// Shortest range the sensor measures \[m\]; shorter readings follow
    /// [`PerceptionSettings::below_range_min_reading`](super::PerceptionSettings).
    pub range_min_m: f64,
    /// Longest range the sensor measures \[m\]; readings at or above it are "no return
    /// within range" by default.
    pub range_max_m: f64,
    /// One reading per beam \[m\]; may hold `inf`, `NaN`, 0, ... (see the settings).
    pub ranges: Vec<f64>,
}

impl Clone for LaserScan {
    fn clone(&self) -> Self {
        LaserScan {
            angle_min_rad: self.angle_min_rad,
            angle_increment_rad: self.angle_increment_rad,
            range_min_m: self.range_min_m,
            range_max_m: self.range_max_m,
            ranges: self.ranges.clone(),
        }
    }

    fn clone_from(&mut self, source: &Self) {
        self.angle_min_rad = source.angle_min_rad;
        self.angle_increment_rad = source.angle_increment_rad;
        self.range_min_m = source.range_min_m;
        self.range_max_m = source.range_max_m;
        self.ranges.clone_from(&source.ranges);
    }
}

/// A single range reading (the upward range finder for `z+`), in the shape of ROS
/// `sensor_msgs/Range` without its radiation type and field of view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RangeReading {
    /// The reading \[m\]; may be `inf`, `NaN`, 0, ... (classified like a scan beam).
    pub range_m: f64,
    /// Shortest range the sensor measures \[m\].
    pub range_min_m: f64,
    /// Longest range the sensor measures \[m\].
    pub range_max_m: f64,
}

/// A scan (or range reading) that cannot be interpreted at all, whatever the settings.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ScanError {
    /// The scan has no beams.
    #[error("scan has no beams")]
    NoBeams,
    /// `angle_min_rad` is NaN or infinite.
    #[error("scan angle_min_rad must be finite, got {0}")]
    BadAngleMin(f64),
    /// `angle_increment_rad` is NaN, infinite or zero.
    #[error("scan angle_increment_rad must be finite and non-zero, got {0}")]
    BadAngleIncrement(f64),
    /// The scan's range limits are not `0 <= range_min_m < range_max_m < inf`.
    #[error("scan range limits must satisfy 0 <= range_min_m < range_max_m < inf, got [{min_m}, {max_m}]")]
    BadRangeLimits {
        /// The scan's `range_min_m`.
        min_m: f64,
        /// The scan's `range_max_m`.
        max_m: f64,
    },
    /// The upward reading's limits are not `0 <= range_min_m < range_max_m < inf`.
    #[error("upward range limits must satisfy 0 <= range_min_m < range_max_m < inf, got [{min_m}, {max_m}]")]
    BadUpwardRangeLimits {
        /// The reading's `range_min_m`.
        min_m: f64,
        /// The reading's `range_max_m`.
        max_m: f64,
    },
    /// The downward reading's (floor) limits are not `0 <= range_min_m < range_max_m < inf`.
    #[error(
        "downward range limits must satisfy 0 <= range_min_m < range_max_m < inf, got [{min_m}, {max_m}]"
    )]
    BadDownwardRangeLimits {
        /// The reading's `range_min_m`.
        min_m: f64,
        /// The reading's `range_max_m`.
        max_m: f64,
    },
}

fn range_limits_ok(min_m: f64, max_m: f64) -> bool {
    min_m.is_finite() && max_m.is_finite() && min_m >= 0.0 && max_m > min_m
}

impl LaserScan {
    /// Checks what no setting can repair: at least one beam, finite non-zero angles, sane
    /// range limits. The readings themselves are never an error (they are classified).
    pub fn validate(&self) -> Result<(), ScanError> {
        if self.ranges.is_empty() {
            return Err(ScanError::NoBeams);
        }
        if !self.angle_min_rad.is_finite() {
            return Err(ScanError::BadAngleMin(self.angle_min_rad));
        }
        if !self.angle_increment_rad.is_finite() || self.angle_increment_rad == 0.0 {
            return Err(ScanError::BadAngleIncrement(self.angle_increment_rad));
        }
        if !range_limits_ok(self.range_min_m, self.range_max_m) {
            return Err(ScanError::BadRangeLimits {
                min_m: self.range_min_m,
                max_m: self.range_max_m,
            });
        }
        Ok(())
    }

    /// Number of beams.
    pub fn len(&self) -> usize {
        self.ranges.len()
    }

    /// True when the scan has no beams.
    pub fn is_empty(&self) -> bool {
        self.ranges.is_empty()
    }

    /// Angle of beam `i` \[rad\], wrapped to `[-pi, pi)`.
    pub fn beam_angle_rad(&self, i: usize) -> f64 {
        wrap_angle_rad(self.angle_min_rad + i as f64 * self.angle_increment_rad)
    }

    /// True when the beams go all the way round (span `n |increment|` within half an
    /// increment of `2 pi` or more): then beam `n - 1` neighbours beam 0.
    pub fn is_full_turn(&self) -> bool {
        let inc = self.angle_increment_rad.abs();
        self.ranges.len() as f64 * inc >= TAU - 0.5 * inc
    }
}

impl RangeReading {
    /// Checks the reading's limits (the reading itself is classified, never an error).
    pub fn validate(&self) -> Result<(), ScanError> {
        if range_limits_ok(self.range_min_m, self.range_max_m) {
            Ok(())
        } else {
            Err(ScanError::BadUpwardRangeLimits {
                min_m: self.range_min_m,
                max_m: self.range_max_m,
            })
        }
    }
}

/// Wraps an angle to `[-pi, pi)` \[rad\]. Non-finite input stays non-finite.
pub fn wrap_angle_rad(angle_rad: f64) -> f64 {
    (angle_rad + PI).rem_euclid(TAU) - PI
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scan(n: usize) -> LaserScan {
        LaserScan {
            angle_min_rad: -PI / 2.0,
            angle_increment_rad: PI / 180.0,
            range_min_m: 0.1,
            range_max_m: 30.0,
            ranges: vec![1.0; n],
        }
    }

    #[test]
    fn clone_and_clone_from_copy_every_field_and_clone_from_keeps_the_buffer() {
        let mut source = scan(360);
        source.angle_min_rad = -PI;
        source.range_min_m = 0.2;
        source.range_max_m = 12.0;
        source.ranges[7] = f64::INFINITY;
        assert_eq!(source.clone(), source);
        let mut held = scan(360);
        let buffer = held.ranges.as_ptr();
        held.clone_from(&source);
        assert_eq!(held, source);
        assert_eq!(held.ranges.as_ptr(), buffer, "same length: the buffer is reused");
    }

    #[test]
    fn len_and_is_empty_count_the_beams() {
        assert!(scan(0).is_empty());
        assert_eq!(scan(0).len(), 0);
        assert!(!scan(3).is_empty());
        assert_eq!(scan(3).len(), 3);
    }

    #[test]
    fn malformed_scans_are_errors() {
        assert_eq!(scan(0).validate(), Err(ScanError::NoBeams));
        let mut s = scan(10);
        s.angle_increment_rad = f64::NAN;
        assert!(matches!(s.validate(), Err(ScanError::BadAngleIncrement(_))));
        s.angle_increment_rad = 0.0;
        assert!(matches!(s.validate(), Err(ScanError::BadAngleIncrement(_))));
        let mut s = scan(10);
        s.angle_min_rad = f64::INFINITY;
        assert!(matches!(s.validate(), Err(ScanError::BadAngleMin(_))));
        let mut s = scan(10);
        s.range_max_m = 0.05;
        assert!(matches!(s.validate(), Err(ScanError::BadRangeLimits { .. })));
        s.range_max_m = f64::INFINITY;
        assert!(matches!(s.validate(), Err(ScanError::BadRangeLimits { .. })));
        scan(1).validate().unwrap();
    }

    #[test]
    fn wrap_is_in_half_open_interval() {
        assert!((wrap_angle_rad(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
        assert_eq!(wrap_angle_rad(PI), -PI);
        assert!((wrap_angle_rad(-PI / 2.0) + PI / 2.0).abs() < 1e-12);
        assert!(wrap_angle_rad(f64::NAN).is_nan());
    }

    #[test]
    fn full_turn_detection() {
        let mut s = scan(360);
        assert!(s.is_full_turn());
        s.ranges.truncate(180);
        assert!(!s.is_full_turn());
        // one beam short of the turn is not one; within half an increment of it is
        let mut s = scan(359);
        assert!(!s.is_full_turn(), "359 x 1 deg");
        s.ranges.push(1.0);
        s.angle_increment_rad = (359.6f64 / 360.0).to_radians();
        assert!(s.is_full_turn(), "360 beams spanning 359.6 deg");
        s.angle_increment_rad = -s.angle_increment_rad;
        assert!(s.is_full_turn(), "clockwise");
    }
}
