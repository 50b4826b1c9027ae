//! The NMPC's prediction model: 11 states, 3 inputs, body frame, yaw-free (paper Section 3,
//! `docs/ocp.md` "Dynamics"), discretized with explicit Euler.
//!
//! State `x = [z, vx, vy, vz, phi, theta, dxp, dxm, dyp, dym, dzp]`, input
//! `u = [phi_d, theta_d, T]` (rad, rad, m/s^2 mass-normalized thrust).

use serde::{Deserialize, Serialize};

use crate::settings_doc::{key, KeyDoc, NON_NEGATIVE, POSITIVE};
use crate::validate::{check_non_negative, check_positive, ConfigError};

/// Number of states.
pub const NX: usize = 11;
/// Number of inputs.
pub const NU: usize = 3;
/// Number of obstacle planes: x+, x-, y+, y-, z+.
pub const N_OBSTACLES: usize = 5;

/// State indices.
pub mod idx {
    /// Altitude `z` [m].
    pub const Z: usize = 0;
    /// Body-frame forward velocity `vx` [m/s].
    pub const VX: usize = 1;
    /// Body-frame lateral velocity `vy` [m/s] (left positive).
    pub const VY: usize = 2;
    /// Vertical velocity `vz` [m/s].
    pub const VZ: usize = 3;
    /// Roll `phi` [rad].
    pub const PHI: usize = 4;
    /// Pitch `theta` [rad].
    pub const THETA: usize = 5;
    /// First obstacle distance (`d^{x+}`); obstacle `a` is at `D0 + a`.
    pub const D0: usize = 6;
}

/// Which velocity component each obstacle plane's distance integrates, and with which sign:
/// `ddot^a = sign_a * v[comp_a]` (x+: -vx, x-: +vx, y+: -vy, y-: +vy, z+: -vz).
pub const OBSTACLE_RATE: [(usize, f64); N_OBSTACLES] = [
    (idx::VX, -1.0),
    (idx::VX, 1.0),
    (idx::VY, -1.0),
    (idx::VY, 1.0),
    (idx::VZ, -1.0),
];

/// Names of the obstacle planes, in state order.
pub const OBSTACLE_NAMES: [&str; N_OBSTACLES] = ["x+", "x-", "y+", "y-", "z+"];

/// Obstacle plane indices, in the order of [`OBSTACLE_NAMES`] (state `idx::D0 + a`).
pub mod obstacle {
    /// `x+` (ahead).
    pub const X_PLUS: usize = 0;
    /// `x-` (behind).
    pub const X_MINUS: usize = 1;
    /// `y+` (left).
    pub const Y_PLUS: usize = 2;
    /// `y-` (right).
    pub const Y_MINUS: usize = 3;
    /// `z+` (above; the upward range finder).
    pub const Z_PLUS: usize = 4;
}

/// The obstacle distances' rates `ddot^a = sign_a v[comp_a]` ([`OBSTACLE_RATE`]) of a state
/// whose first entries are `[z, vx, vy, vz, ...]` in [`idx`] order (a model state or the
/// six-entry estimate `[z, vx, vy, vz, phi, theta]`).
#[inline]
pub fn obstacle_rates(state: &[f64]) -> [f64; N_OBSTACLES] {
    OBSTACLE_RATE.map(|(comp, sign)| sign * state[comp])
}

/// The hover input `u_r = [0, 0, g]` (level attitude, thrust balancing gravity): the OCP's
/// actuation reference and the guess of a cold solve.
#[inline]
pub fn hover_input(m: &ModelSettings) -> [f64; NU] {
    [0.0, 0.0, m.gravity_mps2]
}

/// Physical constants of the prediction model (paper Table 1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ModelSettings {
    /// Gravity `g` [m/s^2]. Paper: 9.8.
    pub gravity_mps2: f64,
    /// Linear drag `[Ax, Ay, Az]` [1/s]. Paper: [0.1, 0.1, 0.2].
    pub drag_per_s: [f64; 3],
    /// Roll gain `K_phi` [-]. Paper: 1.
    pub gain_roll: f64,
    /// Pitch gain `K_theta` [-]. Paper: 1.
    pub gain_pitch: f64,
    /// Roll time constant `tau_phi` [s]. Paper: 0.5.
    pub tau_roll_s: f64,
    /// Pitch time constant `tau_theta` [s]. Paper: 0.5.
    pub tau_pitch_s: f64,
}

impl Default for ModelSettings {
    fn default() -> Self {
        ModelSettings {
            gravity_mps2: 9.8,
            drag_per_s: [0.1, 0.1, 0.2],
            gain_roll: 1.0,
            gain_pitch: 1.0,
            tau_roll_s: 0.5,
            tau_pitch_s: 0.5,
        }
    }
}

impl ModelSettings {
    /// Key table of `[model]` (see [`crate::settings_doc`]).
    #[rustfmt::skip]
    pub const KEY_DOCS: &'static [KeyDoc] = &[
        key("gravity_mps2", "m/s^2", POSITIVE, "Gravity `g` (Table 1: 9.8), the one value of the loop: the OCP's hover thrust `u_r = [0, 0, g]`, the fallback and the EKF use it"),
        key("drag_per_s", "1/s", NON_NEGATIVE, "Linear drag `[A_x, A_y, A_z]` (Table 1)"),
        key("gain_roll", "-", POSITIVE, "Roll gain `K_phi` of the attitude response (Table 1)"),
        key("gain_pitch", "-", POSITIVE, "Pitch gain `K_theta` of the attitude response (Table 1)"),
        key("tau_roll_s", "s", POSITIVE, "Roll time constant `tau_phi` (Table 1)"),
        key("tau_pitch_s", "s", POSITIVE, "Pitch time constant `tau_theta` (Table 1)"),
    ];

    /// Checks every field; names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_positive("model.gravity_mps2", self.gravity_mps2)?;
        for (i, a) in self.drag_per_s.iter().enumerate() {
            check_non_negative(&format!("model.drag_per_s[{i}]"), *a)?;
        }
        check_positive("model.gain_roll", self.gain_roll)?;
        check_positive("model.gain_pitch", self.gain_pitch)?;
        check_positive("model.tau_roll_s", self.tau_roll_s)?;
        check_positive("model.tau_pitch_s", self.tau_pitch_s)?;
        Ok(())
    }
}

/// Continuous dynamics `f(x, u)` (spec "Dynamics"); thrust direction `R_y(theta) R_x(phi) e3`.
#[inline]
pub fn dynamics(m: &ModelSettings, x: &[f64; NX], u: &[f64; NU]) -> [f64; NX] {
    dynamics_trig(m, x, u, x[idx::PHI].sin_cos(), x[idx::THETA].sin_cos())
}

/// [`dynamics`] with `(sin, cos)` of the state's roll and pitch given (the same bits).
#[inline]
pub fn dynamics_trig(
    m: &ModelSettings,
    x: &[f64; NX],
    u: &[f64; NU],
    (sphi, cphi): (f64, f64),
    (sth, cth): (f64, f64),
) -> [f64; NX] {
    let t = u[2];
    let [ax, ay, az] = m.drag_per_s;
    [
        x[idx::VZ],
        t * cphi * sth - ax * x[idx::VX],
        -t * sphi - ay * x[idx::VY],
        t * cphi * cth - m.gravity_mps2 - az * x[idx::VZ],
        (m.gain_roll * u[0] - x[idx::PHI]) / m.tau_roll_s,
        (m.gain_pitch * u[1] - x[idx::THETA]) / m.tau_pitch_s,
        -x[idx::VX],
        x[idx::VX],
        -x[idx::VY],
        x[idx::VY],
        -x[idx::VZ],
    ]
}

/// One explicit-Euler step `x_{j+1} = x_j + Ts f(x_j, u_j)`.
#[inline]
pub fn euler_step(m: &ModelSettings, ts_s: f64, x: &[f64; NX], u: &[f64; NU]) -> [f64; NX] {
    euler_step_trig(m, ts_s, x, u, x[idx::PHI].sin_cos(), x[idx::THETA].sin_cos())
}

/// [`euler_step`] with `(sin, cos)` of the state's roll and pitch given (the same bits).
#[inline]
pub fn euler_step_trig(
    m: &ModelSettings,
    ts_s: f64,
    x: &[f64; NX],
    u: &[f64; NU],
    phi: (f64, f64),
    theta: (f64, f64),
) -> [f64; NX] {
    let f = dynamics_trig(m, x, u, phi, theta);
    let mut out = *x;
    for i in 0..NX {
        out[i] += ts_s * f[i];
    }
    out
}

/// Adjoint of one Euler step: given `lam = dPhi/dx_{j+1}`, returns
/// (`A_j^T lam`, `B_j^T lam`) with `A = I + Ts df/dx`, `B = Ts df/du` at `(x_j, u_j)`.
#[inline]
pub fn euler_step_adjoint(
    m: &ModelSettings,
    ts_s: f64,
    x: &[f64; NX],
    u: &[f64; NU],
    lam: &[f64; NX],
) -> ([f64; NX], [f64; NU]) {
    let (sphi, cphi) = x[idx::PHI].sin_cos();
    let (sth, cth) = x[idx::THETA].sin_cos();
    let t = u[2];
    let [ax, ay, az] = m.drag_per_s;
    let mut ax_t = *lam;
    ax_t[idx::VX] += ts_s * (-ax * lam[idx::VX] - lam[6] + lam[7]);
    ax_t[idx::VY] += ts_s * (-ay * lam[idx::VY] - lam[8] + lam[9]);
    ax_t[idx::VZ] += ts_s * (lam[idx::Z] - az * lam[idx::VZ] - lam[10]);
    ax_t[idx::PHI] += ts_s
        * (-t * sphi * sth * lam[idx::VX]
            - t * cphi * lam[idx::VY]
            - t * sphi * cth * lam[idx::VZ]
            - lam[idx::PHI] / m.tau_roll_s);
    ax_t[idx::THETA] += ts_s
        * (t * cphi * cth * lam[idx::VX] - t * cphi * sth * lam[idx::VZ] - lam[idx::THETA] / m.tau_pitch_s);
    let bu = [
        ts_s * m.gain_roll / m.tau_roll_s * lam[idx::PHI],
        ts_s * m.gain_pitch / m.tau_pitch_s * lam[idx::THETA],
        ts_s * (cphi * sth * lam[idx::VX] - sphi * lam[idx::VY] + cphi * cth * lam[idx::VZ]),
    ];
    (ax_t, bu)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn obstacle_rates_are_the_dynamics_distance_rows_and_hover_is_at_rest() {
        let m = ModelSettings::default();
        let x = [1.0, 0.7, -0.3, 0.2, 0.1, -0.05, 3.0, 3.0, 2.0, 2.0, 4.0];
        let f = dynamics(&m, &x, &hover_input(&m));
        let rates = obstacle_rates(&x[..6]);
        for a in 0..N_OBSTACLES {
            assert_eq!(rates[a], f[idx::D0 + a], "{}", OBSTACLE_NAMES[a]);
        }
        assert_eq!(rates[obstacle::Z_PLUS], -x[idx::VZ]);
        let level = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 3.0, 3.0, 2.0, 2.0, 4.0];
        assert!(dynamics(&m, &level, &hover_input(&m)).iter().all(|v| *v == 0.0));
    }

    #[test]
    fn hover_is_an_equilibrium() {
        let m = ModelSettings::default();
        let x = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 3.0, 3.0, 2.0, 2.0, 4.0];
        let f = dynamics(&m, &x, &[0.0, 0.0, m.gravity_mps2]);
        assert!(f.iter().all(|v| v.abs() < 1e-15), "{f:?}");
    }

    #[test]
    fn signs_follow_rep103() {
        let m = ModelSettings::default();
        let x = [1.0, 0.0, 0.0, 0.0, 0.1, 0.1, 3.0, 3.0, 2.0, 2.0, 4.0];
        let f = dynamics(&m, &x, &[0.1, 0.1, m.gravity_mps2]);
        assert!(f[idx::VX] > 0.0, "positive pitch accelerates forward");
        assert!(f[idx::VY] < 0.0, "positive roll accelerates toward -y");
    }

    #[test]
    fn adjoint_matches_finite_differences() {
        let m = ModelSettings::default();
        let x = [1.2, 0.3, -0.2, 0.1, 0.15, -0.1, 3.0, 3.5, 2.0, 1.5, 4.0];
        let u = [0.05, -0.2, 10.5];
        let lam = [0.3, -1.0, 0.7, 0.2, -0.4, 0.9, 0.1, -0.2, 0.3, 0.5, -0.6];
        let ts = 0.05;
        let (gx, gu) = euler_step_adjoint(&m, ts, &x, &u, &lam);
        let phi = |x: &[f64; NX], u: &[f64; NU]| -> f64 {
            euler_step(&m, ts, x, u)
                .iter()
                .zip(lam.iter())
                .map(|(a, b)| a * b)
                .sum()
        };
        let h = 1e-6;
        for i in 0..NX {
            let (mut xp, mut xm) = (x, x);
            xp[i] += h;
            xm[i] -= h;
            let fd = (phi(&xp, &u) - phi(&xm, &u)) / (2.0 * h);
            assert!((fd - gx[i]).abs() < 1e-8, "x[{i}]: {fd} vs {}", gx[i]);
        }
        for i in 0..NU {
            let (mut up, mut um) = (u, u);
            up[i] += h;
            um[i] -= h;
            let fd = (phi(&x, &up) - phi(&x, &um)) / (2.0 * h);
            assert!((fd - gu[i]).abs() < 1e-8, "u[{i}]: {fd} vs {}", gu[i]);
        }
    }
}
