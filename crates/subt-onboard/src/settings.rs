//! `[onboard]`: the settings of a real flight around `Navigator::step`
//! (`crates/subt-core/src/navigator.rs`): rates, per-sensor timeouts, validity limits,
//! thrust normalization and the mission's references.

use serde::{Deserialize, Serialize};
use subt_core::validate::{check_non_negative, check_positive, check_probability, ConfigError};

/// Where the velocity part of the state estimate `[z, vx, vy, vz, phi, theta]` comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum VelocitySource {
    /// The flight controller's estimate (MAVLink LOCAL_POSITION_NED, ROS odometry).
    Autopilot,
    /// The navigator's own EKF on IMU + optical flow + downward range
    /// (`crates/subt-core/src/estimator/`).
    Ekf,
}

/// Settings of the onboard adapter core (`[onboard]` of the settings file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OnboardSettings {
    /// Control rate [Hz]: one `Navigator::step` and one attitude setpoint per period
    /// (the paper's `Ts = 0.05 s` is 20 Hz).
    pub control_rate_hz: f64,
    /// Normalized thrust that holds a hover (PX4 `MPC_THR_HOVER`, ArduCopter
    /// `MOT_THST_HOVER`): thrust = `T / g * hover_throttle`, clamped to 0..1.
    pub hover_throttle: f64,
    /// Altitude reference `z_r` of take-off and cruise [m] (paper: 1.0).
    pub altitude_m: f64,
    /// Forward velocity reference `vx_r` of the cruise [m/s] (paper: 0.5).
    pub velocity_mps: f64,
    /// Take-off ends when the altitude is within this of `z_r` [m].
    pub takeoff_tolerance_m: f64,
    /// Yaw rate of the turn of a `return` [rad/s] (positive: to the left, CCW).
    pub turn_rate_rps: f64,
    /// Angle of the turn of a `return` [deg].
    pub turn_angle_deg: f64,
    /// Descent rate of the altitude reference while landing [m/s].
    pub land_descent_rate_mps: f64,
    /// Below this altitude a landing counts as done [m].
    pub landed_altitude_m: f64,
    /// Velocity estimate: `autopilot` or `ekf`.
    pub velocity_source: VelocitySource,
    /// The 2D scan is stale after this [s].
    pub scan_timeout_s: f64,
    /// Attitude (roll, pitch, yaw, rates) is stale after this [s].
    pub attitude_timeout_s: f64,
    /// The velocity estimate (autopilot source) is stale after this [s].
    pub velocity_timeout_s: f64,
    /// The downward range (altitude) is stale after this [s].
    pub range_down_timeout_s: f64,
    /// The upward range (`z+`) is stale after this [s]; a stale one is left out (the
    /// navigator holds, then frees, the sector) rather than braking.
    pub range_up_timeout_s: f64,
    /// The IMU (ekf source) is stale after this [s].
    pub imu_timeout_s: f64,
    /// The optical flow (ekf source) is stale after this [s].
    pub flow_timeout_s: f64,
    /// Once the flow is stale (ekf source: a dark floor, a dropout), the NMPC keeps flying on
    /// the EKF's IMU-propagated velocity with zero velocity references (it brakes under its
    /// collision constraints) for this long [s]; then the level hover. 0: hover at once.
    pub flow_dead_reckon_s: f64,
    /// A scan with fewer beams is rejected.
    pub min_scan_beams: usize,
    /// The 3D lidar's point cloud is stale after this [s].
    pub cloud_timeout_s: f64,
    /// Most points of one cloud (the buffer made on the first cloud; a larger cloud is
    /// rejected). Default 65536: a 32 x 2048 unit (Ouster OS0-32 in 2048 x 10 mode).
    pub cloud_max_points: usize,
    /// Whether the flight needs the cloud: a stale cloud then brakes like a stale scan
    /// (velocity references zero). Default `false`: a stale cloud is left out (the
    /// navigator holds its planes, then falls back to the scan's walls).
    pub cloud_required: bool,
    /// An attitude with `|roll|` or `|pitch|` above this is rejected [rad].
    pub max_tilt_rad: f64,
    /// A velocity with a component above this is rejected [m/s].
    pub max_speed_mps: f64,
    /// Standard deviation of an optical-flow velocity for the EKF [m/s].
    pub flow_std_mps: f64,
}

impl Default for OnboardSettings {
    fn default() -> Self {
        OnboardSettings {
            control_rate_hz: 20.0,
            hover_throttle: 0.5,
            altitude_m: 1.0,
            velocity_mps: 0.5,
            takeoff_tolerance_m: 0.1,
            turn_rate_rps: 0.5,
            turn_angle_deg: 180.0,
            land_descent_rate_mps: 0.3,
            landed_altitude_m: 0.15,
            velocity_source: VelocitySource::Autopilot,
            scan_timeout_s: 0.5,
            attitude_timeout_s: 0.2,
            velocity_timeout_s: 0.3,
            range_down_timeout_s: 0.3,
            range_up_timeout_s: 0.5,
            imu_timeout_s: 0.1,
            flow_timeout_s: 0.3,
            flow_dead_reckon_s: 2.0,
            min_scan_beams: 8,
            cloud_timeout_s: 0.5,
            cloud_max_points: 65536,
            cloud_required: false,
            max_tilt_rad: 1.0,
            max_speed_mps: 10.0,
            flow_std_mps: 0.05,
        }
    }
}

impl OnboardSettings {
    /// Parses an `[onboard]` table's TOML text (missing keys keep the defaults) and validates it.
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        let s: OnboardSettings =
            toml::from_str(text).map_err(|e| ConfigError::Parse(format!("[onboard]: {e}")))?;
        s.validate()?;
        Ok(s)
    }

    /// The control period [s].
    pub fn control_period_s(&self) -> f64 {
        1.0 / self.control_rate_hz
    }

    /// Checks every field; errors name it as `onboard.<field>`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_positive("onboard.control_rate_hz", self.control_rate_hz)?;
        if self.control_rate_hz > 1000.0 {
            return Err(ConfigError::bad(
                "onboard.control_rate_hz",
                format!("must be <= 1000, got {}", self.control_rate_hz),
            ));
        }
        check_probability("onboard.hover_throttle", self.hover_throttle)?;
        check_positive("onboard.hover_throttle", self.hover_throttle)?;
        check_positive("onboard.altitude_m", self.altitude_m)?;
        check_non_negative("onboard.velocity_mps", self.velocity_mps)?;
        check_positive("onboard.takeoff_tolerance_m", self.takeoff_tolerance_m)?;
        if !(self.turn_rate_rps.is_finite() && self.turn_rate_rps != 0.0) {
            return Err(ConfigError::bad(
                "onboard.turn_rate_rps",
                format!("must be finite and non-zero, got {}", self.turn_rate_rps),
            ));
        }
        check_positive("onboard.turn_angle_deg", self.turn_angle_deg)?;
        check_positive("onboard.land_descent_rate_mps", self.land_descent_rate_mps)?;
        check_non_negative("onboard.landed_altitude_m", self.landed_altitude_m)?;
        check_non_negative("onboard.flow_dead_reckon_s", self.flow_dead_reckon_s)?;
        for (field, v) in [
            ("onboard.scan_timeout_s", self.scan_timeout_s),
            ("onboard.attitude_timeout_s", self.attitude_timeout_s),
            ("onboard.velocity_timeout_s", self.velocity_timeout_s),
            ("onboard.range_down_timeout_s", self.range_down_timeout_s),
            ("onboard.range_up_timeout_s", self.range_up_timeout_s),
            ("onboard.imu_timeout_s", self.imu_timeout_s),
            ("onboard.flow_timeout_s", self.flow_timeout_s),
            ("onboard.cloud_timeout_s", self.cloud_timeout_s),
            ("onboard.max_tilt_rad", self.max_tilt_rad),
            ("onboard.max_speed_mps", self.max_speed_mps),
            ("onboard.flow_std_mps", self.flow_std_mps),
        ] {
            check_positive(field, v)?;
        }
        if self.min_scan_beams < 3 {
            return Err(ConfigError::bad(
                "onboard.min_scan_beams",
                format!("must be >= 3, got {}", self.min_scan_beams),
            ));
        }
        if !(1..=(1 << 22)).contains(&self.cloud_max_points) {
            return Err(ConfigError::bad(
                "onboard.cloud_max_points",
                format!("must be in 1..=4194304, got {}", self.cloud_max_points),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_errors_name_the_key() {
        OnboardSettings::default().validate().unwrap();
        let e = OnboardSettings::from_toml_str("hover_throttle = 1.5").unwrap_err();
        assert!(e.to_string().contains("onboard.hover_throttle"), "{e}");
        let e = OnboardSettings::from_toml_str("scan_timeout_s = 0.0").unwrap_err();
        assert!(e.to_string().contains("onboard.scan_timeout_s"), "{e}");
        let e = OnboardSettings::from_toml_str("cloud_max_points = 0").unwrap_err();
        assert!(e.to_string().contains("onboard.cloud_max_points"), "{e}");
        let e = OnboardSettings::from_toml_str("cloud_timeout_s = -1.0").unwrap_err();
        assert!(e.to_string().contains("onboard.cloud_timeout_s"), "{e}");
        let e = OnboardSettings::from_toml_str("hover_trottle = 0.4").unwrap_err();
        assert!(e.to_string().contains("hover_trottle"), "{e}");
        let s = OnboardSettings::from_toml_str("velocity_source = \"ekf\"\nhover_throttle = 0.35").unwrap();
        assert_eq!(s.velocity_source, VelocitySource::Ekf);
        assert_eq!(s.hover_throttle, 0.35);
    }
}
