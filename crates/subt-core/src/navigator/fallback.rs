//! The commands flown without the NMPC's answer: the level hover of a host whose state is
//! partly stale, and the brake of a failed solve or a non-finite estimate.

use super::{Command, Navigator, References};
use crate::model::idx;

impl Navigator {
    /// A level hover without the NMPC for a host whose state is partly stale (the onboard
    /// core's brake): roll and pitch 0, yaw rate 0, and the fallback's thrust law
    /// `g + k_z (z_r - z) - k_vz vz` with whatever is known (`None` or non-finite: that term
    /// is left out; nothing known: `T = g`), clamped to the OCP's thrust box. Without the
    /// altitude term a thrust mismatch climbs (or sinks) for as long as the brake lasts.
    pub fn hover_command(&self, z_m: Option<f64>, vz_mps: Option<f64>, z_ref_m: f64) -> Command {
        let z_err_m = match z_m {
            Some(z) if z.is_finite() && z_ref_m.is_finite() => z_ref_m - z,
            _ => 0.0,
        };
        let vz_mps = vz_mps.filter(|v| v.is_finite()).unwrap_or(0.0);
        Command {
            roll_rad: 0.0,
            pitch_rad: 0.0,
            thrust_mps2: self.fallback_thrust(z_err_m, vz_mps),
            yaw_rate_rps: 0.0,
        }
    }

    /// The fallbacks' thrust law `g + k_z e_z - k_vz vz`, clamped to the OCP's thrust box.
    pub(super) fn fallback_thrust(&self, z_err_m: f64, vz_mps: f64) -> f64 {
        let nav = &self.settings.navigator;
        let ocp = &self.settings.ocp;
        let thrust = self.settings.model.gravity_mps2 + nav.fallback_altitude_gain_per_s2 * z_err_m
            - nav.fallback_vertical_velocity_gain_per_s * vz_mps;
        thrust.clamp(ocp.thrust_min_mps2, ocp.thrust_max_mps2)
    }

    /// A safe command without the NMPC: tilt against the velocity (brake), hold the
    /// altitude reference with a PD thrust law, keep the heading command.
    pub(super) fn fallback_command(&self, state: &[f64; 6], r: &References, yaw_rate_rps: f64) -> Command {
        let nav = &self.settings.navigator;
        let ocp = &self.settings.ocp;
        let g = self.settings.model.gravity_mps2;
        let finite = |v: f64| if v.is_finite() { v } else { 0.0 };
        let (z, vx, vy, vz) = (
            finite(state[idx::Z]),
            finite(state[idx::VX]),
            finite(state[idx::VY]),
            finite(state[idx::VZ]),
        );
        let z_err = if state[idx::Z].is_finite() {
            r.altitude_m - z
        } else {
            0.0
        };
        let cmd = Command {
            // positive roll accelerates toward -y, positive pitch toward +x
            roll_rad: (nav.fallback_velocity_gain_rad_per_mps * vy).clamp(ocp.roll_min_rad, ocp.roll_max_rad),
            pitch_rad: (-nav.fallback_velocity_gain_rad_per_mps * vx)
                .clamp(ocp.pitch_min_rad, ocp.pitch_max_rad),
            thrust_mps2: self.fallback_thrust(z_err, vz),
            yaw_rate_rps: finite(yaw_rate_rps),
        };
        if cmd.is_finite() {
            cmd
        } else {
            Command {
                roll_rad: 0.0,
                pitch_rad: 0.0,
                thrust_mps2: g,
                yaw_rate_rps: 0.0,
            }
        }
    }
}
