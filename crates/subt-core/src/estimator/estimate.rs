//! The filter's input and output in the NMPC's vocabulary: a [`Prior`] to start from and the
//! [`Estimate`] it gives (state, biases, variances).

use super::kinematics::N_STATES;

/// An initial state for [`Ekf::reset`]; the biases start at zero, the covariance at the
/// `estimator.init_std_*` settings. `Default` is level and at rest on the floor.
///
/// [`Ekf::reset`]: super::Ekf::reset
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Prior {
    /// Altitude `z` \[m\].
    pub z_m: f64,
    /// Velocity `[vx, vy, vz]` in the yaw-aligned body frame [m/s].
    pub v_body_mps: [f64; 3],
    /// Roll `phi` \[rad\].
    pub roll_rad: f64,
    /// Pitch `theta` \[rad\].
    pub pitch_rad: f64,
}

/// The filter's estimate, in the NMPC's vocabulary.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Altitude above the floor `z` \[m\].
    pub z_m: f64,
    /// Velocity `[vx, vy, vz]` [m/s] in the yaw-aligned body frame (x forward, y left in the
    /// horizontal plane, z up): the NMPC model's `vx, vy, vz`.
    pub v_body_mps: [f64; 3],
    /// Roll `phi` \[rad\] (positive tilts the thrust toward -y).
    pub roll_rad: f64,
    /// Pitch `theta` \[rad\] (positive tilts the thrust toward +x).
    pub pitch_rad: f64,
    /// Gyro biases `[b_p, b_q]` [rad/s] (subtracted from the measured rates).
    pub gyro_bias_rps: [f64; 2],
    /// Accelerometer z bias `b_az` [m/s^2] (subtracted from the measured specific force).
    pub accel_bias_z_mps2: f64,
    /// Diagonal of the covariance, in state order
    /// `[z, vx, vy, vz, phi, theta, b_p, b_q, b_az]` (SI units squared).
    pub variance: [f64; N_STATES],
    /// How many times the filter reset itself since construction (divergence resets only).
    pub resets: u32,
}

impl Estimate {
    /// The first six NMPC states `[z, vx, vy, vz, phi, theta]` (`crate::model::idx` order).
    pub fn model_state(&self) -> [f64; 6] {
        [
            self.z_m,
            self.v_body_mps[0],
            self.v_body_mps[1],
            self.v_body_mps[2],
            self.roll_rad,
            self.pitch_rad,
        ]
    }

    /// Standard deviations (square roots of [`Estimate::variance`]).
    pub fn std(&self) -> [f64; N_STATES] {
        self.variance.map(f64::sqrt)
    }
}
