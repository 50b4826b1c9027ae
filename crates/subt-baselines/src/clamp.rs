//! PX4's CollisionPrevention, velocity form, written from its source: PX4-Autopilot
//! `src/lib/collision_prevention/CollisionPrevention.cpp`, `_calculateConstrainedSetpoint`
//! and `_adaptSetpointDirection` as of the releases that still constrained the *velocity*
//! setpoint (v1.11-v1.14; `main`, e.g. commit 001d722a, now constrains an acceleration
//! setpoint instead, with the same bins and parameters). Parameters: `CP_DIST`,
//! `CP_DELAY`, `CP_GUIDE_ANG`, `CP_GO_NO_DATA` (`collisionprevention_params.c`) and the
//! position controller's `MPC_XY_P`, `MPC_JERK_MAX`, `MPC_ACC_HOR`.
//!
//! One step, in the body frame (PX4 works in the local frame and rotates the bins by yaw;
//! the same thing):
//! 1. no bin has data -> no movement (PX4 warns "No obstacle data, not moving");
//! 2. the setpoint's bin `floor(angle / 5 deg)`, then [`VelocityClamp::adapt_direction`]:
//!    within `+-CP_GUIDE_ANG`, the bin of least `0.5 CP_DIST |di| - mean3(d) - d` (distances
//!    in metres; PX4 writes the same cost in centimetres), which turns the setpoint toward
//!    the middle of a gap;
//! 3. for every bin with data above the sensor's minimum and facing the setpoint
//!    (`dir . bin > 0`): `v_par = max(0, v . bin)`, the stopping distance
//!    `s = max(0, d - max(CP_DIST, d_min) - v_par (CP_DELAY + age))` (the data age only for a
//!    return inside the range), and the bin's speed limit
//!    `min(MPC_XY_P s, v_smooth(s)) / (bin . dir)` when `bin . dir > 0.01`, where
//!    `v_smooth` is [`max_speed_from_distance`]; the speed is the minimum over the bins;
//! 4. the setpoint's own bin without data stops the vehicle unless `CP_GO_NO_DATA`;
//!    no bin with data at all stops it too;
//! 5. the setpoint is `dir * min(|setpoint|, limits)`.
//!
//! What the clamp never does: push away from a wall. A setpoint parallel to a wall is not
//! limited by it, and a vehicle that drifts toward it is only slowed where its setpoint
//! points (the README's failure analysis).

use crate::bins::{setpoint_bin, wrap_bin, ObstacleBins, BIN_COUNT, BIN_SIZE_DEG};
use crate::settings::VelocityClampSettings;

/// PX4's `math::trajectory::computeMaxSpeedFromDistance(jerk, accel, d, v_final)`: the
/// largest speed from which a jerk- and acceleration-limited stop ends at `v_final` within
/// `d` (a constant-acceleration stop with a jerk-ramp allowance): with `b = 4 a^2 / j` and
/// `c = -2 a d - v_final^2`, `v = (-b + sqrt(b^2 - 4 c)) / 2`, never below `v_final`.
pub fn max_speed_from_distance(jerk_mps3: f64, accel_mps2: f64, distance_m: f64, final_mps: f64) -> f64 {
    let b = 4.0 * accel_mps2 * accel_mps2 / jerk_mps3;
    let c = -2.0 * accel_mps2 * distance_m - final_mps * final_mps;
    let v = 0.5 * (-b + (b * b - 4.0 * c).sqrt());
    v.max(final_mps)
}

/// The velocity clamp with its parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct VelocityClamp {
    settings: VelocityClampSettings,
}

impl VelocityClamp {
    /// A clamp with `settings` (validate them first: [`VelocityClampSettings::validate`]).
    pub fn new(settings: &VelocityClampSettings) -> Self {
        VelocityClamp {
            settings: settings.clone(),
        }
    }

    /// The parameters.
    pub fn settings(&self) -> &VelocityClampSettings {
        &self.settings
    }

    /// Step 2: the bin (and its unit direction) the setpoint in bin `sp` is turned to.
    pub fn adapt_direction(&self, bins: &ObstacleBins, sp: usize, dir: [f64; 2]) -> (usize, [f64; 2]) {
        let cp_dist = self.settings.cp_dist_m;
        let guidance = (self.settings.cp_guide_ang_deg / BIN_SIZE_DEG).floor() as i64;
        let d = |i: i64| bins.distances_m[wrap_bin(i)];
        let mut best_cost = f64::INFINITY;
        let mut best = sp;
        for i in (sp as i64 - guidance)..=(sp as i64 + guidance) {
            let Some(here) = d(i) else { continue };
            let mean = (-1..=1).map(|j| d(i + j).unwrap_or(cp_dist)).sum::<f64>() / 3.0;
            let deviation = 0.5 * cp_dist * (i - sp as i64).abs() as f64;
            let cost = deviation - mean - here;
            if cost < best_cost {
                best_cost = cost;
                best = wrap_bin(i);
            }
        }
        if best == sp {
            (sp, dir)
        } else {
            (best, ObstacleBins::direction(best))
        }
    }

    /// The constrained setpoint [m/s, body x-y] for the desired `setpoint_mps`, the current
    /// velocity `velocity_mps` (both body frame) and the bins, `data_age_s` old. Finite for
    /// any input (a non-finite velocity counts as zero; a non-finite setpoint stops).
    pub fn constrain(
        &self,
        setpoint_mps: [f64; 2],
        velocity_mps: [f64; 2],
        bins: &ObstacleBins,
        data_age_s: f64,
    ) -> [f64; 2] {
        let s = &self.settings;
        let length = setpoint_mps[0].hypot(setpoint_mps[1]);
        if !length.is_finite() || !bins.has_data() {
            return [0.0, 0.0];
        }
        if length <= 0.001 {
            return setpoint_mps;
        }
        let v = if velocity_mps.iter().all(|x| x.is_finite()) {
            velocity_mps
        } else {
            [0.0, 0.0]
        };
        let age = if data_age_s.is_finite() {
            data_age_s.max(0.0)
        } else {
            0.0
        };
        let dir0 = [setpoint_mps[0] / length, setpoint_mps[1] / length];
        let sp0 = setpoint_bin(dir0[1].atan2(dir0[0]));
        let (sp, dir) = self.adapt_direction(bins, sp0, dir0);
        let keep = bins.min_distance_m.max(s.cp_dist_m);
        let mut vel_max = length;
        for i in 0..BIN_COUNT {
            let bin = ObstacleBins::direction(i);
            match bins.distances_m[i] {
                Some(d) if d > bins.min_distance_m => {
                    let facing = dir[0] * bin[0] + dir[1] * bin[1];
                    if facing <= 0.0 {
                        continue;
                    }
                    let v_par = (v[0] * bin[0] + v[1] * bin[1]).max(0.0);
                    let mut delay_m = v_par * s.cp_delay_s;
                    if d < bins.max_distance_m {
                        delay_m += v_par * age;
                    }
                    let stop_m = (d - keep - delay_m).max(0.0);
                    let by_position = s.xy_p_per_s * stop_m;
                    let smooth = max_speed_from_distance(s.jerk_max_mps3, s.acc_hor_mps2, stop_m, 0.0);
                    if facing > 0.01 {
                        let limit = by_position.min(smooth) / facing;
                        if limit >= 0.0 {
                            vel_max = vel_max.min(limit);
                        }
                    }
                }
                Some(_) => {}
                None if i == sp && !s.cp_go_no_data => vel_max = 0.0,
                None => {}
            }
        }
        let out = [dir[0] * vel_max, dir[1] * vel_max];
        if out.iter().all(|x| x.is_finite()) {
            out
        } else {
            [0.0, 0.0]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn px4_stopping_speed_formula() {
        // No distance: nothing but the final speed.
        assert_eq!(max_speed_from_distance(8.0, 3.0, 0.0, 0.0), 0.0);
        // b = 4.5, c = -6: v = (-4.5 + sqrt(20.25 + 24)) / 2.
        let v = max_speed_from_distance(8.0, 3.0, 1.0, 0.0);
        assert!((v - 0.5 * (-4.5 + 44.25f64.sqrt())).abs() < 1e-12);
        assert!(max_speed_from_distance(8.0, 3.0, 2.0, 0.0) > v);
    }
}
