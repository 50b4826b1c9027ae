//! Thrust-effectiveness estimate (cf. PX4's `mc_hover_thrust_estimator`, ArduCopter's
//! `MOT_THST_HOVER` learning): the OCP's model says a mass-normalized thrust `T` gives the
//! vertical acceleration `T cos(phi) cos(theta) - g - A_z v_z` (spec "Dynamics"); a real
//! vehicle (battery sag, payload, a mis-set hover thrust) gives `k T cos cos - g - A_z v_z`
//! with an unknown `k`. The navigator's altitude reference shaping (`z_r + b`) absorbs a few
//! per cent of `k - 1`; beyond that the vehicle settles far from `z_r` (15 % flies the S-tunnel
//! at 2.2 m instead of 1 m, against its roof: measured with `plant.thrust_mismatch = 1.15`).
//!
//! The accelerometer measures it directly: along body z its specific force is the thrust
//! acceleration `k T` (plus a small drag term). Each step the estimate `k_hat` takes the
//! observed `k_obs = (mean f_z - b_z) / T_sent` (the IMU samples since the previous step, less
//! the EKF's accel-z bias, over the thrust sent then) through a first-order filter of time
//! constant `navigator.thrust_scale_time_constant_s` (0 = off), only while airborne
//! (`z >= navigator.thrust_scale_min_altitude_m`: on the floor the ground carries the
//! weight). No differentiation of the estimate: a step in the floor under the range finder
//! does not reach it. The OCP keeps its model (`k = 1`, exactly as specified); the command
//! sent is `T_ocp / s` with `s = 1 + dead(k_hat - 1)`, where `dead` leaves out
//! `navigator.thrust_scale_deadband` (small errors stay with the altitude integrator, which
//! is tested to +-5 %: a vehicle with no mismatch flies bitwise as before), clamped to
//! `[1 - max, 1 + max]` (`navigator.thrust_scale_max_error`).

use crate::navigator_settings::NavigatorSettings;

/// Thrust below which a step is not used [m/s^2] (a near-zero command says nothing of `k`).
const MIN_THRUST_MPS2: f64 = 1.0;

/// The estimate, and the IMU's body-z specific force since the last step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct ThrustScale {
    /// `k_hat`, the plant's acceleration per unit of commanded thrust.
    k_hat: f64,
    /// Sum of the finite `f_z` samples since the last step [m/s^2], and their count.
    fz_sum_mps2: f64,
    fz_count: u32,
}

impl ThrustScale {
    pub(super) const fn new() -> Self {
        ThrustScale {
            k_hat: 1.0,
            fz_sum_mps2: 0.0,
            fz_count: 0,
        }
    }

    /// One IMU sample's body-z specific force `f_z` [m/s^2] (reads `+g` at hover).
    pub(super) fn on_imu(&mut self, fz_mps2: f64) {
        if fz_mps2.is_finite() {
            self.fz_sum_mps2 += fz_mps2;
            self.fz_count += 1;
        }
    }

    /// The current estimate `k_hat`.
    pub(super) fn estimate(&self) -> f64 {
        self.k_hat
    }

    /// Updates `k_hat` from the IMU samples since the last step and the thrust sent at the
    /// last step `thrust_sent_mps2`, at altitude `z_m`, with the EKF's accel-z bias
    /// `bias_z_mps2`, `dt_s` after the last step; then starts the next step's sum.
    pub(super) fn update(
        &mut self,
        nav: &NavigatorSettings,
        z_m: f64,
        bias_z_mps2: f64,
        thrust_sent_mps2: f64,
        dt_s: f64,
    ) {
        let (sum, n) = (self.fz_sum_mps2, self.fz_count);
        self.fz_sum_mps2 = 0.0;
        self.fz_count = 0;
        let tau = nav.thrust_scale_time_constant_s;
        let usable = tau > 0.0
            && n > 0
            && z_m.is_finite()
            && z_m >= nav.thrust_scale_min_altitude_m
            && bias_z_mps2.is_finite()
            && thrust_sent_mps2.is_finite()
            && thrust_sent_mps2 >= MIN_THRUST_MPS2
            && dt_s.is_finite()
            && dt_s > 0.0;
        if !usable {
            return;
        }
        let k_obs = (sum / f64::from(n) - bias_z_mps2) / thrust_sent_mps2;
        // an observation far outside the allowed range is a bump, not the vehicle
        if k_obs.is_finite() && (k_obs - 1.0).abs() <= 2.0 * nav.thrust_scale_max_error {
            self.k_hat += (dt_s / tau).min(1.0) * (k_obs - self.k_hat);
        }
    }

    /// The factor `s` the OCP's thrust is divided by: `1 + dead(k_hat - 1)`, clamped.
    pub(super) fn divisor(&self, nav: &NavigatorSettings) -> f64 {
        if nav.thrust_scale_time_constant_s <= 0.0 {
            return 1.0;
        }
        let e = self.k_hat - 1.0;
        let excess = (e.abs() - nav.thrust_scale_deadband).max(0.0).copysign(e);
        let max = nav.thrust_scale_max_error;
        1.0 + excess.clamp(-max, max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: f64 = 9.8;

    /// Hovers with a plant whose thrust is `k_true` times the command: the accelerometer
    /// reads `k_true T_sent` (4 IMU samples per step).
    fn hover(k_true: f64, steps: usize) -> ThrustScale {
        let nav = NavigatorSettings::default();
        let mut ts = ThrustScale::new();
        let mut t_sent = G;
        for _ in 0..steps {
            for _ in 0..4 {
                ts.on_imu(k_true * t_sent);
            }
            ts.update(&nav, 1.0, 0.0, t_sent, 0.05);
            t_sent = G / ts.divisor(&nav);
        }
        ts
    }

    #[test]
    fn a_fifteen_per_cent_mismatch_is_learned() {
        let ts = hover(1.15, 200);
        assert!((ts.estimate() - 1.15).abs() < 1e-3, "k_hat {}", ts.estimate());
        let d = ts.divisor(&NavigatorSettings::default());
        // the deadband stays with the altitude integrator
        let want = 1.15 - NavigatorSettings::default().thrust_scale_deadband;
        assert!((d - want).abs() < 1e-3, "divisor {d}");
        assert!((hover(0.8, 200).estimate() - 0.8).abs() < 1e-3);
    }

    #[test]
    fn no_mismatch_leaves_the_thrust_as_the_ocp_wants_it() {
        let ts = hover(1.0, 200);
        assert_eq!(ts.divisor(&NavigatorSettings::default()), 1.0);
        assert!((ts.estimate() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn the_bias_is_taken_out() {
        let nav = NavigatorSettings::default();
        let mut ts = ThrustScale::new();
        for _ in 0..200 {
            ts.on_imu(G + 0.5);
            ts.update(&nav, 1.0, 0.5, G, 0.05);
        }
        assert!((ts.estimate() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn off_means_off_and_the_divisor_is_bounded() {
        let mut nav = NavigatorSettings::default();
        let mut ts = ThrustScale::new();
        ts.k_hat = 3.0;
        assert_eq!(ts.divisor(&nav), 1.0 + nav.thrust_scale_max_error);
        ts.k_hat = -1.0;
        assert_eq!(ts.divisor(&nav), 1.0 - nav.thrust_scale_max_error);
        nav.thrust_scale_time_constant_s = 0.0;
        assert_eq!(ts.divisor(&nav), 1.0);
    }

    /// One step of the filter: `k += min(dt / tau, 1) (k_obs - k)`, with the observation
    /// `k_obs = (mean f_z - bias) / T_sent`, here 1.1.
    #[test]
    fn one_update_moves_the_estimate_by_dt_over_tau() {
        for (tau_s, dt_s, gain) in [(2.0, 0.05, 0.025), (0.5, 0.05, 0.1), (0.02, 0.05, 1.0)] {
            let nav = NavigatorSettings {
                thrust_scale_time_constant_s: tau_s,
                ..NavigatorSettings::default()
            };
            let mut ts = ThrustScale::new();
            for _ in 0..4 {
                ts.on_imu(1.1 * G + 0.2);
            }
            ts.update(&nav, 1.0, 0.2, G, dt_s);
            let want = 1.0 + gain * 0.1;
            assert!(
                (ts.estimate() - want).abs() < 1e-12,
                "tau {tau_s}: {} != {want}",
                ts.estimate()
            );
        }
    }

    /// Each condition of a usable observation alone keeps the estimate, with an observation
    /// (1.1) that would otherwise be taken: no filter (`tau = 0`), no IMU sample, below
    /// `thrust_scale_min_altitude_m` (the floor carries the weight), a non-finite altitude,
    /// bias, thrust or step, a thrust below `MIN_THRUST_MPS2`, a step of 0 or below.
    #[test]
    fn each_condition_alone_keeps_the_estimate() {
        let nav = NavigatorSettings::default();
        let nan = f64::NAN;
        // (tau, IMU samples, z, bias, thrust sent, dt)
        let cases = [
            (0.0, 4, 1.0, 0.0, G, 0.05),
            (1.0, 0, 1.0, 0.0, G, 0.05),
            (1.0, 4, 0.1, 0.0, G, 0.05),
            (1.0, 4, nan, 0.0, G, 0.05),
            (1.0, 4, 1.0, nan, G, 0.05),
            (1.0, 4, 1.0, 0.0, nan, 0.05),
            (1.0, 4, 1.0, 0.0, 0.9 * MIN_THRUST_MPS2, 0.05),
            (1.0, 4, 1.0, 0.0, G, nan),
            (1.0, 4, 1.0, 0.0, G, -0.05),
            (1.0, 4, 1.0, 0.0, G, 0.0),
        ];
        for (i, (tau_s, samples, z_m, bias, thrust, dt_s)) in cases.into_iter().enumerate() {
            let nav = NavigatorSettings {
                thrust_scale_time_constant_s: tau_s,
                ..nav.clone()
            };
            let mut ts = ThrustScale::new();
            for _ in 0..samples {
                ts.on_imu(1.1 * if thrust.is_finite() { thrust } else { G });
            }
            ts.update(&nav, z_m, bias, thrust, dt_s);
            assert_eq!(ts.estimate(), 1.0, "case {i}");
        }
        // and the same observation with every condition met is taken
        let mut ts = ThrustScale::new();
        for _ in 0..4 {
            ts.on_imu(1.1 * G);
        }
        ts.update(&nav, 1.0, 0.0, G, 0.05);
        assert!(ts.estimate() > 1.0);
    }

    #[test]
    fn on_the_floor_and_with_bad_numbers_nothing_is_learned() {
        let nav = NavigatorSettings::default();
        let mut ts = ThrustScale::new();
        for i in 0..100 {
            // sitting on the floor: the ground carries the weight, whatever the thrust
            ts.on_imu(G);
            ts.update(&nav, 0.05, 0.0, 5.0, 0.05);
            let bad = [f64::NAN, f64::INFINITY][i % 2];
            ts.on_imu(bad);
            ts.update(&nav, 1.0, 0.0, G, 0.05);
            ts.on_imu(G);
            ts.update(&nav, bad, 0.0, G, 0.05);
            ts.on_imu(G);
            ts.update(&nav, 1.0, 0.0, bad, 0.05);
            // a bump far outside the allowed range
            ts.on_imu(3.0 * G);
            ts.update(&nav, 1.0, 0.0, G, 0.05);
        }
        assert_eq!(ts.estimate(), 1.0);
    }
}
