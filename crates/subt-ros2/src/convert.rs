//! Every conversion between ROS 2 messages and the onboard core's plain types
//! (`crates/subt-onboard/src/sensors.rs`), in one place.
//!
//! ROS (REP-103): body `base_link` FLU (x forward, y left, z up), world ENU (z up), angles
//! right-handed. The core's body frame is FLU too and its world frame is z up with yaw
//! counter-clockwise, so the ZYX Euler angles of a ROS orientation *are* the core's roll
//! `phi`, pitch `theta` (positive nose down: a positive rotation about +y left tips +x
//! down) and yaw, with no sign change; only the yaw origin differs (east here), and the
//! core only ever uses yaw differences. MAVROS wants the attitude setpoint as base_link in
//! ENU too and converts to NED/FRD itself. Ranges follow REP-117: `+inf` = nothing within
//! `max_range`, `-inf` = closer than `min_range`.

use subt_core::perception::RangeReading;
use subt_onboard::{Attitude, AttitudeTarget as CoreTarget, Imu as CoreImu, ScanHeader, Velocity};

use crate::msg::{AttitudeTarget, Header, Imu, LaserScan, Quaternion, Vector3};

/// ZYX Euler angles (roll, pitch, yaw) [rad] -> unit quaternion (ROS order x, y, z, w).
pub fn quaternion_from_rpy(roll: f64, pitch: f64, yaw: f64) -> Quaternion {
    let (sr, cr) = (0.5 * roll).sin_cos();
    let (sp, cp) = (0.5 * pitch).sin_cos();
    let (sy, cy) = (0.5 * yaw).sin_cos();
    Quaternion {
        w: cr * cp * cy + sr * sp * sy,
        x: sr * cp * cy - cr * sp * sy,
        y: cr * sp * cy + sr * cp * sy,
        z: cr * cp * sy - sr * sp * cy,
    }
}

/// Quaternion -> ZYX Euler angles (roll, pitch, yaw) [rad]; `None` unless finite and of
/// norm 1 within 1e-3 (a zero quaternion means "no orientation").
pub fn rpy_from_quaternion(q: &Quaternion) -> Option<(f64, f64, f64)> {
    let n = (q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z).sqrt();
    if !n.is_finite() || (n - 1.0).abs() > 1e-3 {
        return None;
    }
    let (w, x, y, z) = (q.w / n, q.x / n, q.y / n, q.z / n);
    let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
    let yaw = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
    Some((roll, pitch, yaw))
}

/// `sensor_msgs/Imu` (orientation of base_link in ENU) -> the core's attitude, or `None`
/// when the message has no orientation (covariance element 0 = -1, or not a unit quaternion).
pub fn attitude_from_imu(m: &Imu) -> Option<Attitude> {
    if m.orientation_covariance[0] == -1.0 {
        return None;
    }
    let (roll_rad, pitch_rad, yaw_rad) = rpy_from_quaternion(&m.orientation)?;
    Some(Attitude {
        roll_rad,
        pitch_rad,
        yaw_rad,
        rates_rps: m.angular_velocity.to_array(),
    })
}

/// `sensor_msgs/Imu` -> the core's IMU sample (gyro, specific force; FLU both).
pub fn imu_sample(m: &Imu) -> CoreImu {
    CoreImu {
        gyro_rps: m.angular_velocity.to_array(),
        accel_mps2: m.linear_acceleration.to_array(),
    }
}

/// A body-frame (FLU) velocity -> the core's heading frame (yaw-aligned, level: `vx, vy`
/// horizontal, `vz` up) given roll `phi` and pitch `theta`: `v_h = R_y(theta) R_x(phi) v_b`.
pub fn velocity_heading_from_body(v_body: [f64; 3], roll_rad: f64, pitch_rad: f64) -> Velocity {
    let (sr, cr) = roll_rad.sin_cos();
    let (sp, cp) = pitch_rad.sin_cos();
    let [x, y, z] = v_body;
    // R_x(phi)
    let (y1, z1) = (cr * y - sr * z, sr * y + cr * z);
    // R_y(theta)
    let (x2, z2) = (cp * x + sp * z1, -sp * x + cp * z1);
    Velocity { v_mps: [x2, y1, z2] }
}

/// A `sensor_msgs/Range` reading -> the core's, REP-117: `+inf` (nothing within
/// `max_range`) becomes `max_range`, `-inf` (closer than `min_range`) `min_range`; NaN
/// stays NaN (the core rejects and counts it).
pub fn range_reading(range: f32, min_range: f32, max_range: f32) -> RangeReading {
    let r = f64::from(range);
    let (lo, hi) = (f64::from(min_range), f64::from(max_range));
    let range_m = if r == f64::INFINITY {
        hi
    } else if r == f64::NEG_INFINITY {
        lo
    } else {
        r
    };
    RangeReading {
        range_m,
        range_min_m: lo,
        range_max_m: hi,
    }
}

/// An f32 angle [rad] of a LaserScan, widened: when it is the f32 rounding of a simple
/// fraction of pi (`m pi / q`, `q` in 1, 2, 4, 8, 180, 360, 720, 1440, or `pi / n` for an
/// integer `n`: what drivers compute, e.g. `-pi/2` and `pi/180`), that fraction in f64, else
/// the plain widening. Without this the f32 rounding (about 1e-6 rad over 180 beams) moves a
/// beam that lies on a perception sector boundary (+-45 deg) across it.
pub fn widen_angle_f32(a: f32) -> f64 {
    use std::f64::consts::PI;
    let plain = f64::from(a);
    if !plain.is_finite() || a == 0.0 {
        return plain;
    }
    let n = (PI / plain).round();
    if n.abs() >= 1.0 && n.abs() <= 1e5 && (PI / n) as f32 == a {
        return PI / n;
    }
    for q in [1.0, 2.0, 4.0, 8.0, 180.0, 360.0, 720.0, 1440.0] {
        let m = (plain * q / PI).round();
        if m.abs() <= 4.0 * q && (m * PI / q) as f32 == a {
            return m * PI / q;
        }
    }
    plain
}

/// An f32 reading [m], widened to the shortest decimal that rounds to it (a value logged as
/// `10.25375` comes back as that, not `10.253749847...`); non-finite values stay as they are.
pub fn widen_decimal_f32(x: f32) -> f64 {
    if !x.is_finite() {
        return f64::from(x);
    }
    let mut buf = [0u8; 48];
    let mut w = std::io::Cursor::new(&mut buf[..]);
    if std::io::Write::write_fmt(&mut w, format_args!("{x}")).is_err() {
        return f64::from(x);
    }
    let len = w.position() as usize;
    std::str::from_utf8(&buf[..len])
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
        .unwrap_or(f64::from(x))
}

/// The geometry of a `sensor_msgs/LaserScan` (CCW from the lidar's x, taken as base_link's),
/// angles through [`widen_angle_f32`], limits through [`widen_decimal_f32`].
pub fn scan_header(m: &LaserScan) -> ScanHeader {
    ScanHeader {
        angle_min_rad: widen_angle_f32(m.angle_min),
        angle_increment_rad: widen_angle_f32(m.angle_increment),
        range_min_m: widen_decimal_f32(m.range_min),
        range_max_m: widen_decimal_f32(m.range_max),
    }
}

/// The core's attitude target -> `mavros_msgs/AttitudeTarget`: orientation = base_link (FLU)
/// in ENU from (roll, pitch, the integrated yaw), `body_rate.z` = the yaw rate (CCW),
/// thrust = `T / g * hover_throttle` (already normalized by the core).
pub fn attitude_target_msg(t: &CoreTarget, type_mask: u8, header: Header) -> AttitudeTarget {
    AttitudeTarget {
        header,
        type_mask,
        orientation: quaternion_from_rpy(t.roll_rad, t.pitch_rad, t.yaw_rad),
        body_rate: Vector3 {
            x: 0.0,
            y: 0.0,
            z: t.yaw_rate_rps,
        },
        thrust: t.thrust as f32,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euler_round_trip_and_pitch_sign() {
        for &(r, p, y) in &[(0.1, -0.2, 0.3), (-0.4, 0.3, -2.9), (0.0, 0.0, 3.1)] {
            let q = quaternion_from_rpy(r, p, y);
            let (r2, p2, y2) = rpy_from_quaternion(&q).unwrap();
            assert!((r - r2).abs() < 1e-12 && (p - p2).abs() < 1e-12 && (y - y2).abs() < 1e-12);
        }
        // positive FLU pitch tips the nose (+x) down: R * x has a negative z
        let q = quaternion_from_rpy(0.0, 0.3, 0.0);
        let z_of_x = 2.0 * (q.x * q.z - q.w * q.y);
        assert!(z_of_x < -0.29, "{z_of_x}");
        assert!(rpy_from_quaternion(&Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 0.0
        })
        .is_none());
    }

    #[test]
    fn body_velocity_to_heading_frame() {
        // nose down by theta: forward body speed has a downward component
        let v = velocity_heading_from_body([1.0, 0.0, 0.0], 0.0, 0.2);
        assert!((v.v_mps[0] - 0.2f64.cos()).abs() < 1e-12);
        assert!((v.v_mps[2] + 0.2f64.sin()).abs() < 1e-12);
        // right side down by phi: body left speed has an upward component
        let v = velocity_heading_from_body([0.0, 1.0, 0.0], 0.2, 0.0);
        assert!((v.v_mps[2] - 0.2f64.sin()).abs() < 1e-12);
    }

    #[test]
    fn f32_widening_recovers_pi_fractions_and_decimals() {
        use std::f64::consts::PI;
        assert_eq!(widen_angle_f32((-PI / 2.0) as f32), -PI / 2.0);
        assert_eq!(widen_angle_f32((PI / 180.0) as f32), PI / 180.0);
        assert_eq!(widen_angle_f32((2.0 * PI / 720.0) as f32), PI / 360.0);
        assert_eq!(widen_angle_f32(-PI as f32), -PI);
        assert_eq!(widen_angle_f32(0.3), f64::from(0.3f32), "not a fraction of pi");
        assert_eq!(widen_decimal_f32(10.25375), 10.25375);
        assert_eq!(widen_decimal_f32(0.1), 0.1);
        assert_eq!(widen_decimal_f32(f32::INFINITY), f64::INFINITY);
        assert!(widen_decimal_f32(f32::NAN).is_nan());
    }

    #[test]
    fn rep117_ranges() {
        assert_eq!(range_reading(f32::INFINITY, 0.1, 8.0).range_m, 8.0);
        assert_eq!(
            range_reading(f32::NEG_INFINITY, 0.1, 8.0).range_m,
            f64::from(0.1f32)
        );
        assert!(range_reading(f32::NAN, 0.1, 8.0).range_m.is_nan());
    }
}
