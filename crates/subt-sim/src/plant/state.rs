//! The plant's state (ZYX Euler angles, REP-103 body frame), the command it receives, and
//! the rotation helpers the sensors share.

use serde::{Deserialize, Serialize};

/// What the controller sends: the NMPC's input `u = [phi_d, theta_d, T]` plus the heading
/// correction's yaw-rate command.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct AttitudeCommand {
    /// Desired roll `phi_d`, rad (positive: right side down, thrust toward -y).
    pub roll_rad: f64,
    /// Desired pitch `theta_d`, rad (positive: nose down, thrust toward +x).
    pub pitch_rad: f64,
    /// Desired yaw rate, rad/s (positive: turn left). Taken as the rate of the yaw angle
    /// (about world z); at the small tilts of this vehicle it equals the body z rate.
    pub yaw_rate_rps: f64,
    /// Mass-normalized thrust `T`, m/s^2 (hover is `g`).
    pub thrust_mps2: f64,
}

impl AttitudeCommand {
    /// Level hover for gravity `g_mps2`.
    pub fn hover(g_mps2: f64) -> Self {
        AttitudeCommand {
            thrust_mps2: g_mps2,
            ..Default::default()
        }
    }

    pub(super) fn is_finite(&self) -> bool {
        [self.roll_rad, self.pitch_rad, self.yaw_rate_rps, self.thrust_mps2]
            .iter()
            .all(|v| v.is_finite())
    }
}

/// The plant's state. Euler angles are ZYX (`R_world_body = Rz(yaw) Ry(pitch) Rx(roll)`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlantState {
    /// Body-centre position, world frame (z up), m.
    pub position_world_m: [f64; 3],
    /// Velocity, world frame, m/s.
    pub velocity_world_mps: [f64; 3],
    /// Roll, rad.
    pub roll_rad: f64,
    /// Pitch, rad.
    pub pitch_rad: f64,
    /// Yaw, rad (not wrapped: it counts turns).
    pub yaw_rad: f64,
    /// Roll angle rate, rad/s.
    pub roll_rate_rps: f64,
    /// Pitch angle rate, rad/s.
    pub pitch_rate_rps: f64,
    /// Yaw angle rate, rad/s.
    pub yaw_rate_rps: f64,
    /// Throttle, 0..1.
    pub throttle: f64,
}

impl PlantState {
    /// The rotation matrix `R_world_body` (rows: world axes; columns: body axes in world).
    pub fn r_world_body(&self) -> [[f64; 3]; 3] {
        rotation_zyx(self.roll_rad, self.pitch_rad, self.yaw_rad)
    }

    /// The attitude as a unit quaternion `q_world_body = [w, x, y, z]`.
    pub fn q_world_body(&self) -> [f64; 4] {
        let (sr, cr) = (0.5 * self.roll_rad).sin_cos();
        let (sp, cp) = (0.5 * self.pitch_rad).sin_cos();
        let (sy, cy) = (0.5 * self.yaw_rad).sin_cos();
        [
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ]
    }

    /// Velocity in the body frame, m/s.
    pub fn v_body_mps(&self) -> [f64; 3] {
        mat_t_vec(&self.r_world_body(), self.velocity_world_mps)
    }

    /// Angular velocity in the body frame `[p, q, r]`, rad/s (what a gyro measures).
    pub fn angular_velocity_body_rps(&self) -> [f64; 3] {
        euler_rates_to_body(
            self.roll_rad,
            self.pitch_rad,
            [self.roll_rate_rps, self.pitch_rate_rps, self.yaw_rate_rps],
        )
    }
}

/// `R_world_body = Rz(yaw) Ry(pitch) Rx(roll)`.
pub fn rotation_zyx(roll_rad: f64, pitch_rad: f64, yaw_rad: f64) -> [[f64; 3]; 3] {
    let (sr, cr) = roll_rad.sin_cos();
    let (sp, cp) = pitch_rad.sin_cos();
    let (sy, cy) = yaw_rad.sin_cos();
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}

/// Body angular velocity `[p, q, r]` from ZYX Euler angle rates.
fn euler_rates_to_body(roll: f64, pitch: f64, rates: [f64; 3]) -> [f64; 3] {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    [
        rates[0] - rates[2] * sp,
        rates[1] * cr + rates[2] * cp * sr,
        -rates[1] * sr + rates[2] * cp * cr,
    ]
}

/// `R v`.
pub(crate) fn mat_vec(r: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [
        r[0][0] * v[0] + r[0][1] * v[1] + r[0][2] * v[2],
        r[1][0] * v[0] + r[1][1] * v[1] + r[1][2] * v[2],
        r[2][0] * v[0] + r[2][1] * v[1] + r[2][2] * v[2],
    ]
}

/// `R^T v`.
pub(super) fn mat_t_vec(r: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [
        r[0][0] * v[0] + r[1][0] * v[1] + r[2][0] * v[2],
        r[0][1] * v[0] + r[1][1] * v[1] + r[2][1] * v[2],
        r[0][2] * v[0] + r[1][2] * v[1] + r[2][2] * v[2],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quaternion_matches_rotation_matrix() {
        let s = PlantState {
            position_world_m: [0.0; 3],
            velocity_world_mps: [0.0; 3],
            roll_rad: 0.3,
            pitch_rad: -0.2,
            yaw_rad: 1.1,
            roll_rate_rps: 0.0,
            pitch_rate_rps: 0.0,
            yaw_rate_rps: 0.0,
            throttle: 0.5,
        };
        let [w, x, y, z] = s.q_world_body();
        let q = [
            [
                1.0 - 2.0 * (y * y + z * z),
                2.0 * (x * y - w * z),
                2.0 * (x * z + w * y),
            ],
            [
                2.0 * (x * y + w * z),
                1.0 - 2.0 * (x * x + z * z),
                2.0 * (y * z - w * x),
            ],
            [
                2.0 * (x * z - w * y),
                2.0 * (y * z + w * x),
                1.0 - 2.0 * (x * x + y * y),
            ],
        ];
        let r = s.r_world_body();
        for i in 0..3 {
            for j in 0..3 {
                assert!((q[i][j] - r[i][j]).abs() < 1e-12);
            }
        }
    }
}
