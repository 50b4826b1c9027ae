//! The filter's process and measurement models, as plain functions.
//!
//! Frames. The state's velocities are in the **yaw-aligned (heading) frame**: x forward and
//! y left in the horizontal plane, z up (REP-103), i.e. the frame the NMPC model's `vx, vy, vz`
//! live in ([`crate::model`], `crates/subt-core/src/model.rs`). The body frame is that frame rotated by
//! `R(phi, theta) = R_y(theta) R_x(phi)` (ZYX Euler angles without yaw), so positive roll tilts
//! the thrust toward -y and positive pitch toward +x, as in the NMPC model.
//!
//! Process model, input gyro `w_m = [p, q, r]` and specific force `f_m = [f_x, f_y, f_z]`:
//! ```text
//! p = p_m - b_p,  q = q_m - b_q,  r = r_m,  f = [f_x, f_y, f_z - b_az]
//! z'     = vz
//! v'     = R(phi, theta) f - g e3 + psi' [vy, -vx, 0]      (heading frame rotates at psi')
//! phi'   = p + (q sin(phi) + r cos(phi)) tan(theta)
//! theta' = q cos(phi) - r sin(phi)
//! psi'   = (q sin(phi) + r cos(phi)) / cos(theta)
//! b_p' = b_q' = b_az' = 0                                   (random walks)
//! ```
//! Measurements: flow `h_f = [R^T v]_{x,y}` (body frame) or `[vx, vy]` (heading frame);
//! the downward range is turned into an altitude `z_m = r cos(phi) cos(theta)` (flat floor
//! under the beam), which measures `z` directly.

use super::linalg::Mat;
use super::settings::FlowFrame;

/// Number of filter states.
pub const N_STATES: usize = 9;

/// State indices of the filter.
pub mod sidx {
    /// Altitude above the floor under the vehicle `z` \[m\].
    pub const Z: usize = 0;
    /// Forward velocity `vx`, heading frame [m/s].
    pub const VX: usize = 1;
    /// Left velocity `vy`, heading frame [m/s].
    pub const VY: usize = 2;
    /// Vertical velocity `vz` (up) [m/s].
    pub const VZ: usize = 3;
    /// Roll `phi` \[rad\].
    pub const PHI: usize = 4;
    /// Pitch `theta` \[rad\].
    pub const THETA: usize = 5;
    /// Roll-rate gyro bias `b_p` [rad/s].
    pub const BP: usize = 6;
    /// Pitch-rate gyro bias `b_q` [rad/s].
    pub const BQ: usize = 7;
    /// Accelerometer z bias `b_az` [m/s^2].
    pub const BAZ: usize = 8;
}

use sidx::*;

/// `R(phi, theta) = R_y(theta) R_x(phi)`: body -> heading frame.
pub fn rotation(phi: f64, theta: f64) -> Mat<3, 3> {
    let (sp, cp) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    [[ct, st * sp, st * cp], [0.0, cp, -sp], [-st, ct * sp, ct * cp]]
}

/// Continuous-time state derivative `x' = f(x, w_m, f_m)` (module doc).
pub fn derivative(x: &[f64; N_STATES], gyro: &[f64; 3], accel: &[f64; 3], g: f64) -> [f64; N_STATES] {
    let (sp, cp) = x[PHI].sin_cos();
    let (st, ct) = x[THETA].sin_cos();
    let p = gyro[0] - x[BP];
    let q = gyro[1] - x[BQ];
    let r = gyro[2];
    let f = [accel[0], accel[1], accel[2] - x[BAZ]];
    let s = q * sp + r * cp;
    let psi_dot = s / ct;
    let rm = rotation(x[PHI], x[THETA]);
    let a = [
        rm[0][0] * f[0] + rm[0][1] * f[1] + rm[0][2] * f[2],
        rm[1][0] * f[0] + rm[1][1] * f[1] + rm[1][2] * f[2],
        rm[2][0] * f[0] + rm[2][1] * f[1] + rm[2][2] * f[2] - g,
    ];
    let mut d = [0.0; N_STATES];
    d[Z] = x[VZ];
    d[VX] = a[0] + psi_dot * x[VY];
    d[VY] = a[1] - psi_dot * x[VX];
    d[VZ] = a[2];
    d[PHI] = p + s * st / ct;
    d[THETA] = q * cp - r * sp;
    d
}

/// Jacobian `A = df/dx` of [`derivative`] at `(x, w_m, f_m)`.
pub fn jacobian(x: &[f64; N_STATES], gyro: &[f64; 3], accel: &[f64; 3]) -> Mat<N_STATES, N_STATES> {
    let (sp, cp) = x[PHI].sin_cos();
    let (st, ct) = x[THETA].sin_cos();
    let q = gyro[1] - x[BQ];
    let r = gyro[2];
    let [fx, fy, fz0] = *accel;
    let fz = fz0 - x[BAZ];
    let s = q * sp + r * cp;
    let ds_dphi = q * cp - r * sp;
    let psi_dot = s / ct;
    // d(psi')/d(phi, theta, b_q)
    let dpsi = [ds_dphi / ct, s * st / (ct * ct), -sp / ct];
    let (vx, vy) = (x[VX], x[VY]);

    let mut a = [[0.0; N_STATES]; N_STATES];
    a[Z][VZ] = 1.0;

    a[VX][VY] = psi_dot;
    a[VX][PHI] = st * cp * fy - st * sp * fz + vy * dpsi[0];
    a[VX][THETA] = -st * fx + ct * sp * fy + ct * cp * fz + vy * dpsi[1];
    a[VX][BQ] = vy * dpsi[2];
    a[VX][BAZ] = -st * cp;

    a[VY][VX] = -psi_dot;
    a[VY][PHI] = -sp * fy - cp * fz - vx * dpsi[0];
    a[VY][THETA] = -vx * dpsi[1];
    a[VY][BQ] = -vx * dpsi[2];
    a[VY][BAZ] = sp;

    a[VZ][PHI] = ct * cp * fy - ct * sp * fz;
    a[VZ][THETA] = -ct * fx - st * sp * fy - st * cp * fz;
    a[VZ][BAZ] = -ct * cp;

    a[PHI][PHI] = ds_dphi * st / ct;
    a[PHI][THETA] = s / (ct * ct);
    a[PHI][BP] = -1.0;
    a[PHI][BQ] = -sp * st / ct;

    a[THETA][PHI] = -s;
    a[THETA][BQ] = -cp;
    a
}

/// Map of gyro noise `[p, q, r]` into `[phi', theta']`: rows of the Euler-rate matrix.
pub fn euler_rate_map(phi: f64, theta: f64) -> Mat<2, 3> {
    let (sp, cp) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    [[1.0, sp * st / ct, cp * st / ct], [0.0, cp, -sp]]
}

/// Predicted flow measurement and its Jacobian `H` (2 x N) in the chosen frame.
pub fn flow_model(x: &[f64; N_STATES], frame: FlowFrame) -> ([f64; 2], Mat<2, N_STATES>) {
    let mut h = [[0.0; N_STATES]; 2];
    match frame {
        FlowFrame::Heading => {
            h[0][VX] = 1.0;
            h[1][VY] = 1.0;
            ([x[VX], x[VY]], h)
        }
        FlowFrame::Body => {
            let (sp, cp) = x[PHI].sin_cos();
            let (st, ct) = x[THETA].sin_cos();
            let (vx, vy, vz) = (x[VX], x[VY], x[VZ]);
            // v_body = R^T v: first two rows of R^T = first two columns of R.
            let y = [ct * vx - st * vz, st * sp * vx + cp * vy + ct * sp * vz];
            h[0][VX] = ct;
            h[0][VZ] = -st;
            h[0][THETA] = -st * vx - ct * vz;
            h[1][VX] = st * sp;
            h[1][VY] = cp;
            h[1][VZ] = ct * sp;
            h[1][PHI] = st * cp * vx - sp * vy + ct * cp * vz;
            h[1][THETA] = ct * sp * vx - st * sp * vz;
            (y, h)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> ([f64; N_STATES], [f64; 3], [f64; 3]) {
        (
            [1.1, 0.7, -0.3, 0.2, 0.15, -0.25, 0.01, -0.02, 0.05],
            [0.3, -0.2, 0.4],
            [0.5, -0.4, 9.9],
        )
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let (x, w, f) = sample();
        let a = jacobian(&x, &w, &f);
        let h = 1e-6;
        for j in 0..N_STATES {
            let (mut xp, mut xm) = (x, x);
            xp[j] += h;
            xm[j] -= h;
            let dp = derivative(&xp, &w, &f, 9.8);
            let dm = derivative(&xm, &w, &f, 9.8);
            for i in 0..N_STATES {
                let fd = (dp[i] - dm[i]) / (2.0 * h);
                assert!((fd - a[i][j]).abs() < 1e-7, "A[{i}][{j}]: fd {fd} vs {}", a[i][j]);
            }
        }
    }

    #[test]
    fn flow_jacobian_matches_finite_differences() {
        let (x, _, _) = sample();
        for frame in [FlowFrame::Body, FlowFrame::Heading] {
            let (_, hm) = flow_model(&x, frame);
            let h = 1e-6;
            for j in 0..N_STATES {
                let (mut xp, mut xm) = (x, x);
                xp[j] += h;
                xm[j] -= h;
                let (yp, _) = flow_model(&xp, frame);
                let (ym, _) = flow_model(&xm, frame);
                for i in 0..2 {
                    let fd = (yp[i] - ym[i]) / (2.0 * h);
                    assert!((fd - hm[i][j]).abs() < 1e-8, "{frame:?} H[{i}][{j}]");
                }
            }
        }
    }

    #[test]
    fn hover_is_an_equilibrium_and_signs_follow_rep103() {
        let x = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let d = derivative(&x, &[0.0; 3], &[0.0, 0.0, 9.8], 9.8);
        assert!(d.iter().all(|v| v.abs() < 1e-15), "{d:?}");
        // Thrust along body z with positive pitch accelerates forward, positive roll to -y.
        let mut x = x;
        x[THETA] = 0.1;
        x[PHI] = 0.1;
        let d = derivative(&x, &[0.0; 3], &[0.0, 0.0, 9.8], 9.8);
        assert!(d[VX] > 0.0 && d[VY] < 0.0);
        // Positive q raises pitch; positive p raises roll.
        let d = derivative(&[0.0; N_STATES], &[0.1, 0.2, 0.0], &[0.0, 0.0, 9.8], 9.8);
        assert!((d[PHI] - 0.1).abs() < 1e-15 && (d[THETA] - 0.2).abs() < 1e-15);
    }

    #[test]
    fn body_flow_is_the_rotated_velocity() {
        let (x, _, _) = sample();
        let (y, _) = flow_model(&x, FlowFrame::Body);
        let r = rotation(x[PHI], x[THETA]);
        let v = [x[VX], x[VY], x[VZ]];
        for (i, yi) in y.iter().enumerate() {
            let vb: f64 = (0..3).map(|k| r[k][i] * v[k]).sum();
            assert!((vb - yi).abs() < 1e-14);
        }
    }
}
