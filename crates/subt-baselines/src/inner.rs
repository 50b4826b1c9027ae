//! The velocity-to-attitude inner loop of both baselines: a desired body velocity and an
//! altitude reference in, the attitude command the NMPC would send out. It is PX4's
//! multicopter velocity controller without integrators (`mc_pos_control`,
//! `PositionControl::_velocityControl`: `a = MPC_XY_VEL_P_ACC (v_d - v)`, and on `z`
//! `a_z = MPC_Z_VEL_P_ACC (MPC_Z_P (z_r - z) - v_z)`), mapped through the NMPC's own model
//! (`subt_core::model::dynamics`: `vx' = T cos(phi) sin(theta)`, `vy' = -T sin(phi)`,
//! `vz' = T cos(phi) cos(theta) - g`):
//!
//! `theta_d = atan(a_x / g)`, `phi_d = -atan(a_y / g)`, both clamped to the OCP's roll/pitch
//! box, and `T = (g + a_z) / (cos(phi_d) cos(theta_d))` clamped to its thrust box. The yaw
//! rate is the heading correction's, passed through. Anything non-finite gives a level hover.

use subt_core::model::idx;
use subt_core::navigator::Command;
use subt_core::ocp::OcpSettings;

use crate::settings::InnerLoopSettings;

/// The inner loop with its gains, the input box and gravity.
#[derive(Debug, Clone, PartialEq)]
pub struct InnerLoop {
    settings: InnerLoopSettings,
    box_: [f64; 6],
    gravity_mps2: f64,
}

impl InnerLoop {
    /// The loop with `settings`, the OCP's input box and `gravity_mps2`.
    pub fn new(settings: &InnerLoopSettings, ocp: &OcpSettings, gravity_mps2: f64) -> Self {
        InnerLoop {
            settings: settings.clone(),
            box_: [
                ocp.roll_min_rad,
                ocp.roll_max_rad,
                ocp.pitch_min_rad,
                ocp.pitch_max_rad,
                ocp.thrust_min_mps2,
                ocp.thrust_max_mps2,
            ],
            gravity_mps2,
        }
    }

    /// A level hover at gravity's thrust (inside the box).
    pub fn hover(&self, yaw_rate_rps: f64) -> Command {
        Command {
            roll_rad: 0.0_f64.clamp(self.box_[0], self.box_[1]),
            pitch_rad: 0.0_f64.clamp(self.box_[2], self.box_[3]),
            thrust_mps2: self.gravity_mps2.clamp(self.box_[4], self.box_[5]),
            yaw_rate_rps: if yaw_rate_rps.is_finite() {
                yaw_rate_rps
            } else {
                0.0
            },
        }
    }

    /// The command for the desired body velocity `v_d` [m/s] and altitude `z_r` [m] from the
    /// estimate `[z, vx, vy, vz, phi, theta]`. Always finite and inside the box.
    pub fn command(&self, state: &[f64; 6], v_d: [f64; 2], z_r_m: f64, yaw_rate_rps: f64) -> Command {
        let s = &self.settings;
        let g = self.gravity_mps2;
        let usable =
            state.iter().all(|x| x.is_finite()) && v_d.iter().all(|x| x.is_finite()) && z_r_m.is_finite();
        if !usable {
            return self.hover(yaw_rate_rps);
        }
        let ax = s.velocity_gain_per_s * (v_d[0] - state[idx::VX]);
        let ay = s.velocity_gain_per_s * (v_d[1] - state[idx::VY]);
        let az = s.vertical_velocity_gain_per_s
            * (s.altitude_gain_per_s * (z_r_m - state[idx::Z]) - state[idx::VZ]);
        let pitch = (ax / g).atan().clamp(self.box_[2], self.box_[3]);
        let roll = (-ay / g).atan().clamp(self.box_[0], self.box_[1]);
        let tilt = (roll.cos() * pitch.cos()).max(0.5);
        let thrust = ((g + az) / tilt).clamp(self.box_[4], self.box_[5]);
        let cmd = Command {
            roll_rad: roll,
            pitch_rad: pitch,
            thrust_mps2: thrust,
            yaw_rate_rps: if yaw_rate_rps.is_finite() {
                yaw_rate_rps
            } else {
                0.0
            },
        };
        if [cmd.roll_rad, cmd.pitch_rad, cmd.thrust_mps2]
            .iter()
            .all(|x| x.is_finite())
        {
            cmd
        } else {
            self.hover(yaw_rate_rps)
        }
    }
}
