//! Settings of the EKF: process noise, measurement noise, gates, initial covariance, limits.
//!
//! Every field has its symbol, unit and default in its doc line; `Default` is a small
//! multirotor with a MEMS IMU at 100-200 Hz, a downward optical-flow sensor and a downward
//! single-beam lidar. Noise densities are continuous-time (per square-root hertz), so the
//! filter's tuning does not change with the IMU rate.

use serde::{Deserialize, Serialize};

use crate::settings_doc::{key, Allowed, KeyDoc, ANY_COUNT, NON_NEGATIVE, POSITIVE};
use crate::validate::{check_bounds, check_positive, ConfigError};

/// The frame in which [`crate::estimator::Ekf::update_flow`] receives its velocity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum FlowFrame {
    /// The camera's own axes: `[vx, vy]` of the body frame (x forward, y left, tilted with
    /// roll and pitch). What a downward flow sensor with gyro compensation reports. The
    /// filter maps its yaw-aligned state through `R(phi, theta)^T`.
    #[default]
    Body,
    /// The yaw-aligned (heading) frame: horizontal velocity, already de-rotated by roll and
    /// pitch (e.g. a simulator that gives the NMPC's `vx, vy` directly).
    Heading,
}

/// EKF settings (`[estimator]` in the config file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EstimatorSettings {
    /// Gyro white-noise density `sigma_g` [rad/s/sqrt(Hz)] (drives roll and pitch).
    /// Default 0.002.
    pub gyro_noise_rps_per_sqrt_hz: f64,
    /// Accelerometer white-noise density `sigma_a` [m/s^2/sqrt(Hz)], also covers vibration
    /// and model error (drives the velocities). Default 0.1.
    pub accel_noise_mps2_per_sqrt_hz: f64,
    /// Gyro bias random walk `sigma_bg` [rad/s/sqrt(s)] of the roll and pitch rate biases
    /// `b_p, b_q`. Default 1e-4.
    pub gyro_bias_walk_rps_per_sqrt_s: f64,
    /// Accelerometer z bias random walk `sigma_ba` [m/s^2/sqrt(s)] of `b_az`. Default 1e-3.
    pub accel_bias_walk_mps2_per_sqrt_s: f64,

    /// Lower bound on the flow standard deviation [m/s]: a smaller `std_mps` passed to
    /// `update_flow` is raised to it. Default 0.02.
    pub flow_std_min_mps: f64,
    /// Flow standard deviation at zero height `sigma_f0` [m/s], for
    /// [`crate::estimator::Ekf::default_flow_std_mps`]: `sigma_f = sigma_f0 + k_f z`.
    /// Default 0.05.
    pub flow_std_mps: f64,
    /// Growth of the flow standard deviation with height `k_f` [(m/s)/m]. Default 0.05.
    pub flow_std_per_m: f64,
    /// Frame of the flow velocity handed to `update_flow`. Default `body`.
    pub flow_frame: FlowFrame,
    /// Chi-square gate of the 2-dof flow innovation `y^T S^-1 y` [-]. Default 13.8 (99.9 %).
    pub flow_gate_chi2: f64,
    /// After this many consecutive gated flow readings the velocity estimate is taken to be
    /// lost (an IMU outage, a missed impact): `vx, vy` are re-initialized to the measurement.
    /// 0 never does. Default 25 (0.5 s at 50 Hz).
    pub flow_reinit_after_gated: u32,

    /// Standard deviation of the downward range `sigma_r` \[m\]. Default 0.03.
    pub range_std_m: f64,
    /// Shortest valid range \[m\]; shorter readings are refused. Default 0.02.
    pub range_min_m: f64,
    /// Longest valid range \[m\]; longer readings (and `inf`, "no return") are refused.
    /// Default 40.
    pub range_max_m: f64,
    /// Largest tilt `acos(cos(phi) cos(theta))` \[rad\] at which the range is used. Default 0.7.
    pub range_max_tilt_rad: f64,
    /// Chi-square gate of the 1-dof range innovation [-]. Default 10.8 (99.9 %).
    pub range_gate_chi2: f64,
    /// After this many consecutive gated ranges the floor is taken to have really moved (a
    /// step or a rock pile): `z` is re-initialized to the measured altitude. 0 never does.
    /// Default 50 (1 s at 50 Hz).
    pub range_reinit_after_gated: u32,

    /// Initial standard deviation of `z` \[m\]. Default 1.0.
    pub init_std_z_m: f64,
    /// Initial standard deviation of each velocity [m/s]. Default 0.5.
    pub init_std_velocity_mps: f64,
    /// Initial standard deviation of roll and pitch \[rad\]. Default 0.2.
    pub init_std_tilt_rad: f64,
    /// Initial standard deviation of the gyro biases `b_p, b_q` [rad/s]. Default 0.02.
    pub init_std_gyro_bias_rps: f64,
    /// Initial standard deviation of the accelerometer z bias `b_az` [m/s^2]. Default 0.3.
    pub init_std_accel_bias_mps2: f64,

    /// Longest accepted prediction step \[s\]; longer (or `<= 0`) is refused. Default 0.1.
    pub max_dt_s: f64,
    /// Largest plausible gyro rate per axis [rad/s]; above is refused. Default 35 (2000 deg/s).
    pub gyro_max_rps: f64,
    /// Largest plausible specific force per axis [m/s^2]; above is refused. Default 160 (16 g).
    pub accel_max_mps2: f64,
    /// A roll or pitch estimate beyond this \[rad\] counts as divergence (reset). Default 1.2.
    pub diverged_tilt_rad: f64,
    /// A velocity estimate beyond this per axis [m/s] counts as divergence (reset). Default 50.
    pub diverged_speed_mps: f64,
}

impl Default for EstimatorSettings {
    fn default() -> Self {
        EstimatorSettings {
            gyro_noise_rps_per_sqrt_hz: 0.002,
            accel_noise_mps2_per_sqrt_hz: 0.1,
            gyro_bias_walk_rps_per_sqrt_s: 1e-4,
            accel_bias_walk_mps2_per_sqrt_s: 1e-3,
            flow_std_min_mps: 0.02,
            flow_std_mps: 0.05,
            flow_std_per_m: 0.05,
            flow_frame: FlowFrame::Body,
            flow_gate_chi2: 13.8,
            flow_reinit_after_gated: 25,
            range_std_m: 0.03,
            range_min_m: 0.02,
            range_max_m: 40.0,
            range_max_tilt_rad: 0.7,
            range_gate_chi2: 10.8,
            range_reinit_after_gated: 50,
            init_std_z_m: 1.0,
            init_std_velocity_mps: 0.5,
            init_std_tilt_rad: 0.2,
            init_std_gyro_bias_rps: 0.02,
            init_std_accel_bias_mps2: 0.3,
            max_dt_s: 0.1,
            gyro_max_rps: 35.0,
            accel_max_mps2: 160.0,
            diverged_tilt_rad: 1.2,
            diverged_speed_mps: 50.0,
        }
    }
}

impl EstimatorSettings {
    /// Key table of `[estimator]` (see [`crate::settings_doc`]).
    #[rustfmt::skip]
    pub const KEY_DOCS: &'static [KeyDoc] = &[
        key("gyro_noise_rps_per_sqrt_hz", "rad/s/sqrt(Hz)", POSITIVE, "Gyro white-noise density `sigma_g` (drives roll and pitch)"),
        key("accel_noise_mps2_per_sqrt_hz", "m/s^2/sqrt(Hz)", POSITIVE, "Accelerometer white-noise density `sigma_a` (drives the velocities)"),
        key("gyro_bias_walk_rps_per_sqrt_s", "rad/s/sqrt(s)", POSITIVE, "Random walk `sigma_bg` of the roll and pitch rate biases"),
        key("accel_bias_walk_mps2_per_sqrt_s", "m/s^2/sqrt(s)", POSITIVE, "Random walk `sigma_ba` of the accelerometer z bias"),
        key("flow_std_min_mps", "m/s", POSITIVE, "Floor of the optical-flow standard deviation"),
        key("flow_std_mps", "m/s", POSITIVE, "Flow standard deviation at zero height `sigma_f0` (`sigma_f = sigma_f0 + k_f z`)"),
        key("flow_std_per_m", "(m/s)/m", NON_NEGATIVE, "Growth `k_f` of the flow standard deviation with height"),
        key("flow_frame", "-", Allowed::OneOf(&["body", "heading"]), "Frame of the flow velocity: the camera's body axes or the yaw-aligned frame"),
        key("flow_gate_chi2", "-", POSITIVE, "Chi-square gate of the 2-dof flow innovation"),
        key("flow_reinit_after_gated", "-", ANY_COUNT, "Consecutive gated flow readings after which `vx, vy` are re-initialized; 0 = never"),
        key("range_std_m", "m", POSITIVE, "Standard deviation `sigma_r` of the downward range"),
        key("range_min_m", "m", POSITIVE, "Shortest valid downward range"),
        key("range_max_m", "m", Allowed::Rule("> `estimator.range_min_m`"), "Longest valid downward range (`inf` = no return is refused)"),
        key("range_max_tilt_rad", "rad", Allowed::open(0.0, std::f64::consts::FRAC_PI_2), "Largest tilt at which the downward range is used"),
        key("range_gate_chi2", "-", POSITIVE, "Chi-square gate of the 1-dof range innovation"),
        key("range_reinit_after_gated", "-", ANY_COUNT, "Consecutive gated ranges after which `z` is re-initialized; 0 = never"),
        key("init_std_z_m", "m", POSITIVE, "Initial standard deviation of `z`"),
        key("init_std_velocity_mps", "m/s", POSITIVE, "Initial standard deviation of each velocity"),
        key("init_std_tilt_rad", "rad", POSITIVE, "Initial standard deviation of roll and pitch"),
        key("init_std_gyro_bias_rps", "rad/s", POSITIVE, "Initial standard deviation of the gyro biases"),
        key("init_std_accel_bias_mps2", "m/s^2", POSITIVE, "Initial standard deviation of the accelerometer z bias"),
        key("max_dt_s", "s", POSITIVE, "Longest accepted prediction step"),
        key("gyro_max_rps", "rad/s", POSITIVE, "Largest plausible gyro rate per axis"),
        key("accel_max_mps2", "m/s^2", POSITIVE, "Largest plausible specific force per axis"),
        key("diverged_tilt_rad", "rad", Allowed::open(0.0, std::f64::consts::FRAC_PI_2), "Roll or pitch estimate beyond which the filter counts as diverged (reset)"),
        key("diverged_speed_mps", "m/s", POSITIVE, "Velocity estimate per axis beyond which the filter counts as diverged (reset)"),
    ];

    /// Checks every field; names the first bad one (`estimator.range_std_m`, ...).
    pub fn validate(&self) -> Result<(), ConfigError> {
        let positive = [
            (
                "estimator.gyro_noise_rps_per_sqrt_hz",
                self.gyro_noise_rps_per_sqrt_hz,
            ),
            (
                "estimator.accel_noise_mps2_per_sqrt_hz",
                self.accel_noise_mps2_per_sqrt_hz,
            ),
            (
                "estimator.gyro_bias_walk_rps_per_sqrt_s",
                self.gyro_bias_walk_rps_per_sqrt_s,
            ),
            (
                "estimator.accel_bias_walk_mps2_per_sqrt_s",
                self.accel_bias_walk_mps2_per_sqrt_s,
            ),
            ("estimator.flow_std_min_mps", self.flow_std_min_mps),
            ("estimator.flow_std_mps", self.flow_std_mps),
            ("estimator.flow_gate_chi2", self.flow_gate_chi2),
            ("estimator.range_std_m", self.range_std_m),
            ("estimator.range_min_m", self.range_min_m),
            ("estimator.range_gate_chi2", self.range_gate_chi2),
            ("estimator.init_std_z_m", self.init_std_z_m),
            ("estimator.init_std_velocity_mps", self.init_std_velocity_mps),
            ("estimator.init_std_tilt_rad", self.init_std_tilt_rad),
            ("estimator.init_std_gyro_bias_rps", self.init_std_gyro_bias_rps),
            (
                "estimator.init_std_accel_bias_mps2",
                self.init_std_accel_bias_mps2,
            ),
            ("estimator.max_dt_s", self.max_dt_s),
            ("estimator.gyro_max_rps", self.gyro_max_rps),
            ("estimator.accel_max_mps2", self.accel_max_mps2),
            ("estimator.diverged_speed_mps", self.diverged_speed_mps),
        ];
        for (field, value) in positive {
            check_positive(field, value)?;
        }
        if !(self.flow_std_per_m.is_finite() && self.flow_std_per_m >= 0.0) {
            return Err(ConfigError::bad(
                "estimator.flow_std_per_m",
                format!("must be finite and >= 0, got {}", self.flow_std_per_m),
            ));
        }
        check_bounds(
            "estimator.range_min_m",
            self.range_min_m,
            "estimator.range_max_m",
            self.range_max_m,
        )?;
        if self.range_max_m <= self.range_min_m {
            return Err(ConfigError::bad(
                "estimator.range_max_m",
                format!("must exceed `estimator.range_min_m` = {}", self.range_min_m),
            ));
        }
        let half_pi = std::f64::consts::FRAC_PI_2;
        for (field, value) in [
            ("estimator.range_max_tilt_rad", self.range_max_tilt_rad),
            ("estimator.diverged_tilt_rad", self.diverged_tilt_rad),
        ] {
            if !(value.is_finite() && value > 0.0 && value < half_pi) {
                return Err(ConfigError::bad(
                    field,
                    format!("must be in (0, pi/2) rad, got {value}"),
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        EstimatorSettings::default().validate().unwrap();
    }

    #[test]
    fn toml_section_parses_with_defaults_and_names_unknown_keys() {
        let s: EstimatorSettings = toml::from_str("flow_frame = \"heading\"\nrange_std_m = 0.05\n").unwrap();
        assert_eq!(s.flow_frame, FlowFrame::Heading);
        assert_eq!(s.range_std_m, 0.05);
        assert_eq!(s.range_gate_chi2, EstimatorSettings::default().range_gate_chi2);
        let err = toml::from_str::<EstimatorSettings>("range_stdd_m = 0.05\n").unwrap_err();
        assert!(err.to_string().contains("range_stdd_m"), "{err}");
        let back: EstimatorSettings = toml::from_str(&toml::to_string(&s).unwrap()).unwrap();
        assert_eq!(back, s);
    }

    #[test]
    fn bad_fields_are_named() {
        let s = EstimatorSettings {
            range_std_m: -1.0,
            ..Default::default()
        };
        assert!(s
            .validate()
            .unwrap_err()
            .to_string()
            .contains("estimator.range_std_m"));
        let s = EstimatorSettings {
            range_max_m: 0.01,
            ..Default::default()
        };
        assert!(s
            .validate()
            .unwrap_err()
            .to_string()
            .contains("estimator.range_max_m"));
        let s = EstimatorSettings {
            diverged_tilt_rad: 2.0,
            ..Default::default()
        };
        assert!(s
            .validate()
            .unwrap_err()
            .to_string()
            .contains("estimator.diverged_tilt_rad"));
        let s = EstimatorSettings {
            max_dt_s: f64::NAN,
            ..Default::default()
        };
        assert!(s
            .validate()
            .unwrap_err()
            .to_string()
            .contains("estimator.max_dt_s"));
    }
}
