//! The optimal control problem of `docs/ocp.md` (paper Section 4, eqs. for cost and
//! collision constraints), single shooting over `u_0..u_{N-1}` (stage-major, 3N numbers).
//!
//! Plain functions over caller-owned buffers, as OpEn's problems: [`Ocp`] owns the rollout
//! workspace (allocated once in [`Ocp::new`]) and evaluates
//! * the cost `J(u)` (four terms: altitude, velocity, actuation, actuation rate),
//! * the 5N constraint values `g_{j,a} = d_s - d^a_j - ddot^a_{j+1} Ts` (`g <= 0` is safe),
//! * the augmented cost `psi(u) = J(u) + (c/2) sum max(0, w g + y/c)^2` (penalty form for
//!   `y = 0`, OpEn's ALM form otherwise) and its exact gradient by a reverse (adjoint) sweep.

pub mod planes;

use serde::{Deserialize, Serialize};

use crate::model::{euler_step, euler_step_adjoint, idx, ModelSettings, NU, NX, N_OBSTACLES, OBSTACLE_RATE};
use crate::settings_doc::{key, Allowed, KeyDoc, NON_NEGATIVE, POSITIVE};
use crate::validate::{check_bounds, check_non_negative, check_positive, ConfigError};

/// Horizon, weights and input bounds (paper Table 2; `T_max = 2 g` as the spec's choice).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OcpSettings {
    /// Prediction horizon `N` [steps]. Paper: 40.
    pub horizon: usize,
    /// Sample time `Ts` [s]. Paper: 0.05.
    pub sample_time_s: f64,
    /// Altitude weight `Qz`. Paper: 10.
    pub weight_altitude: f64,
    /// Velocity weights `Qv = [Qvx, Qvy, Qvz]`. Paper: [5, 5, 5].
    pub weight_velocity: [f64; 3],
    /// Actuation weights `Qu` (toward `u_r = [0, 0, g]`). Paper: [20, 20, 20].
    pub weight_input: [f64; 3],
    /// Actuation-rate weights `Qdu`. Paper: [20, 20, 20].
    pub weight_input_rate: [f64; 3],
    /// Lower bound of the desired roll `phi_d` [rad]. Paper: -0.4.
    pub roll_min_rad: f64,
    /// Upper bound of the desired roll `phi_d` [rad]. Paper: 0.4.
    pub roll_max_rad: f64,
    /// Lower bound of the desired pitch `theta_d` [rad]. Paper: -0.4.
    pub pitch_min_rad: f64,
    /// Upper bound of the desired pitch `theta_d` [rad]. Paper: 0.4.
    pub pitch_max_rad: f64,
    /// Lower bound of the mass-normalized thrust `T` [m/s^2]. Paper: 0.
    pub thrust_min_mps2: f64,
    /// Upper bound of the mass-normalized thrust `T` [m/s^2]. Spec: 2 g = 19.6.
    pub thrust_max_mps2: f64,
}

impl Default for OcpSettings {
    fn default() -> Self {
        OcpSettings {
            horizon: 40,
            sample_time_s: 0.05,
            weight_altitude: 10.0,
            weight_velocity: [5.0; 3],
            weight_input: [20.0; 3],
            weight_input_rate: [20.0; 3],
            roll_min_rad: -0.4,
            roll_max_rad: 0.4,
            pitch_min_rad: -0.4,
            pitch_max_rad: 0.4,
            thrust_min_mps2: 0.0,
            thrust_max_mps2: 2.0 * 9.8,
        }
    }
}

impl OcpSettings {
    /// Key table of `[ocp]` (see [`crate::settings_doc`]).
    #[rustfmt::skip]
    pub const KEY_DOCS: &'static [KeyDoc] = &[
        key("horizon", "steps", Allowed::Integer { min: 1, max: 1000 }, "Prediction horizon `N` (Table 2)"),
        key("sample_time_s", "s", POSITIVE, "Sample time `Ts` of the OCP and of the control loop (Table 2)"),
        key("weight_altitude", "-", NON_NEGATIVE, "Altitude weight `Q_z` (Table 2)"),
        key("weight_velocity", "-", NON_NEGATIVE, "Velocity weights `Q_v = [Q_vx, Q_vy, Q_vz]` (Table 2)"),
        key("weight_input", "-", NON_NEGATIVE, "Actuation weights `Q_u` toward `u_r = [0, 0, g]` (Table 2)"),
        key("weight_input_rate", "-", NON_NEGATIVE, "Actuation-rate weights `Q_du` (Table 2)"),
        key("roll_min_rad", "rad", Allowed::Rule("finite, <= `ocp.roll_max_rad`"), "Lower bound of the desired roll `phi_d`"),
        key("roll_max_rad", "rad", Allowed::Rule("finite, >= `ocp.roll_min_rad`"), "Upper bound of the desired roll `phi_d`"),
        key("pitch_min_rad", "rad", Allowed::Rule("finite, <= `ocp.pitch_max_rad`"), "Lower bound of the desired pitch `theta_d`"),
        key("pitch_max_rad", "rad", Allowed::Rule("finite, >= `ocp.pitch_min_rad`"), "Upper bound of the desired pitch `theta_d`"),
        key("thrust_min_mps2", "m/s^2", Allowed::Rule("finite, <= `ocp.thrust_max_mps2`"), "Lower bound of the mass-normalized thrust `T`"),
        key("thrust_max_mps2", "m/s^2", Allowed::Rule("finite, >= `ocp.thrust_min_mps2`"), "Upper bound of the mass-normalized thrust `T` (the spec's 2 g)"),
    ];

    /// Checks every field; names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.horizon == 0 || self.horizon > 1000 {
            return Err(ConfigError::bad(
                "ocp.horizon",
                format!("must be in 1..=1000, got {}", self.horizon),
            ));
        }
        check_positive("ocp.sample_time_s", self.sample_time_s)?;
        check_non_negative("ocp.weight_altitude", self.weight_altitude)?;
        for i in 0..3 {
            check_non_negative(&format!("ocp.weight_velocity[{i}]"), self.weight_velocity[i])?;
            check_non_negative(&format!("ocp.weight_input[{i}]"), self.weight_input[i])?;
            check_non_negative(&format!("ocp.weight_input_rate[{i}]"), self.weight_input_rate[i])?;
        }
        check_bounds(
            "ocp.roll_min_rad",
            self.roll_min_rad,
            "ocp.roll_max_rad",
            self.roll_max_rad,
        )?;
        check_bounds(
            "ocp.pitch_min_rad",
            self.pitch_min_rad,
            "ocp.pitch_max_rad",
            self.pitch_max_rad,
        )?;
        check_bounds(
            "ocp.thrust_min_mps2",
            self.thrust_min_mps2,
            "ocp.thrust_max_mps2",
            self.thrust_max_mps2,
        )?;
        Ok(())
    }

    /// Lower input bound `[phi_d, theta_d, T]`.
    pub fn input_min(&self) -> [f64; NU] {
        [self.roll_min_rad, self.pitch_min_rad, self.thrust_min_mps2]
    }

    /// Upper input bound `[phi_d, theta_d, T]`.
    pub fn input_max(&self) -> [f64; NU] {
        [self.roll_max_rad, self.pitch_max_rad, self.thrust_max_mps2]
    }

    /// Number of decision variables, `3 N`.
    pub fn n_decision(&self) -> usize {
        NU * self.horizon
    }

    /// Number of collision constraints, `5 N`.
    pub fn n_constraints(&self) -> usize {
        N_OBSTACLES * self.horizon
    }
}

/// Per-solve parameters `p` (spec "State, input, parameters"): not settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OcpParams {
    /// Measured state `x0 = [z, vx, vy, vz, phi, theta, dxp, dxm, dyp, dym, dzp]`.
    pub x0: [f64; NX],
    /// Altitude reference `z_r` [m].
    pub z_ref_m: f64,
    /// Body-frame forward velocity reference `vx_r` [m/s].
    pub vx_ref_mps: f64,
    /// Body-frame lateral velocity reference `vy_r` [m/s].
    pub vy_ref_mps: f64,
    /// Previously applied input `u_prev = u_{-1}`.
    pub u_prev: [f64; NU],
    /// Safety distance `d_s` [m].
    pub safety_distance_m: f64,
}

impl OcpParams {
    /// From the anchors' vector `p = [x0 (11), z_r, vx_r, vy_r, u_prev (3), d_s]` (18).
    pub fn from_vector(p: &[f64; 18]) -> Self {
        let mut x0 = [0.0; NX];
        x0.copy_from_slice(&p[0..NX]);
        OcpParams {
            x0,
            z_ref_m: p[11],
            vx_ref_mps: p[12],
            vy_ref_mps: p[13],
            u_prev: [p[14], p[15], p[16]],
            safety_distance_m: p[17],
        }
    }

    /// The anchors' vector form (inverse of [`OcpParams::from_vector`]).
    pub fn to_vector(&self) -> [f64; 18] {
        let mut p = [0.0; 18];
        p[0..NX].copy_from_slice(&self.x0);
        p[11] = self.z_ref_m;
        p[12] = self.vx_ref_mps;
        p[13] = self.vy_ref_mps;
        p[14..17].copy_from_slice(&self.u_prev);
        p[17] = self.safety_distance_m;
        p
    }

    /// Names the first non-finite entry, if any (`x0[3]`, `z_ref_m`, ...).
    pub fn first_non_finite(&self) -> Option<String> {
        first_non_finite_entry(
            &self.x0,
            &self.u_prev,
            &[
                ("z_ref_m", self.z_ref_m),
                ("vx_ref_mps", self.vx_ref_mps),
                ("vy_ref_mps", self.vy_ref_mps),
                ("safety_distance_m", self.safety_distance_m),
            ],
        )
    }
}

/// The OCP with its rollout workspace. Built once; no method allocates.
#[derive(Debug, Clone)]
pub struct Ocp {
    /// Prediction model.
    pub model: ModelSettings,
    /// Horizon, weights, bounds.
    pub settings: OcpSettings,
    /// States `x_0..x_N` of the last rollout.
    xs: Vec<[f64; NX]>,
    /// Per-constraint scale `w_i > 0` used in the penalty terms (`w_i g_i`); all ones unless
    /// set by [`Ocp::set_constraint_scale`].
    scale: Vec<f64>,
}

impl Ocp {
    /// Allocates the workspace for `settings.horizon` stages.
    pub fn new(model: &ModelSettings, settings: &OcpSettings) -> Self {
        Ocp {
            model: model.clone(),
            settings: settings.clone(),
            xs: vec![[0.0; NX]; settings.horizon + 1],
            scale: vec![1.0; settings.n_constraints()],
        }
    }

    /// Jacobian `d g / d u` (5N x 3N, row-major) at `u` by central differences.
    /// Allocates: for set-up (preconditioning), not for the solve loop.
    pub fn constraint_jacobian(&mut self, p: &OcpParams, u: &[f64]) -> Vec<f64> {
        let n = self.settings.n_decision();
        let m = self.settings.n_constraints();
        let mut u = u.to_vec();
        let (mut g_plus, mut g_minus) = (vec![0.0; m], vec![0.0; m]);
        let mut jac = vec![0.0; m * n];
        let h = 1e-6;
        for k in 0..n {
            let u_k = u[k];
            u[k] = u_k + h;
            self.constraints(p, &u, &mut g_plus);
            u[k] = u_k - h;
            self.constraints(p, &u, &mut g_minus);
            u[k] = u_k;
            for i in 0..m {
                jac[i * n + k] = (g_plus[i] - g_minus[i]) / (2.0 * h);
            }
        }
        jac
    }

    /// Sets the per-constraint scales `w_i > 0` used in the penalty terms (`w_i g_i`).
    /// Scaling a constraint by a positive number changes neither the feasible set nor the
    /// optimum: it is a preconditioner. Values that are not finite and positive are ignored.
    pub fn set_constraint_scale(&mut self, scale: &[f64]) {
        for (w, s) in self.scale.iter_mut().zip(scale) {
            if s.is_finite() && *s > 0.0 {
                *w = *s;
            }
        }
    }

    /// The per-constraint scales `w` (5N).
    pub fn constraint_scale(&self) -> &[f64] {
        &self.scale
    }

    /// Horizon `N`.
    pub fn horizon(&self) -> usize {
        self.settings.horizon
    }

    /// The hover input `u_r = [0, 0, g]` repeated over the horizon.
    pub fn hover_guess(&self, u: &mut [f64]) {
        for uj in u.chunks_exact_mut(NU) {
            uj.copy_from_slice(&self.input_reference());
        }
    }

    /// The actuation reference `u_r = [0, 0, g]` ([`crate::model::hover_input`]).
    pub fn input_reference(&self) -> [f64; NU] {
        crate::model::hover_input(&self.model)
    }

    /// States of the last rollout, `x_0..x_N`.
    pub fn states(&self) -> &[[f64; NX]] {
        &self.xs
    }

    /// Rolls the Euler model out from `p.x0` under `u` into the workspace.
    pub fn rollout(&mut self, p: &OcpParams, u: &[f64]) {
        let ts = self.settings.sample_time_s;
        self.xs[0] = p.x0;
        for j in 0..self.settings.horizon {
            let uj = [u[NU * j], u[NU * j + 1], u[NU * j + 2]];
            self.xs[j + 1] = euler_step(&self.model, ts, &self.xs[j], &uj);
        }
    }

    /// Constraint value `g_{j,a}` from the current rollout.
    #[inline]
    fn g_at(&self, p: &OcpParams, j: usize, a: usize) -> f64 {
        let (comp, sign) = OBSTACLE_RATE[a];
        p.safety_distance_m
            - self.xs[j][idx::D0 + a]
            - sign * self.xs[j + 1][comp] * self.settings.sample_time_s
    }

    /// Cost `J(u)` of the current rollout.
    fn cost_of_rollout(&self, p: &OcpParams, u: &[f64]) -> f64 {
        let refs = Tracking {
            z_ref_m: p.z_ref_m,
            vx_ref_mps: p.vx_ref_mps,
            vy_ref_mps: p.vy_ref_mps,
            u_prev: p.u_prev,
        };
        tracking_cost(&self.settings, &self.input_reference(), &refs, &self.xs, u)
    }

    /// Cost `J(u)`.
    pub fn cost(&mut self, p: &OcpParams, u: &[f64]) -> f64 {
        self.rollout(p, u);
        self.cost_of_rollout(p, u)
    }

    /// The 5N constraint values `g` (stage-major, a = x+, x-, y+, y-, z+) into `g`.
    pub fn constraints(&mut self, p: &OcpParams, u: &[f64], g: &mut [f64]) {
        self.rollout(p, u);
        for j in 0..self.settings.horizon {
            for a in 0..N_OBSTACLES {
                g[N_OBSTACLES * j + a] = self.g_at(p, j, a);
            }
        }
    }

    /// Cost and maximum violation `max(0, max g)` [m] of `u`, in one rollout.
    pub fn cost_and_violation(&mut self, p: &OcpParams, u: &[f64]) -> (f64, f64) {
        self.rollout(p, u);
        let cost = self.cost_of_rollout(p, u);
        let mut viol: f64 = 0.0;
        for j in 0..self.settings.horizon {
            for a in 0..N_OBSTACLES {
                viol = viol.max(self.g_at(p, j, a));
            }
        }
        (cost, viol)
    }

    /// Augmented cost `psi(u) = J(u) + (c/2) sum_i max(0, w_i g_i + y_i/c)^2` and its exact
    /// gradient into `grad` (reverse sweep through the Euler rollout).
    ///
    /// `y = None` is the penalty method's `J + (c/2) ||max(0, g)||^2` (OpEn's F2 form);
    /// `c = 0` with `y = None` gives the plain cost and its gradient.
    pub fn augmented_cost_grad(
        &mut self,
        p: &OcpParams,
        u: &[f64],
        penalty: f64,
        multipliers: Option<&[f64]>,
        grad: &mut [f64],
    ) -> f64 {
        let value = self.augmented_cost(p, u, penalty, multipliers);
        self.backward(p, u, penalty, multipliers, grad);
        value
    }

    /// Augmented cost `psi(u)` alone (see [`Ocp::augmented_cost_grad`]).
    pub fn augmented_cost(
        &mut self,
        p: &OcpParams,
        u: &[f64],
        penalty: f64,
        multipliers: Option<&[f64]>,
    ) -> f64 {
        self.rollout(p, u);
        let mut value = self.cost_of_rollout(p, u);
        if penalty > 0.0 {
            let mut sum = 0.0;
            for j in 0..self.settings.horizon {
                for a in 0..N_OBSTACLES {
                    let m = self.shifted_g(p, j, a, penalty, multipliers).max(0.0);
                    sum += m * m;
                }
            }
            value += 0.5 * penalty * sum;
        }
        value
    }

    /// `w_{j,a} g_{j,a} + y_{j,a} / c`.
    #[inline]
    fn shifted_g(&self, p: &OcpParams, j: usize, a: usize, penalty: f64, multipliers: Option<&[f64]>) -> f64 {
        let i = N_OBSTACLES * j + a;
        let g = self.scale[i] * self.g_at(p, j, a);
        match multipliers {
            Some(y) => g + y[i] / penalty,
            None => g,
        }
    }

    /// Reverse sweep over the rollout in the workspace (which must be that of `u`).
    fn backward(
        &self,
        p: &OcpParams,
        u: &[f64],
        penalty: f64,
        multipliers: Option<&[f64]>,
        grad: &mut [f64],
    ) {
        let s = &self.settings;
        let ts = s.sample_time_s;
        let n = s.horizon;
        let ur = self.input_reference();
        let vr = [p.vx_ref_mps, p.vy_ref_mps, 0.0];
        // lam holds dpsi/dx_{j+1}, built from later stages first.
        let mut lam = [0.0; NX];
        for j in (0..n).rev() {
            let x = &self.xs[j + 1];
            lam[idx::Z] += 2.0 * s.weight_altitude * (x[idx::Z] - p.z_ref_m);
            for i in 0..3 {
                lam[idx::VX + i] += 2.0 * s.weight_velocity[i] * (x[idx::VX + i] - vr[i]);
            }
            // stage-j constraints: velocity part at x_{j+1}, distance part at x_j (kept aside)
            let mut dist_part = [0.0; N_OBSTACLES];
            if penalty > 0.0 {
                for (a, part) in dist_part.iter_mut().enumerate() {
                    let m = penalty
                        * self.shifted_g(p, j, a, penalty, multipliers).max(0.0)
                        * self.scale[N_OBSTACLES * j + a];
                    if m > 0.0 {
                        let (comp, sign) = OBSTACLE_RATE[a];
                        lam[comp] -= ts * sign * m;
                        *part = -m;
                    }
                }
            }
            let uj = [u[NU * j], u[NU * j + 1], u[NU * j + 2]];
            let (lam_prev, bu) = euler_step_adjoint(&self.model, ts, &self.xs[j], &uj, &lam);
            for i in 0..NU {
                let prev = if j == 0 { p.u_prev[i] } else { u[NU * (j - 1) + i] };
                let mut gi =
                    2.0 * s.weight_input[i] * (uj[i] - ur[i]) + 2.0 * s.weight_input_rate[i] * (uj[i] - prev);
                if j + 1 < n {
                    gi -= 2.0 * s.weight_input_rate[i] * (u[NU * (j + 1) + i] - uj[i]);
                }
                grad[NU * j + i] = gi + bu[i];
            }
            lam = lam_prev;
            for a in 0..N_OBSTACLES {
                lam[idx::D0 + a] += dist_part[a];
            }
        }
    }
}

/// The references of the cost (docs/ocp.md "Cost"): `z_r`, `vx_r`, `vy_r` and `u_prev`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Tracking {
    pub(crate) z_ref_m: f64,
    pub(crate) vx_ref_mps: f64,
    pub(crate) vy_ref_mps: f64,
    pub(crate) u_prev: [f64; NU],
}

/// The cost `J(u)` of a rollout `xs = x_0..x_N` (only the core entries `z, vx, vy, vz` are
/// read): the one implementation of docs/ocp.md "Cost", shared by [`Ocp`] and
/// [`planes::PlanesOcp`].
pub(crate) fn tracking_cost(
    s: &OcpSettings,
    ur: &[f64; NU],
    refs: &Tracking,
    xs: &[[f64; NX]],
    u: &[f64],
) -> f64 {
    let vr = [refs.vx_ref_mps, refs.vy_ref_mps, 0.0];
    let mut cost = 0.0;
    for j in 0..s.horizon {
        let x = &xs[j + 1];
        let dz = x[idx::Z] - refs.z_ref_m;
        cost += s.weight_altitude * dz * dz;
        for i in 0..3 {
            let dv = x[idx::VX + i] - vr[i];
            cost += s.weight_velocity[i] * dv * dv;
            let uji = u[NU * j + i];
            let prev = if j == 0 {
                refs.u_prev[i]
            } else {
                u[NU * (j - 1) + i]
            };
            cost += s.weight_input[i] * (uji - ur[i]).powi(2) + s.weight_input_rate[i] * (uji - prev).powi(2);
        }
    }
    cost
}

/// Shifts a solution one stage earlier for warm start; the last input is repeated.
pub fn shift_warm_start(u: &mut [f64]) {
    let n = u.len();
    if n >= 2 * NU {
        u.copy_within(NU.., 0);
        let (head, tail) = u.split_at_mut(n - NU);
        tail.copy_from_slice(&head[n - 2 * NU..]);
    }
}

/// Projects `u` onto the input box, stage by stage.
pub fn project_to_box(settings: &OcpSettings, u: &mut [f64]) {
    let lo = settings.input_min();
    let hi = settings.input_max();
    for uj in u.chunks_exact_mut(NU) {
        for i in 0..NU {
            uj[i] = uj[i].clamp(lo[i], hi[i]);
        }
    }
}
/// The first non-finite entry of a parameter vector's common parts (`x0[i]`, `u_prev[i]`,
/// then the named scalars in order): the check both OCPs' parameters share.
pub(crate) fn first_non_finite_entry(
    x0: &[f64],
    u_prev: &[f64],
    named: &[(&'static str, f64)],
) -> Option<String> {
    if let Some(i) = x0.iter().position(|v| !v.is_finite()) {
        return Some(format!("x0[{i}]"));
    }
    if let Some(i) = u_prev.iter().position(|v| !v.is_finite()) {
        return Some(format!("u_prev[{i}]"));
    }
    named
        .iter()
        .find(|(_, v)| !v.is_finite())
        .map(|(name, _)| name.to_string())
}
