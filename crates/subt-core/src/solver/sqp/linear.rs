//! The linearized Euler step in the reduced stage state of the Riccati recursion.
//!
//! The model's distance states are affine in the positions (`d^{x+}_j = d^{x+}_0 - p_{x,j}`,
//! `d^{z+}_j + z_j` constant, ...), so the recursion carries the reduced state
//! `xi = [z, vx, vy, vz, phi, theta, px, py, u_prev (3)]` (11): the body-frame positions
//! `px, py` replace the five distances and `u_prev = u_{j-1}` carries the input-rate term
//! `Qdu (u_j - u_{j-1})^2` into the stage cost. `A_j = I + E_j` and `B_j` are sparse with a
//! fixed pattern; only the thrust-direction entries (`T cos(phi) sin(theta)`, ...) change.

/// Reduced state dimension.
pub const NR: usize = 11;
/// Reduced-state index of `z`.
pub const RZ: usize = 0;
/// Reduced-state index of `vx` (`vy`, `vz` follow).
pub const RV: usize = 1;
/// Reduced-state index of `phi`.
pub const RPHI: usize = 4;
/// Reduced-state index of `theta`.
pub const RTH: usize = 5;
/// Reduced-state index of `px` (`py` follows).
pub const RP: usize = 6;
/// Reduced-state index of `u_prev[0]` (the other two follow).
pub const RUP: usize = 8;

/// Number of entries of `E = A - I`.
pub const NE: usize = 16;
/// Rows of the entries of `E`.
pub const E_ROW: [usize; NE] = [
    RZ,
    RV,
    RV,
    RV,
    RV + 1,
    RV + 1,
    RV + 2,
    RV + 2,
    RV + 2,
    RPHI,
    RTH,
    RP,
    RP + 1,
    RUP,
    RUP + 1,
    RUP + 2,
];
/// Columns of the entries of `E`.
pub const E_COL: [usize; NE] = [
    RV + 2,
    RV,
    RPHI,
    RTH,
    RV + 1,
    RPHI,
    RV + 2,
    RPHI,
    RTH,
    RPHI,
    RTH,
    RV,
    RV + 1,
    RUP,
    RUP + 1,
    RUP + 2,
];
/// Number of entries of `B`.
pub const NB: usize = 8;
/// Rows of the entries of `B`.
pub const B_ROW: [usize; NB] = [RV, RV + 1, RV + 2, RPHI, RTH, RUP, RUP + 1, RUP + 2];
/// Columns of the entries of `B`.
pub const B_COL: [usize; NB] = [2, 2, 2, 0, 1, 0, 1, 2];

/// Constants of the Euler step that do not depend on the stage.
#[derive(Debug, Clone, Copy)]
pub struct StepConstants {
    /// Sample time `Ts` [s].
    pub ts_s: f64,
    /// `1 - Ts A_i` for the three velocity axes.
    pub vel_decay: [f64; 3],
    /// `-Ts / tau_phi`, `-Ts / tau_theta`.
    pub att_decay: [f64; 2],
    /// `Ts K_phi / tau_phi`, `Ts K_theta / tau_theta`.
    pub att_gain: [f64; 2],
}

/// One stage's linearization: the values of `E_j = A_j - I` and `B_j`, plus the thrust
/// direction at `(x_j, u_j)`.
#[derive(Debug, Clone, Copy, Default)]
pub struct StageLin {
    /// Values of `E_j` in the pattern [`E_ROW`], [`E_COL`].
    pub e: [f64; NE],
    /// Values of `B_j` in the pattern [`B_ROW`], [`B_COL`].
    pub b: [f64; NB],
    /// `sin(phi_j), cos(phi_j), sin(theta_j), cos(theta_j), T_j`.
    pub trig: [f64; 5],
}

impl StageLin {
    /// Linearizes the step at `phi`, `theta` [rad] and thrust `t` [m/s^2].
    #[inline]
    pub fn new(c: &StepConstants, phi: f64, theta: f64, t: f64) -> Self {
        Self::from_trig(c, phi.sin_cos(), theta.sin_cos(), t)
    }

    /// [`StageLin::new`] from `(sin, cos)` of `phi` and of `theta` (the same bits).
    #[inline(always)]
    pub fn from_trig(c: &StepConstants, (sp, cp): (f64, f64), (st, ct): (f64, f64), t: f64) -> Self {
        let ts = c.ts_s;
        let e = [
            ts,
            c.vel_decay[0] - 1.0,
            -ts * t * sp * st,
            ts * t * cp * ct,
            c.vel_decay[1] - 1.0,
            -ts * t * cp,
            c.vel_decay[2] - 1.0,
            -ts * t * sp * ct,
            -ts * t * cp * st,
            c.att_decay[0],
            c.att_decay[1],
            ts,
            ts,
            -1.0,
            -1.0,
            -1.0,
        ];
        let b = [
            ts * cp * st,
            -ts * sp,
            ts * cp * ct,
            c.att_gain[0],
            c.att_gain[1],
            1.0,
            1.0,
            1.0,
        ];
        StageLin {
            e,
            b,
            trig: [sp, cp, st, ct, t],
        }
    }

    /// `A dx + B du`.
    #[inline(always)]
    pub fn apply(&self, dx: &[f64; NR], du: &[f64; 3]) -> [f64; NR] {
        let mut out = *dx;
        for k in 0..NE {
            out[E_ROW[k]] += self.e[k] * dx[E_COL[k]];
        }
        for k in 0..NB {
            out[B_ROW[k]] += self.b[k] * du[B_COL[k]];
        }
        out
    }

    /// `(A^T lam, B^T lam)`.
    #[inline(always)]
    pub fn apply_transpose(&self, lam: &[f64; NR]) -> ([f64; NR], [f64; 3]) {
        let mut ax = *lam;
        for k in 0..NE {
            ax[E_COL[k]] += self.e[k] * lam[E_ROW[k]];
        }
        let mut bu = [0.0; 3];
        for k in 0..NB {
            bu[B_COL[k]] += self.b[k] * lam[B_ROW[k]];
        }
        (ax, bu)
    }

    /// The linear form `h_c = d(p_{c,j} + Ts v_{c,j+1}) / d(xi_j, u_j)` of axis `c`
    /// (0 = x, 1 = y, 2 = z; `p_z = z`): every collision row `g_{j,a}` of that axis is
    /// `+-h_c` plus a constant. Returns the state part and the thrust coefficient.
    #[inline]
    pub fn axis_row(&self, c: &StepConstants, axis: usize) -> ([f64; NR], f64) {
        let ts = c.ts_s;
        let mut h = [0.0; NR];
        let pos = if axis == 2 { RZ } else { RP + axis };
        h[pos] = 1.0;
        h[RV + axis] = ts * c.vel_decay[axis];
        match axis {
            0 => {
                h[RPHI] = ts * self.e[2];
                h[RTH] = ts * self.e[3];
            }
            1 => {
                h[RPHI] = ts * self.e[5];
            }
            _ => {
                h[RPHI] = ts * self.e[7];
                h[RTH] = ts * self.e[8];
            }
        }
        (h, ts * self.b[axis])
    }

    /// Curvature `sum_i mu_i d^2 F_{v_i} / d(phi, theta, T)^2` of the Euler step's velocity
    /// rows weighted by `mu` (vx, vy, vz): `[H_phiphi, H_phitheta, H_thetatheta, H_phiT,
    /// H_thetaT]` (`H_TT = 0`).
    #[inline(always)]
    pub fn curvature(&self, ts_s: f64, mu: &[f64; 3]) -> [f64; 5] {
        let [sp, cp, st, ct, t] = self.trig;
        let [mx, my, mz] = *mu;
        let tt = ts_s * t;
        [
            tt * (-mx * cp * st + my * sp - mz * cp * ct),
            tt * (-mx * sp * ct + mz * sp * st),
            tt * (-mx * cp * st - mz * cp * ct),
            ts_s * (-mx * sp * st - my * cp - mz * sp * ct),
            ts_s * (mx * cp * ct - mz * cp * st),
        ]
    }
}
