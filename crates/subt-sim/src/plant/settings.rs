//! The plant's settings (`[plant]`): the attitude loop, thrust map, drag, wind and
//! integrator, with their defaults and checks (errors name the field as `plant.<field>`).

use serde::{Deserialize, Serialize};
use subt_core::validate::{check_finite, check_non_negative, check_positive};

use crate::error::SimError;

/// Order of the roll/pitch response.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AttitudeResponse {
    /// `phi' = (K phi_d - phi) / tau` (the NMPC's own form, with the plant's numbers).
    #[default]
    FirstOrder,
    /// `phi'' = wn^2 (K phi_d - phi) - 2 zeta wn phi'`.
    SecondOrder,
}

/// The attitude loop of the flight controller (`[plant.attitude]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AttitudeLoopSettings {
    /// First- or second-order roll/pitch response.
    pub response: AttitudeResponse,
    /// Roll time constant (first order), s. Default 0.5 (the paper's `tau_phi`).
    pub roll_time_constant_s: f64,
    /// Pitch time constant (first order), s. Default 0.5 (the paper's `tau_theta`).
    pub pitch_time_constant_s: f64,
    /// Natural frequency of the second-order response, rad/s. Default 4.
    pub natural_frequency_rps: f64,
    /// Damping ratio of the second-order response. Default 0.8.
    pub damping_ratio: f64,
    /// Steady-state roll per commanded roll (`K_phi`). Default 1.
    pub roll_gain: f64,
    /// Steady-state pitch per commanded pitch (`K_theta`). Default 1.
    pub pitch_gain: f64,
    /// Largest roll or pitch (commands are clamped to it), degrees. Default 35.
    pub max_tilt_deg: f64,
    /// Largest roll or pitch rate, degrees/s. Default 200.
    pub max_tilt_rate_dps: f64,
    /// Yaw-rate time constant, s. Default 0.1.
    pub yaw_rate_time_constant_s: f64,
    /// Largest yaw rate (commands are clamped to it), degrees/s. Default 90.
    pub max_yaw_rate_dps: f64,
}

impl Default for AttitudeLoopSettings {
    fn default() -> Self {
        AttitudeLoopSettings {
            response: AttitudeResponse::FirstOrder,
            roll_time_constant_s: 0.5,
            pitch_time_constant_s: 0.5,
            natural_frequency_rps: 4.0,
            damping_ratio: 0.8,
            roll_gain: 1.0,
            pitch_gain: 1.0,
            max_tilt_deg: 35.0,
            max_tilt_rate_dps: 200.0,
            yaw_rate_time_constant_s: 0.1,
            max_yaw_rate_dps: 90.0,
        }
    }
}

/// Wind: a mean plus gusts (`[plant.wind]`); gusts are off by default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WindSettings {
    /// Mean wind, world frame, m/s. Default 0.
    pub mean_world_mps: [f64; 3],
    /// Standard deviation of the gusts per world axis, m/s. Default 0 (no gusts).
    pub gust_std_mps: f64,
    /// Correlation time of the gusts, s. Default 2.
    pub gust_time_constant_s: f64,
}

impl Default for WindSettings {
    fn default() -> Self {
        WindSettings {
            mean_world_mps: [0.0; 3],
            gust_std_mps: 0.0,
            gust_time_constant_s: 2.0,
        }
    }
}

/// How the plant is integrated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Integrator {
    /// Classic fourth-order Runge-Kutta.
    #[default]
    Rk4,
    /// Semi-implicit (symplectic) Euler: velocities first, then positions with the new ones.
    SemiImplicitEuler,
}

/// Smallest model-mismatch factor (`drag_mismatch`, `attitude_time_constant_mismatch`).
pub const MISMATCH_FACTOR_MIN: f64 = 0.5;

/// Largest model-mismatch factor.
pub const MISMATCH_FACTOR_MAX: f64 = 2.0;

/// The vehicle plant's settings (`[plant]`); model mismatch against the NMPC is set here
/// (`thrust_mismatch`, the drag coefficients, the attitude time constants and gains).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlantSettings {
    /// Integration rate, Hz (>= 200). Default 400.
    pub integration_rate_hz: f64,
    /// Integration scheme. Default RK4.
    pub integrator: Integrator,
    /// Gravity, m/s^2. Default 9.8 (the paper's `g`).
    pub gravity_mps2: f64,
    /// Radius of the body sphere used for collisions, m. Default 0.3.
    pub body_radius_m: f64,
    /// Height of the landing gear below the body sphere, m: resting on the ground, the body
    /// centre is `body_radius_m + landing_gear_m` above the floor, so a landed vehicle does
    /// not count as touching the mesh. Default 0.05.
    pub landing_gear_m: f64,
    /// Throttle (0..1) that hovers the nominal vehicle; the command map uses it. Default 0.5.
    pub hover_throttle: f64,
    /// Actual thrust / nominal thrust at the same throttle (1: no mismatch). Default 1.
    pub thrust_mismatch: f64,
    /// Factor on both drag coefficients (`drag_linear_per_s`, `drag_quadratic_per_m`): the
    /// plant's drag against the NMPC model's `A_x, A_y, A_z` (1: as set). In
    /// [`MISMATCH_FACTOR_MIN`, `MISMATCH_FACTOR_MAX`]. Default 1.
    pub drag_mismatch: f64,
    /// Factor on the attitude loop's time constants (roll, pitch, yaw rate; the second-order
    /// response's `1 / wn`) against the NMPC model's `tau_phi, tau_theta` (1: as set). In
    /// [`MISMATCH_FACTOR_MIN`, `MISMATCH_FACTOR_MAX`]. Default 1.
    pub attitude_time_constant_mismatch: f64,
    /// Motor (throttle) time constant, s. Default 0.05.
    pub thrust_time_constant_s: f64,
    /// Linear drag per body axis `[x, y, z]`, 1/s. Default `[0.1, 0.1, 0.2]` (the paper's
    /// `A_x, A_y, A_z`).
    pub drag_linear_per_s: [f64; 3],
    /// Quadratic drag per body axis, 1/m. Default `[0.03, 0.03, 0.03]`.
    pub drag_quadratic_per_m: [f64; 3],
    /// The flight controller's attitude loop.
    pub attitude: AttitudeLoopSettings,
    /// Mean wind and gusts.
    pub wind: WindSettings,
}

impl Default for PlantSettings {
    fn default() -> Self {
        PlantSettings {
            integration_rate_hz: 400.0,
            integrator: Integrator::Rk4,
            gravity_mps2: 9.8,
            body_radius_m: 0.3,
            landing_gear_m: 0.05,
            hover_throttle: 0.5,
            thrust_mismatch: 1.0,
            drag_mismatch: 1.0,
            attitude_time_constant_mismatch: 1.0,
            thrust_time_constant_s: 0.05,
            drag_linear_per_s: [0.1, 0.1, 0.2],
            drag_quadratic_per_m: [0.03, 0.03, 0.03],
            attitude: AttitudeLoopSettings::default(),
            wind: WindSettings::default(),
        }
    }
}

impl PlantSettings {
    /// Checks every field; errors name it as `plant.<field>`.
    pub fn validate(&self) -> Result<(), SimError> {
        if !(self.integration_rate_hz.is_finite() && self.integration_rate_hz >= 200.0) {
            return Err(SimError::bad(
                "plant.integration_rate_hz",
                format!("must be >= 200 Hz, got {}", self.integration_rate_hz),
            ));
        }
        check_positive("plant.gravity_mps2", self.gravity_mps2)?;
        check_positive("plant.body_radius_m", self.body_radius_m)?;
        check_non_negative("plant.landing_gear_m", self.landing_gear_m)?;
        if !(self.hover_throttle > 0.0 && self.hover_throttle < 1.0) {
            return Err(SimError::bad(
                "plant.hover_throttle",
                format!("must be in (0, 1), got {}", self.hover_throttle),
            ));
        }
        check_positive("plant.thrust_mismatch", self.thrust_mismatch)?;
        for (field, value) in [
            ("plant.drag_mismatch", self.drag_mismatch),
            (
                "plant.attitude_time_constant_mismatch",
                self.attitude_time_constant_mismatch,
            ),
        ] {
            if !(MISMATCH_FACTOR_MIN..=MISMATCH_FACTOR_MAX).contains(&value) {
                return Err(SimError::bad(
                    field,
                    format!("must be in [{MISMATCH_FACTOR_MIN}, {MISMATCH_FACTOR_MAX}], got {value}"),
                ));
            }
        }
        check_positive("plant.thrust_time_constant_s", self.thrust_time_constant_s)?;
        for k in 0..3 {
            check_non_negative(
                &format!("plant.drag_linear_per_s[{k}]"),
                self.drag_linear_per_s[k],
            )?;
            check_non_negative(
                &format!("plant.drag_quadratic_per_m[{k}]"),
                self.drag_quadratic_per_m[k],
            )?;
        }
        let a = &self.attitude;
        check_positive("plant.attitude.roll_time_constant_s", a.roll_time_constant_s)?;
        check_positive("plant.attitude.pitch_time_constant_s", a.pitch_time_constant_s)?;
        check_positive("plant.attitude.natural_frequency_rps", a.natural_frequency_rps)?;
        check_positive("plant.attitude.damping_ratio", a.damping_ratio)?;
        check_positive("plant.attitude.roll_gain", a.roll_gain)?;
        check_positive("plant.attitude.pitch_gain", a.pitch_gain)?;
        if !(a.max_tilt_deg > 0.0 && a.max_tilt_deg < 80.0) {
            return Err(SimError::bad(
                "plant.attitude.max_tilt_deg",
                format!("must be in (0, 80), got {}", a.max_tilt_deg),
            ));
        }
        check_positive("plant.attitude.max_tilt_rate_dps", a.max_tilt_rate_dps)?;
        check_positive(
            "plant.attitude.yaw_rate_time_constant_s",
            a.yaw_rate_time_constant_s,
        )?;
        check_positive("plant.attitude.max_yaw_rate_dps", a.max_yaw_rate_dps)?;
        for k in 0..3 {
            check_finite(
                &format!("plant.wind.mean_world_mps[{k}]"),
                self.wind.mean_world_mps[k],
            )?;
        }
        check_non_negative("plant.wind.gust_std_mps", self.wind.gust_std_mps)?;
        check_positive("plant.wind.gust_time_constant_s", self.wind.gust_time_constant_s)?;
        Ok(())
    }

    /// The flight controller's map from mass-normalized thrust `T` [m/s^2] to throttle in
    /// [0, 1]: `hover_throttle * T / g`, clamped.
    pub fn throttle_from_thrust(&self, thrust_mps2: f64) -> f64 {
        (self.hover_throttle * thrust_mps2 / self.gravity_mps2).clamp(0.0, 1.0)
    }

    /// The nominal inverse map, throttle -> `T` [m/s^2] (what the controller believes).
    pub fn thrust_from_throttle(&self, throttle: f64) -> f64 {
        throttle * self.gravity_mps2 / self.hover_throttle
    }

    /// The thrust the motors really give at `throttle`, m/s^2 (includes the mismatch).
    pub fn actual_thrust_mps2(&self, throttle: f64) -> f64 {
        self.thrust_mismatch * self.thrust_from_throttle(throttle)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn throttle_map_round_trips_and_clamps() {
        let s = PlantSettings::default();
        assert_eq!(s.throttle_from_thrust(9.8), 0.5);
        assert!((s.thrust_from_throttle(s.throttle_from_thrust(7.0)) - 7.0).abs() < 1e-12);
        assert_eq!(s.throttle_from_thrust(100.0), 1.0);
        assert_eq!(s.throttle_from_thrust(-1.0), 0.0);
    }

    #[test]
    fn bad_settings_name_the_field() {
        let s = PlantSettings {
            integration_rate_hz: 100.0,
            ..PlantSettings::default()
        };
        assert!(s
            .validate()
            .unwrap_err()
            .to_string()
            .contains("plant.integration_rate_hz"));
        let mut s = PlantSettings::default();
        s.attitude.max_tilt_deg = 0.0;
        assert!(s
            .validate()
            .unwrap_err()
            .to_string()
            .contains("plant.attitude.max_tilt_deg"));
    }
}
