//! The latest sample of each sensor with its time stamp, the validity checks that keep
//! malformed fields out of the NMPC, and the freshness test against each sensor's timeout.
//! A 3D lidar's point cloud ([`SensorSet::set_cloud`]) is copied into a buffer made on the
//! first cloud (none is made for a 2D-only flight).
//!
//! Every input is already in the core's frame (FLU body: x forward, y left, z up; yaw
//! counter-clockwise seen from above) and in SI units; the adapters convert
//! (`crates/subt-mavlink/src/frames.rs` for MAVLink's NED/FRD).

use subt_core::perception::{LaserScan, PointCloud, RangeReading};

use crate::settings::OnboardSettings;

/// Attitude of the body, FLU, relative to a z-up world frame (roll, pitch, yaw CCW).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Attitude {
    /// Roll `phi` [rad] (positive: right side down).
    pub roll_rad: f64,
    /// Pitch `theta` [rad] (positive: nose down, accelerates forward; the model's sign).
    pub pitch_rad: f64,
    /// Yaw [rad], counter-clockwise.
    pub yaw_rad: f64,
    /// Body rates `[p, q, r]` [rad/s], FLU.
    pub rates_rps: [f64; 3],
}

/// One IMU sample, FLU body frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Imu {
    /// Angular velocity `[p, q, r]` [rad/s].
    pub gyro_rps: [f64; 3],
    /// Specific force [m/s^2] (reads `+g` on z at rest).
    pub accel_mps2: [f64; 3],
}

/// A velocity estimate in the heading frame (yaw-aligned, horizontal: the NMPC's `vx, vy`)
/// and the vertical velocity (z up) [m/s].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Velocity {
    /// `[vx, vy, vz]` [m/s].
    pub v_mps: [f64; 3],
}

/// An optical-flow body velocity (horizontal, FLU) [m/s].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Flow {
    /// `[vx, vy]` [m/s].
    pub v_body_mps: [f64; 2],
}

/// The geometry of a scan (see `subt_core::perception::LaserScan`: CCW, radians, metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanHeader {
    /// Angle of beam 0 [rad], counter-clockwise from body x.
    pub angle_min_rad: f64,
    /// Angle between consecutive beams [rad] (negative: clockwise sweep).
    pub angle_increment_rad: f64,
    /// Shortest range the sensor measures [m].
    pub range_min_m: f64,
    /// Longest range the sensor measures [m].
    pub range_max_m: f64,
}

/// The sensors the core tracks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sensor {
    /// The 2D lidar scan.
    Scan,
    /// The attitude.
    Attitude,
    /// The velocity estimate.
    Velocity,
    /// The downward range finder (altitude).
    RangeDown,
    /// The upward range finder (`z+`).
    RangeUp,
    /// The IMU.
    Imu,
    /// The optical flow.
    Flow,
    /// The 3D lidar's point cloud.
    Cloud,
}

impl Sensor {
    /// Name as written in the log and in status texts.
    pub fn as_str(&self) -> &'static str {
        match self {
            Sensor::Scan => "scan",
            Sensor::Attitude => "attitude",
            Sensor::Velocity => "velocity",
            Sensor::RangeDown => "range_down",
            Sensor::RangeUp => "range_up",
            Sensor::Imu => "imu",
            Sensor::Flow => "flow",
            Sensor::Cloud => "cloud",
        }
    }

    /// The log's `fallback` of a step held in the stale-sensor brake by this sensor.
    pub fn brake_str(&self) -> &'static str {
        match self {
            Sensor::Scan => "brake:stale_scan",
            Sensor::Attitude => "brake:stale_attitude",
            Sensor::Velocity => "brake:stale_velocity",
            Sensor::RangeDown => "brake:stale_range_down",
            Sensor::RangeUp => "brake:stale_range_up",
            Sensor::Imu => "brake:stale_imu",
            Sensor::Flow => "brake:stale_flow",
            Sensor::Cloud => "brake:stale_cloud",
        }
    }

    /// Every sensor, in the order of the counters.
    pub const ALL: [Sensor; 8] = [
        Sensor::Scan,
        Sensor::Attitude,
        Sensor::Velocity,
        Sensor::RangeDown,
        Sensor::RangeUp,
        Sensor::Imu,
        Sensor::Flow,
        Sensor::Cloud,
    ];

    fn index(self) -> usize {
        self as usize
    }
}

/// Why a sample was rejected (it never reaches the NMPC).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rejection {
    /// A field is NaN or infinite where a number is needed.
    NonFinite,
    /// A field is outside its physical range (tilt, speed, a 0 m range, bad limits).
    OutOfRange,
    /// A scan with fewer beams than `onboard.min_scan_beams`, or an uninterpretable one.
    ShortScan,
    /// A point cloud without a single valid point (every point NaN, infinite or the
    /// `(0, 0, 0)` of a no-return), or an empty one.
    NoValidPoint,
    /// A point cloud with more points than `onboard.cloud_max_points`.
    TooManyPoints,
}

/// The latest valid point cloud, in a buffer allocated once (`onboard.cloud_max_points`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StoredCloud {
    /// The points `[x, y, z]` in the sensor frame (FLU axes) \[m\]; NaN: no return.
    pub points_m: Vec<[f32; 3]>,
    /// The sensor's origin in the body frame \[m\].
    pub sensor_offset_m: [f64; 3],
    /// The sensor's longest range \[m\].
    pub range_max_m: f64,
}

impl StoredCloud {
    /// The cloud as perception's input (borrowed).
    pub fn cloud(&self) -> PointCloud<'_> {
        PointCloud {
            points_m: &self.points_m,
            sensor_offset_m: self.sensor_offset_m,
            range_max_m: self.range_max_m,
        }
    }
}

/// A point that says something: finite and not the `(0, 0, 0)` of a no-return.
fn is_valid_point(p: &[f32; 3]) -> bool {
    p.iter().all(|c| c.is_finite()) && p.iter().any(|c| *c != 0.0)
}

/// A sample and the time it arrived [s] (the caller's clock).
#[derive(Debug, Clone, PartialEq)]
pub struct Stamped<T> {
    /// The sample.
    pub value: T,
    /// Its time stamp [s].
    pub t_s: f64,
}

/// The latest valid sample of every sensor, and the rejection counters.
#[derive(Debug, Clone, Default)]
pub struct SensorSet {
    /// Latest scan (its buffer is reused: no allocation once the beam count is reached).
    pub scan: Option<Stamped<LaserScan>>,
    /// Whether the scan is newer than the last step (a step uses each scan once).
    pub scan_is_new: bool,
    /// Latest attitude.
    pub attitude: Option<Stamped<Attitude>>,
    /// Latest velocity estimate.
    pub velocity: Option<Stamped<Velocity>>,
    /// Latest downward range.
    pub range_down: Option<Stamped<RangeReading>>,
    /// Latest upward range.
    pub range_up: Option<Stamped<RangeReading>>,
    /// Latest IMU sample.
    pub imu: Option<Stamped<Imu>>,
    /// Latest optical flow.
    pub flow: Option<Stamped<Flow>>,
    /// Latest valid point cloud (its buffer is allocated once, on the first cloud, with
    /// `onboard.cloud_max_points` points: none without a 3D lidar).
    pub cloud: Option<Stamped<StoredCloud>>,
    /// Whether the cloud is newer than the last step (a step uses each cloud once).
    pub cloud_is_new: bool,
    /// Rejected samples per sensor, in [`Sensor::ALL`] order.
    pub rejected: [u64; 8],
    /// Scratch buffer of an incoming scan (swapped in once it passed the checks).
    scratch: Vec<f64>,
}

fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn check_range(r: &RangeReading) -> Result<(), Rejection> {
    if !all_finite(&[r.range_m, r.range_min_m, r.range_max_m]) {
        return Err(Rejection::NonFinite);
    }
    if r.range_m <= 0.0 || r.range_min_m < 0.0 || r.range_max_m <= r.range_min_m {
        return Err(Rejection::OutOfRange);
    }
    Ok(())
}

impl SensorSet {
    fn count(&mut self, sensor: Sensor, r: Result<(), Rejection>) -> Result<(), Rejection> {
        if r.is_err() {
            self.rejected[sensor.index()] += 1;
        }
        r
    }

    /// Rejected samples of one sensor.
    pub fn rejected(&self, sensor: Sensor) -> u64 {
        self.rejected[sensor.index()]
    }

    /// Stores an attitude: finite, `|roll|, |pitch| <= max_tilt_rad`.
    pub fn set_attitude(&mut self, a: Attitude, t_s: f64, s: &OnboardSettings) -> Result<(), Rejection> {
        let r = if !all_finite(&[a.roll_rad, a.pitch_rad, a.yaw_rad]) || !all_finite(&a.rates_rps) {
            Err(Rejection::NonFinite)
        } else if a.roll_rad.abs() > s.max_tilt_rad || a.pitch_rad.abs() > s.max_tilt_rad {
            Err(Rejection::OutOfRange)
        } else {
            Ok(())
        };
        self.count(Sensor::Attitude, r)?;
        self.attitude = Some(Stamped { value: a, t_s });
        Ok(())
    }

    /// Stores a velocity estimate: finite, each component within `max_speed_mps`.
    pub fn set_velocity(&mut self, v: Velocity, t_s: f64, s: &OnboardSettings) -> Result<(), Rejection> {
        let r = if !all_finite(&v.v_mps) {
            Err(Rejection::NonFinite)
        } else if v.v_mps.iter().any(|c| c.abs() > s.max_speed_mps) {
            Err(Rejection::OutOfRange)
        } else {
            Ok(())
        };
        self.count(Sensor::Velocity, r)?;
        self.velocity = Some(Stamped { value: v, t_s });
        Ok(())
    }

    /// Stores a downward range: finite, `> 0` (a 0 m reading is rejected), sane limits.
    pub fn set_range_down(&mut self, r: RangeReading, t_s: f64) -> Result<(), Rejection> {
        let c = check_range(&r);
        self.count(Sensor::RangeDown, c)?;
        self.range_down = Some(Stamped { value: r, t_s });
        Ok(())
    }

    /// Stores an upward range: as [`Self::set_range_down`], except that `+inf` is a valid
    /// reading (REP-117: no return within `range_max_m`, i.e. nothing above; perception then
    /// takes `range_max_m`), not a non-finite sample.
    pub fn set_range_up(&mut self, r: RangeReading, t_s: f64) -> Result<(), Rejection> {
        let c = if r.range_m == f64::INFINITY {
            check_range(&RangeReading {
                range_m: r.range_max_m,
                ..r
            })
        } else {
            check_range(&r)
        };
        self.count(Sensor::RangeUp, c)?;
        self.range_up = Some(Stamped { value: r, t_s });
        Ok(())
    }

    /// Stores an IMU sample: finite.
    pub fn set_imu(&mut self, imu: Imu, t_s: f64) -> Result<(), Rejection> {
        let r = if all_finite(&imu.gyro_rps) && all_finite(&imu.accel_mps2) {
            Ok(())
        } else {
            Err(Rejection::NonFinite)
        };
        self.count(Sensor::Imu, r)?;
        self.imu = Some(Stamped { value: imu, t_s });
        Ok(())
    }

    /// Stores an optical-flow velocity: finite, within `max_speed_mps`.
    pub fn set_flow(&mut self, f: Flow, t_s: f64, s: &OnboardSettings) -> Result<(), Rejection> {
        let r = if !all_finite(&f.v_body_mps) {
            Err(Rejection::NonFinite)
        } else if f.v_body_mps.iter().any(|c| c.abs() > s.max_speed_mps) {
            Err(Rejection::OutOfRange)
        } else {
            Ok(())
        };
        self.count(Sensor::Flow, r)?;
        self.flow = Some(Stamped { value: f, t_s });
        Ok(())
    }

    /// Stores a scan, reusing the buffers (no allocation once the beam count is reached).
    /// Rejected: fewer than `min_scan_beams` known (non-NaN) beams, or a scan that [`LaserScan::validate`] refuses. The readings
    /// themselves may be NaN/inf (perception classifies them).
    pub fn set_scan(
        &mut self,
        header: ScanHeader,
        ranges_m: impl ExactSizeIterator<Item = f64>,
        t_s: f64,
        s: &OnboardSettings,
    ) -> Result<(), Rejection> {
        let ScanHeader {
            angle_min_rad,
            angle_increment_rad,
            range_min_m,
            range_max_m,
        } = header;
        let header_ok = angle_min_rad.is_finite()
            && angle_increment_rad.is_finite()
            && angle_increment_rad != 0.0
            && range_min_m.is_finite()
            && range_max_m.is_finite()
            && range_min_m >= 0.0
            && range_max_m > range_min_m;
        self.scratch.clear();
        self.scratch.extend(ranges_m);
        let known = self.scratch.iter().filter(|r| !r.is_nan()).count();
        if known < s.min_scan_beams || !header_ok {
            // the previous scan stays as it was and ages out by its own stamp
            self.rejected[Sensor::Scan.index()] += 1;
            return Err(Rejection::ShortScan);
        }
        let stamped = self.scan.get_or_insert_with(|| Stamped {
            value: LaserScan::default(),
            t_s,
        });
        let scan = &mut stamped.value;
        scan.angle_min_rad = angle_min_rad;
        scan.angle_increment_rad = angle_increment_rad;
        scan.range_min_m = range_min_m;
        scan.range_max_m = range_max_m;
        std::mem::swap(&mut scan.ranges, &mut self.scratch);
        stamped.t_s = t_s;
        self.scan_is_new = true;
        Ok(())
    }

    /// Stores a point cloud (sensor frame, FLU axes): copied into the buffer made on the
    /// first cloud with `cloud_max_points` points (no allocation after it). NaN points and
    /// `(0, 0, 0)` are legal no-returns; rejected (and counted): a cloud without any valid
    /// point ([`Rejection::NoValidPoint`]), more points than `cloud_max_points`
    /// ([`Rejection::TooManyPoints`]), a non-finite sensor offset or range limit
    /// ([`Rejection::NonFinite`]), a range limit `<= 0` ([`Rejection::OutOfRange`]). A
    /// rejected cloud leaves the previous one as it was (it ages out by its own stamp).
    pub fn set_cloud(
        &mut self,
        cloud: &PointCloud<'_>,
        t_s: f64,
        s: &OnboardSettings,
    ) -> Result<(), Rejection> {
        let r = if !(cloud.sensor_offset_m.iter().all(|v| v.is_finite()) && cloud.range_max_m.is_finite()) {
            Err(Rejection::NonFinite)
        } else if cloud.range_max_m <= 0.0 {
            Err(Rejection::OutOfRange)
        } else if cloud.points_m.len() > s.cloud_max_points {
            Err(Rejection::TooManyPoints)
        } else if !cloud.points_m.iter().any(is_valid_point) {
            Err(Rejection::NoValidPoint)
        } else {
            Ok(())
        };
        self.count(Sensor::Cloud, r)?;
        let stamped = self.cloud.get_or_insert_with(|| Stamped {
            value: StoredCloud {
                points_m: Vec::with_capacity(s.cloud_max_points),
                sensor_offset_m: [0.0; 3],
                range_max_m: 1.0,
            },
            t_s,
        });
        let stored = &mut stamped.value;
        stored.points_m.clear();
        stored.points_m.extend_from_slice(cloud.points_m);
        stored.sensor_offset_m = cloud.sensor_offset_m;
        stored.range_max_m = cloud.range_max_m;
        stamped.t_s = t_s;
        self.cloud_is_new = true;
        Ok(())
    }

    /// Whether the flow (ekf source) is at most `flow_timeout_s + flow_dead_reckon_s` old:
    /// the NMPC may still fly on the dead-reckoned velocity.
    pub fn flow_within_dead_reckoning(&self, now_s: f64, s: &OnboardSettings) -> bool {
        within(
            self.flow.as_ref().map(|x| x.t_s),
            now_s,
            s.flow_timeout_s + s.flow_dead_reckon_s,
        )
    }

    /// Whether `sensor`'s latest sample is younger than its timeout at `now_s`.
    pub fn is_fresh(&self, sensor: Sensor, now_s: f64, s: &OnboardSettings) -> bool {
        let (t, timeout) = match sensor {
            Sensor::Scan => (self.scan.as_ref().map(|x| x.t_s), s.scan_timeout_s),
            Sensor::Attitude => (self.attitude.as_ref().map(|x| x.t_s), s.attitude_timeout_s),
            Sensor::Velocity => (self.velocity.as_ref().map(|x| x.t_s), s.velocity_timeout_s),
            Sensor::RangeDown => (self.range_down.as_ref().map(|x| x.t_s), s.range_down_timeout_s),
            Sensor::RangeUp => (self.range_up.as_ref().map(|x| x.t_s), s.range_up_timeout_s),
            Sensor::Imu => (self.imu.as_ref().map(|x| x.t_s), s.imu_timeout_s),
            Sensor::Flow => (self.flow.as_ref().map(|x| x.t_s), s.flow_timeout_s),
            Sensor::Cloud => (self.cloud.as_ref().map(|x| x.t_s), s.cloud_timeout_s),
        };
        within(t, now_s, timeout)
    }

    /// The stamp of the latest sample of `sensor` [s], if any.
    pub fn stamp_s(&self, sensor: Sensor) -> Option<f64> {
        match sensor {
            Sensor::Scan => self.scan.as_ref().map(|x| x.t_s),
            Sensor::Attitude => self.attitude.as_ref().map(|x| x.t_s),
            Sensor::Velocity => self.velocity.as_ref().map(|x| x.t_s),
            Sensor::RangeDown => self.range_down.as_ref().map(|x| x.t_s),
            Sensor::RangeUp => self.range_up.as_ref().map(|x| x.t_s),
            Sensor::Imu => self.imu.as_ref().map(|x| x.t_s),
            Sensor::Flow => self.flow.as_ref().map(|x| x.t_s),
            Sensor::Cloud => self.cloud.as_ref().map(|x| x.t_s),
        }
    }

    /// How old the latest sample of `sensor` is at `now_s` [s]: `now - stamp`, 0 without a
    /// sample or for a stamp not in the past (the latency compensation's input age).
    pub fn age_s(&self, sensor: Sensor, now_s: f64) -> f64 {
        match self.stamp_s(sensor) {
            Some(t_s) if (now_s - t_s).is_finite() && now_s > t_s => now_s - t_s,
            _ => 0.0,
        }
    }
}

/// Whether a sample stamped `t_s` is at most `limit_s` away from `now_s` (either side).
fn within(t_s: Option<f64>, now_s: f64, limit_s: f64) -> bool {
    matches!(t_s, Some(t) if now_s - t <= limit_s && now_s - t >= -limit_s)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reading(range_m: f64) -> RangeReading {
        RangeReading {
            range_m,
            range_min_m: 0.1,
            range_max_m: 12.0,
        }
    }

    #[test]
    fn upward_no_return_is_a_reading_but_nan_zero_and_minus_inf_are_rejected() {
        let mut s = SensorSet::default();
        assert_eq!(s.set_range_up(reading(f64::INFINITY), 1.0), Ok(()));
        assert_eq!(s.range_up.as_ref().map(|r| r.value.range_m), Some(f64::INFINITY));
        assert_eq!(s.set_range_up(reading(f64::NAN), 1.1), Err(Rejection::NonFinite));
        assert_eq!(
            s.set_range_up(reading(f64::NEG_INFINITY), 1.2),
            Err(Rejection::NonFinite)
        );
        assert_eq!(s.set_range_up(reading(0.0), 1.3), Err(Rejection::OutOfRange));
        assert_eq!(s.rejected(Sensor::RangeUp), 3);
        // the downward range has no such meaning: +inf is no altitude
        assert_eq!(
            s.set_range_down(reading(f64::INFINITY), 1.4),
            Err(Rejection::NonFinite)
        );
    }
}
