//! Every frame conversion between MAVLink and the onboard core, in one place.
//!
//! MAVLink: world `MAV_FRAME_LOCAL_NED` (x north, y east, z down), body `BODY_FRD` (x
//! forward, y right, z down), Euler angles ZYX with pitch positive nose up, yaw clockwise from
//! north. The core (`crates/subt-onboard`, `crates/subt-core/src/model.rs`): body FLU (x
//! forward, y left, z up), world z up (x north, y west), pitch positive nose *down* (it
//! accelerates toward +x), yaw counter-clockwise. So, for the same physical rotation:
//! `roll_flu = roll_frd`, `pitch_flu = -pitch_frd`, `yaw_flu = -yaw_ned`, body vectors
//! `(x, y, z)_flu = (x, -y, -z)_frd`.

use std::f64::consts::TAU;

use subt_core::perception::wrap_angle_rad;
use subt_onboard::{Attitude, ScanHeader};

/// FRD body vector -> FLU.
pub fn frd_to_flu(v: [f64; 3]) -> [f64; 3] {
    [v[0], -v[1], -v[2]]
}

/// MAVLink ATTITUDE (NED/FRD; roll, pitch, yaw, rollspeed, pitchspeed, yawspeed) -> core.
pub fn attitude_from_ned(roll: f64, pitch: f64, yaw: f64, rates_frd: [f64; 3]) -> Attitude {
    Attitude {
        roll_rad: roll,
        pitch_rad: -pitch,
        yaw_rad: -yaw,
        rates_radps: frd_to_flu(rates_frd),
    }
}

/// A NED velocity -> the core's heading frame (forward, left, up) given the NED yaw.
pub fn velocity_ned_to_heading_flu(v_ned: [f64; 3], yaw_ned_rad: f64) -> [f64; 3] {
    let (s, c) = yaw_ned_rad.sin_cos();
    let forward = c * v_ned[0] + s * v_ned[1];
    let right = -s * v_ned[0] + c * v_ned[1];
    [forward, -right, -v_ned[2]]
}

/// A body FRD velocity (ODOMETRY with `child_frame_id = BODY_FRD`) -> the core's heading
/// frame (forward, left, up): un-tilted by the FRD roll and pitch, `R_y(pitch) R_x(roll) v`.
pub fn velocity_frd_body_to_heading_flu(v_frd: [f64; 3], roll_frd: f64, pitch_frd: f64) -> [f64; 3] {
    let (sr, cr) = roll_frd.sin_cos();
    let (sp, cp) = pitch_frd.sin_cos();
    let w = [
        v_frd[0],
        cr * v_frd[1] - sr * v_frd[2],
        sr * v_frd[1] + cr * v_frd[2],
    ];
    let h = [cp * w[0] + sp * w[2], w[1], -sp * w[0] + cp * w[2]];
    [h[0], -h[1], -h[2]]
}

/// Core attitude setpoint (FLU roll, pitch, yaw) -> the SET_ATTITUDE_TARGET quaternion
/// `q = (w, x, y, z)`: the rotation MAV_FRAME_LOCAL_NED -> BODY_FRD.
pub fn quaternion_ned_frd(roll_flu: f64, pitch_flu: f64, yaw_flu: f64) -> [f64; 4] {
    euler_to_quaternion(roll_flu, -pitch_flu, wrap_angle_rad(-yaw_flu))
}

/// ZYX Euler angles (roll, pitch, yaw) -> unit quaternion `(w, x, y, z)`.
pub fn euler_to_quaternion(roll: f64, pitch: f64, yaw: f64) -> [f64; 4] {
    let (sr, cr) = (0.5 * roll).sin_cos();
    let (sp, cp) = (0.5 * pitch).sin_cos();
    let (sy, cy) = (0.5 * yaw).sin_cos();
    [
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ]
}

/// Unit quaternion `(w, x, y, z)` -> ZYX Euler angles (roll, pitch, yaw).
pub fn quaternion_to_euler(q: [f64; 4]) -> (f64, f64, f64) {
    let [w, x, y, z] = q;
    let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
    let yaw = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
    (roll, pitch, yaw)
}

/// Core yaw rate (CCW) -> MAVLink body yaw rate (FRD, clockwise).
pub fn yaw_rate_flu_to_frd(r_flu: f64) -> f64 {
    -r_flu
}

/// OBSTACLE_DISTANCE bin geometry: how many bins a message uses and where they point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObstacleGeometry {
    /// Bins in use (`min(72, round(360 / increment))`).
    pub bins: usize,
    /// The scan header in the core's convention (CCW from body x, bins reversed).
    pub header: ScanHeader,
}

/// The scan geometry of an OBSTACLE_DISTANCE message: increment [deg] (`increment_f` if
/// positive, else `increment`), `angle_offset` [deg] clockwise from forward (body frame) or
/// from north (`north_aligned` = `Some(yaw_ned_rad)`, the current NED yaw), limits in cm. The bins are
/// clockwise; the core wants counter-clockwise, so beam `j` of the core's scan is bin
/// `bins - 1 - j`. `None` for an unusable increment or limits.
pub fn obstacle_geometry(
    increment_deg: f64,
    angle_offset_deg: f64,
    min_distance_cm: u16,
    max_distance_cm: u16,
    north_aligned: Option<f64>,
) -> Option<ObstacleGeometry> {
    if !(increment_deg.is_finite() && increment_deg > 0.0 && angle_offset_deg.is_finite()) {
        return None;
    }
    if max_distance_cm <= min_distance_cm {
        return None;
    }
    let bins = ((360.0 / increment_deg).round() as usize).clamp(1, 72);
    let inc = increment_deg.to_radians();
    // clockwise angle of the last bin, from body forward
    let mut last_cw = angle_offset_deg.to_radians() + (bins - 1) as f64 * inc;
    if let Some(yaw_ned) = north_aligned {
        if !yaw_ned.is_finite() {
            return None;
        }
        last_cw -= yaw_ned;
    }
    Some(ObstacleGeometry {
        bins,
        header: ScanHeader {
            angle_min_rad: wrap_angle_rad(-last_cw % TAU),
            angle_increment_rad: inc,
            range_min_m: f64::from(min_distance_cm) / 100.0,
            range_max_m: f64::from(max_distance_cm) / 100.0,
        },
    })
}

/// One OBSTACLE_DISTANCE bin [cm] -> a core reading [m]: `65535` (unknown) -> NaN,
/// above `max_distance` (max + 1 = clear) -> `+inf` (no return), else `d / 100` (a 0 reading
/// stays 0, which perception treats as invalid).
pub fn obstacle_bin_m(d_cm: u16, max_distance_cm: u16) -> f64 {
    if d_cm == u16::MAX {
        f64::NAN
    } else if d_cm > max_distance_cm {
        f64::INFINITY
    } else {
        f64::from(d_cm) / 100.0
    }
}

// The other direction, for the simulator playing the flight controller
// (`crates/subt-mavlink/src/autopilot_sim.rs`). The simulator's world is the core's: z up,
// x north, y west, so NED = (x, -y, -z).

/// FLU body vector -> FRD (the same flip as [`frd_to_flu`]).
pub fn flu_to_frd(v: [f64; 3]) -> [f64; 3] {
    frd_to_flu(v)
}

/// A z-up world vector (x north, y west) -> NED.
pub fn world_zup_to_ned(v: [f64; 3]) -> [f64; 3] {
    [v[0], -v[1], -v[2]]
}

/// Core attitude -> MAVLink ATTITUDE `(roll, pitch, yaw, rates_frd)` (inverse of
/// [`attitude_from_ned`]); the yaw is wrapped to (-pi, pi].
pub fn attitude_to_ned(a: &Attitude) -> (f64, f64, f64, [f64; 3]) {
    (
        a.roll_rad,
        -a.pitch_rad,
        wrap_angle_rad(-a.yaw_rad),
        flu_to_frd(a.rates_radps),
    )
}

/// A SET_ATTITUDE_TARGET quaternion (MAV_FRAME_LOCAL_NED -> BODY_FRD) -> the core's
/// `(roll, pitch, yaw)` (inverse of [`quaternion_ned_frd`]).
pub fn attitude_setpoint_from_quaternion(q: [f64; 4]) -> (f64, f64, f64) {
    let (roll, pitch, yaw) = quaternion_to_euler(q);
    (roll, -pitch, -yaw)
}

/// MAVLink body yaw rate (FRD, clockwise) -> core (CCW).
pub fn yaw_rate_frd_to_flu(r_frd: f64) -> f64 {
    -r_frd
}

/// Bins of an OBSTACLE_DISTANCE in BODY_FRD with `angle_offset = 0`: bin `i` points
/// `i * 5` deg clockwise from forward.
pub const OBSTACLE_BINS: usize = 72;
/// Width of one OBSTACLE_DISTANCE bin [deg].
pub const OBSTACLE_INCREMENT_DEG: f64 = 5.0;

/// A core scan (CCW from body x, radians, metres; `inf` = no return, NaN = dropout) -> the
/// 72 clockwise OBSTACLE_DISTANCE bins [cm] (inverse of [`obstacle_geometry`] with
/// increment 5 deg, offset 0, BODY_FRD). Each bin takes the nearest finite return within
/// +-2.5 deg of its centre, at least `min_cm`; a bin whose beams are all no-returns (or
/// beyond `max_cm`) is clear (`max_cm + 1`); a bin with no usable beam at all is unknown
/// (65535).
pub fn obstacle_bins_cm(
    angle_min_rad: f64,
    angle_increment_rad: f64,
    ranges_m: &[f64],
    min_cm: u16,
    max_cm: u16,
    out: &mut [u16; OBSTACLE_BINS],
) {
    #[derive(Clone, Copy)]
    enum Bin {
        Unknown,
        Clear,
        Cm(u16),
    }
    let mut bins = [Bin::Unknown; OBSTACLE_BINS];
    let inc = OBSTACLE_INCREMENT_DEG.to_radians();
    for (j, r) in ranges_m.iter().enumerate() {
        let ccw = angle_min_rad + j as f64 * angle_increment_rad;
        let cw = (-ccw).rem_euclid(TAU);
        let i = ((cw / inc).round() as usize) % OBSTACLE_BINS;
        let here = if r.is_nan() || *r <= 0.0 {
            continue;
        } else if !r.is_finite() || *r * 100.0 > f64::from(max_cm) {
            Bin::Clear
        } else {
            Bin::Cm(((*r * 100.0).round() as u16).max(min_cm))
        };
        bins[i] = match (bins[i], here) {
            (Bin::Cm(a), Bin::Cm(b)) => Bin::Cm(a.min(b)),
            (Bin::Cm(a), _) | (_, Bin::Cm(a)) => Bin::Cm(a),
            _ => Bin::Clear,
        };
    }
    for (o, b) in out.iter_mut().zip(bins) {
        *o = match b {
            Bin::Unknown => u16::MAX,
            Bin::Clear => max_cm.saturating_add(1),
            Bin::Cm(d) => d,
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn nose_down_in_the_core_is_nose_down_in_frd() {
        // core pitch +0.2 (nose down, accelerate forward) -> FRD pitch -0.2
        let q = quaternion_ned_frd(0.0, 0.2, 0.0);
        let (r, p, y) = quaternion_to_euler(q);
        assert!(r.abs() < 1e-12 && (p + 0.2).abs() < 1e-12 && y.abs() < 1e-12);
        // the body x axis in NED: (cos p, 0, -sin p) -> z down component positive = nose down
        let [w, x, yq, z] = q;
        let xz = 2.0 * (x * z - w * yq);
        assert!(xz > 0.0, "body x points down: {xz}");
    }

    #[test]
    fn yaw_left_in_the_core_is_negative_ned_yaw() {
        let (_, _, y) = quaternion_to_euler(quaternion_ned_frd(0.0, 0.0, 0.3));
        assert!((y + 0.3).abs() < 1e-12);
        let a = attitude_from_ned(0.1, 0.2, 0.3, [0.01, 0.02, 0.03]);
        assert_eq!((a.roll_rad, a.pitch_rad, a.yaw_rad), (0.1, -0.2, -0.3));
        assert_eq!(a.rates_radps, [0.01, -0.02, -0.03]);
        assert_eq!(yaw_rate_flu_to_frd(0.4), -0.4);
    }

    #[test]
    fn roll_keeps_its_sign() {
        let (r, _, _) = quaternion_to_euler(quaternion_ned_frd(0.25, 0.0, 1.0));
        assert!((r - 0.25).abs() < 1e-12);
    }

    #[test]
    fn velocity_to_heading_frame() {
        // heading east (yaw_ned = +90 deg), moving east at 1 m/s, north at 0.5 m/s, climbing
        let v = velocity_ned_to_heading_flu([0.5, 1.0, -0.2], FRAC_PI_2);
        assert!((v[0] - 1.0).abs() < 1e-12, "forward {v:?}");
        assert!(
            (v[1] - 0.5).abs() < 1e-12,
            "north is to the left when facing east {v:?}"
        );
        assert!((v[2] - 0.2).abs() < 1e-12);
    }

    #[test]
    fn body_velocity_untilts() {
        // nose up 30 deg (FRD pitch +), flying level forward at 1 m/s: the body sees it
        // partly along +x and partly along +z (down in the body is toward the tail-down)
        let p = 30f64.to_radians();
        let v_body = [p.cos(), 0.0, p.sin()];
        let h = velocity_frd_body_to_heading_flu(v_body, 0.0, p);
        assert!(
            (h[0] - 1.0).abs() < 1e-12 && h[1].abs() < 1e-12 && h[2].abs() < 1e-12,
            "{h:?}"
        );
        // right wing down 90 deg: body -z (up) is world right... body y (right) points down
        let h = velocity_frd_body_to_heading_flu([0.0, 1.0, 0.0], FRAC_PI_2, 0.0);
        assert!(
            (h[2] + 1.0).abs() < 1e-12,
            "moving along body y = descending: {h:?}"
        );
    }

    #[test]
    fn obstacle_bins_reverse_to_ccw() {
        let g = obstacle_geometry(5.0, 0.0, 20, 1200, None).unwrap();
        assert_eq!(g.bins, 72);
        assert!((g.header.angle_increment_rad - 5f64.to_radians()).abs() < 1e-12);
        // core beam j = bin 71 - j; bin 18 is 90 deg clockwise (right) -> core beam 53
        let j = 71 - 18;
        let a = wrap_angle_rad(g.header.angle_min_rad + j as f64 * g.header.angle_increment_rad);
        assert!((a + FRAC_PI_2).abs() < 1e-9, "right is -90 deg CCW, got {a}");
        // bin 0 (forward) -> beam 71 at angle 0
        let a0 = wrap_angle_rad(g.header.angle_min_rad + 71.0 * g.header.angle_increment_rad);
        assert!(a0.abs() < 1e-9, "{a0}");
        // north-aligned, heading east: the north bin (0) is on the left (+90 CCW)
        let g = obstacle_geometry(5.0, 0.0, 20, 1200, Some(FRAC_PI_2)).unwrap();
        let a = wrap_angle_rad(g.header.angle_min_rad + 71.0 * g.header.angle_increment_rad);
        assert!((a - FRAC_PI_2).abs() < 1e-9, "{a}");
        assert_eq!(obstacle_geometry(0.0, 0.0, 20, 1200, None), None);
        assert_eq!(obstacle_geometry(5.0, 0.0, 20, 20, None), None);
        assert_eq!(obstacle_geometry(10.0, 0.0, 20, 1200, None).unwrap().bins, 36);
    }

    #[test]
    fn obstacle_bin_values() {
        assert!(obstacle_bin_m(65535, 1200).is_nan());
        assert_eq!(obstacle_bin_m(1201, 1200), f64::INFINITY);
        assert_eq!(obstacle_bin_m(150, 1200), 1.5);
        assert_eq!(obstacle_bin_m(0, 1200), 0.0);
    }
    #[test]
    fn the_flight_controller_side_inverts_the_companion_side() {
        let q = quaternion_ned_frd(0.1, -0.2, 2.5);
        let (r, p, y) = attitude_setpoint_from_quaternion(q);
        assert!((r - 0.1).abs() < 1e-12 && (p + 0.2).abs() < 1e-12 && (y - 2.5).abs() < 1e-12);
        let a = Attitude {
            roll_rad: 0.1,
            pitch_rad: 0.2,
            yaw_rad: 0.3,
            rates_radps: [0.01, 0.02, 0.03],
        };
        let (r, p, y, w) = attitude_to_ned(&a);
        let back = attitude_from_ned(r, p, y, w);
        assert_eq!(
            (back.roll_rad, back.pitch_rad, back.rates_radps),
            (0.1, 0.2, a.rates_radps)
        );
        assert!((back.yaw_rad - 0.3).abs() < 1e-12, "{back:?}");
        assert_eq!(yaw_rate_frd_to_flu(yaw_rate_flu_to_frd(0.7)), 0.7);
        // moving north-west and up in the z-up world: north, -east, -down
        assert_eq!(world_zup_to_ned([1.0, 2.0, 0.5]), [1.0, -2.0, -0.5]);
    }

    #[test]
    fn scan_to_obstacle_bins_and_back() {
        // 360 beams CCW from -pi: a wall 1.5 m to the left (+90 deg CCW), nothing elsewhere,
        // one dropout straight ahead
        let n = 360;
        let inc = TAU / n as f64;
        let amin = -std::f64::consts::PI;
        let ranges: Vec<f64> = (0..n)
            .map(|j| {
                let a = wrap_angle_rad(amin + j as f64 * inc);
                if (a - FRAC_PI_2).abs() < 0.02 {
                    1.5
                } else if a.abs() < 0.01 {
                    f64::NAN
                } else {
                    f64::INFINITY
                }
            })
            .collect();
        let mut bins = [0u16; OBSTACLE_BINS];
        obstacle_bins_cm(amin, inc, &ranges, 20, 1200, &mut bins);
        // left = 270 deg clockwise = bin 54
        assert_eq!(bins[54], 150);
        assert_eq!(bins[18], 1201, "right is clear");
        assert_eq!(bins[0], 1201, "the dropout's neighbours are clear");
        // the companion side reads bin 54 as the core beam at +90 deg CCW, 1.5 m
        let g = obstacle_geometry(5.0, 0.0, 20, 1200, None).unwrap();
        let j = OBSTACLE_BINS - 1 - 54;
        let a = wrap_angle_rad(g.header.angle_min_rad + j as f64 * g.header.angle_increment_rad);
        assert!((a - FRAC_PI_2).abs() < 1e-9, "{a}");
        assert_eq!(obstacle_bin_m(bins[54], 1200), 1.5);
        // every beam a dropout: unknown
        obstacle_bins_cm(amin, inc, &vec![f64::NAN; n], 20, 1200, &mut bins);
        assert!(bins.iter().all(|b| *b == u16::MAX));
    }
}
