//! The gentle recovery of `perception.mode = "planes"` (docs/ocp_planes.md "Recovery"): a
//! row whose safety distance cannot be kept, because the vehicle is already inside it (noise,
//! a late-seen corner, a gust) or comes too fast to brake in time, gets a safety ramp
//! `s_{r,j} = min(s_r, a_r + w t_{j+1})` instead of the constant `s_r`. Without it that OCP
//! has no feasible point and its least-violating answer is full tilt and thrust (the vehicle
//! jumped 1.2 m up at a T junction); with it the OCP is feasible and the plan brakes, then
//! backs out at `w = navigator.recovery_speed_mps`.
//!
//! The ramp is the distance of a reference manoeuvre, written for one row with the speed
//! toward it `v_in = max(0, n_r . v)`:
//! 1. the tilt takes a lag `t_l` to build (the model's attitude time constant, `tau_roll_s`/
//!    `tau_pitch_s`, for a wall; none for the roof or the floor: thrust acts at once);
//! 2. braking at the OCP's largest tilt, `a_b = g tan(min(roll_max, pitch_max))`, stops after
//!    `t_b = t_l + v_in / a_b` at `d_min = d_0 - v_in t_l - v_in^2 / (2 a_b)`;
//! 3. backing out accelerates at the gentle `a_w = g tan(navigator.recovery_tilt_rad)` to `w`.
//!
//! The line `a_r + w t` with `a_r = d_min - w t_b - w^2 / (2 a_w) - navigator.recovery_margin_m`
//! lies below that manoeuvre's distance at every `t`, so a plan exists that brakes as hard as
//! allowed and backs out with at most the gentle tilt, at most at `w`. A row that braking keeps
//! at `s_r` (`d_min >= s_r`) keeps the paper's constant safety distance, bit for bit. Nothing
//! here allocates.

use crate::config::Settings;
use crate::ocp::planes::{PlaneRows, SafetyRamp};

/// Gives every row of `rows` whose safety distance braking cannot keep its ramp (see the
/// module doc); `v_mps` is the estimated velocity `[vx, vy, vz]` (levelled body frame). With
/// `navigator.recovery_speed_mps = 0` nothing changes. Returns the number of ramped rows.
pub(super) fn ramp_rows(rows: &mut PlaneRows, v_mps: [f64; 3], settings: &Settings) -> usize {
    let nav = &settings.navigator;
    let w = nav.recovery_speed_mps;
    if w <= 0.0 || !v_mps.iter().all(|v| v.is_finite()) {
        return 0;
    }
    let g = settings.model.gravity_mps2;
    let tilt_max = settings.ocp.roll_max_rad.min(settings.ocp.pitch_max_rad);
    let a_brake = g * tilt_max.tan();
    let a_back = g * nav.recovery_tilt_rad.tan();
    let wall_lag_s = settings.model.tau_roll_s.max(settings.model.tau_pitch_s);
    let mut ramped = 0;
    for row in rows.as_mut_slice() {
        let v_in = row.along_normal(&v_mps).max(0.0);
        let lag_s = if row.normal[2].abs() > 0.5 {
            0.0
        } else {
            wall_lag_s
        };
        let t_brake_s = lag_s + v_in / a_brake;
        let d_min_m = row.distance_m - v_in * lag_s - v_in * v_in / (2.0 * a_brake);
        if d_min_m >= row.safety_distance_m {
            continue;
        }
        let start_m = d_min_m - w * t_brake_s - w * w / (2.0 * a_back) - nav.recovery_margin_m;
        if start_m.is_finite() {
            row.ramp = SafetyRamp { start_m, rate_mps: w };
            ramped += 1;
        }
    }
    ramped
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ocp::planes::PlaneRow;

    fn rows(d_m: f64) -> PlaneRows {
        let mut rows = PlaneRows::new();
        rows.push(PlaneRow::new([0.0, 1.0, 0.0], d_m, 1.0));
        rows.push(PlaneRow::new([0.0, -1.0, 0.0], 3.0, 1.0));
        rows
    }

    #[test]
    fn a_row_inside_gets_a_ramp_below_its_distance_and_the_far_row_none() {
        let s = Settings::default();
        let mut r = rows(0.6);
        assert_eq!(ramp_rows(&mut r, [0.0; 3], &s), 1);
        let (near, far) = (r.as_slice()[0], r.as_slice()[1]);
        assert!(far.ramp.is_none());
        assert_eq!(far.safety_at(0.7), 1.0);
        assert_eq!(near.ramp.rate_mps, s.navigator.recovery_speed_mps);
        // at rest: the ramp starts below d_0 (feasible) and reaches s_r within the horizon
        assert!(near.safety_at(0.05) < 0.6, "{}", near.safety_at(0.05));
        assert_eq!(near.safety_at(s.ocp.horizon as f64 * s.ocp.sample_time_s), 1.0);
    }

    #[test]
    fn approaching_fast_ramps_a_row_still_outside_and_slow_does_not() {
        let s = Settings::default();
        let mut fast = rows(1.3);
        assert_eq!(ramp_rows(&mut fast, [0.0, 1.5, 0.0], &s), 1);
        let mut slow = rows(1.3);
        assert_eq!(ramp_rows(&mut slow, [0.0, 0.1, 0.0], &s), 0);
        // moving away from a row inside: still ramped (it is inside), its start below d_0
        let mut away = rows(0.8);
        assert_eq!(ramp_rows(&mut away, [0.0, -0.3, 0.0], &s), 1);
        assert!(away.as_slice()[0].ramp.start_m < 0.8);
    }

    #[test]
    fn off_and_non_finite_velocity_change_nothing() {
        let mut s = Settings::default();
        let mut r = rows(0.6);
        assert_eq!(ramp_rows(&mut r, [f64::NAN, 0.0, 0.0], &s), 0);
        s.navigator.recovery_speed_mps = 0.0;
        assert_eq!(ramp_rows(&mut r, [0.0; 3], &s), 0);
        assert_eq!(r, rows(0.6));
    }
}
