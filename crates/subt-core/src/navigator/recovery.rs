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

    /// The reference manoeuvre of the module doc, phase by phase: the distance to a row at
    /// `t` when the vehicle comes in at `v_in`, waits `lag_s` for the tilt, brakes at `a_b`,
    /// then backs out at `a_w` up to `w`.
    fn manoeuvre_m(d0: f64, v_in: f64, lag_s: f64, a_b: f64, a_w: f64, w: f64, t: f64) -> f64 {
        let t_b = lag_s + v_in / a_b;
        let d_min = d0 - v_in * lag_s - v_in * v_in / (2.0 * a_b);
        let t_w = t_b + w / a_w;
        if t < lag_s {
            d0 - v_in * t
        } else if t < t_b {
            let tau = t - lag_s;
            d0 - v_in * lag_s - v_in * tau + 0.5 * a_b * tau * tau
        } else if t < t_w {
            d_min + 0.5 * a_w * (t - t_b).powi(2)
        } else {
            d_min + w * w / (2.0 * a_w) + w * (t - t_w)
        }
    }

    /// The ramp lies below the manoeuvre's distance by at least `recovery_margin_m` at every
    /// time, and by exactly that once the vehicle backs out at `w` (the tightest such line):
    /// for walls (with the tilt's lag) and for the roof and the floor (without), at rest,
    /// coming in and going away.
    #[test]
    fn the_ramp_is_the_tightest_line_below_the_manoeuvre() {
        let s = Settings::default();
        let (nav, g) = (&s.navigator, s.model.gravity_mps2);
        let a_b = g * s.ocp.roll_max_rad.min(s.ocp.pitch_max_rad).tan();
        let a_w = g * nav.recovery_tilt_rad.tan();
        let w = nav.recovery_speed_mps;
        let wall_lag_s = s.model.tau_roll_s.max(s.model.tau_pitch_s);
        let normals = [
            [0.0, 1.0, 0.0],
            [-0.6, -0.8, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0],
        ];
        let mut checked = 0;
        for n in normals {
            for v in [[0.0; 3], [0.3, 0.9, 0.4], [1.2, -0.5, -0.6], [-0.4, -1.0, 0.0]] {
                for d0 in [0.4, 0.9, 1.4] {
                    let mut rows = PlaneRows::new();
                    rows.push(PlaneRow::new(n, d0, 1.0));
                    let ramped = ramp_rows(&mut rows, v, &s);
                    let row = rows.as_slice()[0];
                    let v_in = (n[0] * v[0] + n[1] * v[1] + n[2] * v[2]).max(0.0);
                    let lag_s = if n[2] != 0.0 { 0.0 } else { wall_lag_s };
                    let d_min = d0 - v_in * lag_s - v_in * v_in / (2.0 * a_b);
                    let what = format!("n {n:?} v {v:?} d0 {d0}: {row:?}");
                    if d_min >= 1.0 {
                        assert!(ramped == 0 && row.ramp.is_none(), "{what}");
                        continue;
                    }
                    assert!(ramped == 1 && row.ramp.rate_mps == w, "{what}");
                    let t_w = lag_s + v_in / a_b + w / a_w;
                    for i in 0..=400 {
                        let t = i as f64 * 0.01;
                        let gap = manoeuvre_m(d0, v_in, lag_s, a_b, a_w, w, t) - (row.ramp.start_m + w * t);
                        assert!(gap >= nav.recovery_margin_m - 1e-9, "{what}: gap {gap} at {t} s");
                        if t > t_w {
                            assert!(
                                (gap - nav.recovery_margin_m).abs() < 1e-9,
                                "{what}: gap {gap} at {t} s"
                            );
                        }
                    }
                    checked += 1;
                }
            }
        }
        assert!(checked >= 20, "{checked} ramped rows checked");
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
