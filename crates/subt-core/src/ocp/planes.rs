//! The K-plane OCP of `docs/ocp_planes.md`: the paper's model, cost and input box
//! ([`crate::ocp`]) with the five axis distances replaced by up to [`K_MAX`] constraint rows
//! `(n_r, d_r, s_r)` in the yaw-free levelled body frame, the floor among them.
//!
//! Rows `g_{r,j} = s_r - d_{r,j} + Ts n_r . v_{j+1}` with `d_{r,j+1} = d_{r,j} + Ts (-n_r . v_j)`
//! (the paper's `d_s - d^a_j - ddot^a_{j+1} Ts` with `ddot_r = -n_r . v`), stage-major over the
//! active rows only. The paper's problem is the special case of the five axis normals
//! ([`PlanesParams::from_axes`]); with those unit normals every dot product is exact
//! (`1.0 vx + 0.0 vy + 0.0 vz = vx`) and the arithmetic below is ordered as [`crate::ocp::Ocp`]'s,
//! so both give the same bits (`crates/subt-core/tests/ocp_planes.rs`).
//! [`PlanesOcp`] owns its workspace (sized once for `K_MAX` rows); no method allocates but
//! [`PlanesOcp::new`].

use super::{first_non_finite_entry, tracking_cost, OcpParams, OcpSettings, Tracking};
use crate::model::{euler_step, hover_input, idx, ModelSettings, NU, NX, N_OBSTACLES};

/// Most constraint rows of one stage, floor included: the perception's `PlaneSet` capacity
/// (`crates/subt-core/src/perception/planes.rs`), defined there once.
pub use crate::perception::K_MAX;

/// The floor's normal (docs/ocp_planes.md "Planes").
pub const FLOOR_NORMAL: [f64; 3] = [0.0, 0.0, -1.0];

/// The paper's five axes as normals, in its order x+, x-, y+, y-, z+ ([`crate::model::OBSTACLE_NAMES`]).
pub const AXES_NORMALS: [[f64; 3]; N_OBSTACLES] = [
    [1.0, 0.0, 0.0],
    [-1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, -1.0, 0.0],
    [0.0, 0.0, 1.0],
];

/// Largest accepted `| |n| - 1 |` of a row's normal.
pub const NORMAL_TOLERANCE: f64 = 1e-9;

/// One constraint row: the free side is `n . p < d` for points `p` relative to the vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneRow {
    /// Unit normal, from the vehicle toward the obstacle (levelled body frame, FLU).
    pub normal: [f64; 3],
    /// Distance of the vehicle to the plane at the start, `d_{r,0}` [m].
    pub distance_m: f64,
    /// Safety distance `s_r` [m]: `d_s` for a wall or roof, `d_s_floor` for the floor.
    pub safety_distance_m: f64,
    /// The gentle recovery's ramp (docs/ocp_planes.md "Recovery"): stage `j`'s safety distance
    /// is `min(s_r, a_r + w_r t_{j+1})`; [`SafetyRamp::NONE`] keeps `s_r` (bit for bit).
    pub ramp: SafetyRamp,
}

/// A row's safety distance ramp `s_{r,j} = min(s_r, a_r + w_r t_{j+1})`, `t_{j+1} = (j + 1) Ts`:
/// a row that starts inside `s_r` (or cannot be kept out of it by braking) is pushed back out
/// at the bounded rate `w_r` instead of at once (docs/ocp_planes.md "Recovery").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SafetyRamp {
    /// Offset `a_r` [m] (`+inf`: no ramp).
    pub start_m: f64,
    /// Rate `w_r` [m/s], `>= 0`.
    pub rate_mps: f64,
}

impl SafetyRamp {
    /// No ramp: the safety distance is `s_r` at every stage.
    pub const NONE: SafetyRamp = SafetyRamp {
        start_m: f64::INFINITY,
        rate_mps: 0.0,
    };

    /// True for [`SafetyRamp::NONE`] (or any ramp that starts at `+inf`).
    pub fn is_none(&self) -> bool {
        self.start_m == f64::INFINITY
    }
}

impl Default for SafetyRamp {
    fn default() -> Self {
        Self::NONE
    }
}

impl PlaneRow {
    const UNUSED: PlaneRow = PlaneRow {
        normal: [0.0; 3],
        distance_m: f64::INFINITY,
        safety_distance_m: 0.0,
        ramp: SafetyRamp::NONE,
    };

    /// A row without a ramp.
    pub const fn new(normal: [f64; 3], distance_m: f64, safety_distance_m: f64) -> Self {
        PlaneRow {
            normal,
            distance_m,
            safety_distance_m,
            ramp: SafetyRamp::NONE,
        }
    }

    /// The safety distance at time `t_s` into the horizon: `min(s_r, a_r + w_r t)` (exactly
    /// `s_r` without a ramp: `min(s_r, inf) = s_r`).
    #[inline]
    pub fn safety_at(&self, t_s: f64) -> f64 {
        if self.ramp.is_none() {
            self.safety_distance_m
        } else {
            self.safety_distance_m
                .min(self.ramp.start_m + self.ramp.rate_mps * t_s)
        }
    }

    /// `n . v` in the order every user of the rows follows (exact for axis normals).
    #[inline]
    pub fn along_normal(&self, v: &[f64]) -> f64 {
        self.normal[0] * v[0] + self.normal[1] * v[1] + self.normal[2] * v[2]
    }
}

/// At most [`K_MAX`] rows in a fixed-size array (no allocation); the order is the row order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneRows {
    rows: [PlaneRow; K_MAX],
    len: usize,
}

impl Default for PlaneRows {
    fn default() -> Self {
        Self::new()
    }
}

impl PlaneRows {
    /// No rows.
    pub const fn new() -> Self {
        PlaneRows {
            rows: [PlaneRow::UNUSED; K_MAX],
            len: 0,
        }
    }

    /// Appends a row; `false` (nothing changed) when all `K_MAX` are used.
    pub fn push(&mut self, row: PlaneRow) -> bool {
        if self.len == K_MAX {
            return false;
        }
        self.rows[self.len] = row;
        self.len += 1;
        true
    }

    /// The rows in use.
    pub fn as_slice(&self) -> &[PlaneRow] {
        &self.rows[..self.len]
    }

    /// The rows in use, to change in place.
    pub fn as_mut_slice(&mut self) -> &mut [PlaneRow] {
        &mut self.rows[..self.len]
    }

    /// Number of rows in use.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when no row is in use.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Removes every row.
    pub fn clear(&mut self) {
        *self = Self::new();
    }

    /// The paper's five axes: distances `[x+, x-, y+, y-, z+]` with [`AXES_NORMALS`], all at
    /// safety distance `d_s`.
    pub fn paper_axes(distances_m: &[f64; N_OBSTACLES], d_s_m: f64) -> Self {
        let mut rows = Self::new();
        for (normal, d) in AXES_NORMALS.iter().zip(distances_m) {
            rows.push(PlaneRow::new(*normal, *d, d_s_m));
        }
        rows
    }
}

/// Per-solve parameters of the K-plane OCP (docs/ocp_planes.md "State, input, parameters").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanesParams {
    /// Core start state `[z, vx, vy, vz, phi, theta]`.
    pub x0: [f64; 6],
    /// Altitude reference `z_r` [m].
    pub z_ref_m: f64,
    /// Forward velocity reference `vx_r` [m/s].
    pub vx_ref_mps: f64,
    /// Lateral velocity reference `vy_r` [m/s].
    pub vy_ref_mps: f64,
    /// Previously applied input `u_prev`.
    pub u_prev: [f64; NU],
    /// The constraint rows.
    pub rows: PlaneRows,
}

impl PlanesParams {
    /// The paper's problem `p` as K = 5 axis rows (docs/ocp_planes.md "The paper's five axes").
    pub fn from_axes(p: &OcpParams) -> Self {
        let mut x0 = [0.0; 6];
        x0.copy_from_slice(&p.x0[..6]);
        let mut d = [0.0; N_OBSTACLES];
        d.copy_from_slice(&p.x0[idx::D0..]);
        PlanesParams {
            x0,
            z_ref_m: p.z_ref_m,
            vx_ref_mps: p.vx_ref_mps,
            vy_ref_mps: p.vy_ref_mps,
            u_prev: p.u_prev,
            rows: PlaneRows::paper_axes(&d, p.safety_distance_m),
        }
    }

    /// True when some row starts inside its safety distance (no feasible point); a ramp's
    /// start counts (`min(s_r, a_r)`).
    pub fn starts_inside(&self) -> bool {
        self.rows
            .as_slice()
            .iter()
            .any(|r| r.distance_m < r.safety_at(0.0))
    }

    /// Names the first bad entry: not finite (`x0[3]`, `rows[2].distance_m`, ...), a normal
    /// that is not a unit vector, a negative safety distance.
    pub fn first_invalid(&self) -> Option<String> {
        let common = first_non_finite_entry(
            &self.x0,
            &self.u_prev,
            &[
                ("z_ref_m", self.z_ref_m),
                ("vx_ref_mps", self.vx_ref_mps),
                ("vy_ref_mps", self.vy_ref_mps),
            ],
        );
        if common.is_some() {
            return common;
        }
        for (k, r) in self.rows.as_slice().iter().enumerate() {
            let norm = r.along_normal(&r.normal).sqrt();
            // NaN-safe: a NaN normal is not a unit vector
            if (norm - 1.0).abs().is_nan() || (norm - 1.0).abs() > NORMAL_TOLERANCE {
                return Some(format!("rows[{k}].normal (|n| = {norm})"));
            }
            if !r.distance_m.is_finite() {
                return Some(format!("rows[{k}].distance_m"));
            }
            if !(r.safety_distance_m.is_finite() && r.safety_distance_m >= 0.0) {
                return Some(format!("rows[{k}].safety_distance_m"));
            }
            if r.ramp.start_m.is_nan() || r.ramp.start_m == f64::NEG_INFINITY {
                return Some(format!("rows[{k}].ramp.start_m"));
            }
            if !(r.ramp.rate_mps.is_finite() && r.ramp.rate_mps >= 0.0) {
                return Some(format!("rows[{k}].ramp.rate_mps"));
            }
        }
        None
    }

    fn tracking(&self) -> Tracking {
        Tracking {
            z_ref_m: self.z_ref_m,
            vx_ref_mps: self.vx_ref_mps,
            vy_ref_mps: self.vy_ref_mps,
            u_prev: self.u_prev,
        }
    }
}

/// The K-plane OCP with its rollout workspace (sized for `K_MAX` rows once).
#[derive(Debug, Clone)]
pub struct PlanesOcp {
    /// Prediction model.
    pub model: ModelSettings,
    /// Horizon, weights, bounds.
    pub settings: OcpSettings,
    /// Core states `x_0..x_N` (the model's 11-entry state; its five distance entries stay 0).
    xs: Vec<[f64; NX]>,
    /// Row distances `d_{r,j}`, `j = 0..N`.
    ds: Vec<[f64; K_MAX]>,
}

impl PlanesOcp {
    /// Allocates the workspace for `settings.horizon` stages.
    pub fn new(model: &ModelSettings, settings: &OcpSettings) -> Self {
        PlanesOcp {
            model: model.clone(),
            settings: settings.clone(),
            xs: vec![[0.0; NX]; settings.horizon + 1],
            ds: vec![[0.0; K_MAX]; settings.horizon + 1],
        }
    }

    /// Number of constraint values of `p`: `K N` (K = the rows in use).
    pub fn n_constraints(&self, p: &PlanesParams) -> usize {
        p.rows.len() * self.settings.horizon
    }

    /// Core states of the last rollout.
    pub fn states(&self) -> &[[f64; NX]] {
        &self.xs
    }

    /// Rolls the model and the row distances out from `p` under `u`.
    pub fn rollout(&mut self, p: &PlanesParams, u: &[f64]) {
        let ts = self.settings.sample_time_s;
        let rows = p.rows.as_slice();
        self.xs[0] = [0.0; NX];
        self.xs[0][..6].copy_from_slice(&p.x0);
        for (d, r) in self.ds[0].iter_mut().zip(rows) {
            *d = r.distance_m;
        }
        for j in 0..self.settings.horizon {
            let uj = [u[NU * j], u[NU * j + 1], u[NU * j + 2]];
            self.xs[j + 1] = euler_step(&self.model, ts, &self.xs[j], &uj);
            let v = &self.xs[j][idx::VX..=idx::VZ];
            for (k, row) in rows.iter().enumerate() {
                self.ds[j + 1][k] = self.ds[j][k] + ts * -row.along_normal(v);
            }
        }
    }

    /// Row `k` of stage `j` from the current rollout.
    #[inline]
    fn g_at(&self, rows: &[PlaneRow], j: usize, k: usize) -> f64 {
        let v = &self.xs[j + 1][idx::VX..=idx::VZ];
        let ts = self.settings.sample_time_s;
        rows[k].safety_at(ts * (j + 1) as f64) - self.ds[j][k] + ts * rows[k].along_normal(v)
    }

    /// Cost `J(u)`.
    pub fn cost(&mut self, p: &PlanesParams, u: &[f64]) -> f64 {
        self.rollout(p, u);
        self.cost_of_rollout(p, u)
    }

    fn cost_of_rollout(&self, p: &PlanesParams, u: &[f64]) -> f64 {
        tracking_cost(
            &self.settings,
            &hover_input(&self.model),
            &p.tracking(),
            &self.xs,
            u,
        )
    }

    /// The `K N` constraint values (stage-major, rows in order) into `g[..K N]`.
    pub fn constraints(&mut self, p: &PlanesParams, u: &[f64], g: &mut [f64]) {
        self.rollout(p, u);
        let rows = p.rows.as_slice();
        for j in 0..self.settings.horizon {
            for k in 0..rows.len() {
                g[rows.len() * j + k] = self.g_at(rows, j, k);
            }
        }
    }

    /// Cost and maximum violation `max(0, max g)` [m], in one rollout.
    pub fn cost_and_violation(&mut self, p: &PlanesParams, u: &[f64]) -> (f64, f64) {
        self.rollout(p, u);
        let rows = p.rows.as_slice();
        let mut viol: f64 = 0.0;
        for j in 0..self.settings.horizon {
            for k in 0..rows.len() {
                viol = viol.max(self.g_at(rows, j, k));
            }
        }
        (self.cost_of_rollout(p, u), viol)
    }

    /// Augmented cost `psi(u) = J(u) + (c/2) sum max(0, g + y/c)^2` (as
    /// [`crate::ocp::Ocp::augmented_cost`], unit row scales).
    pub fn augmented_cost(&mut self, p: &PlanesParams, u: &[f64], penalty: f64, y: Option<&[f64]>) -> f64 {
        self.rollout(p, u);
        let mut value = self.cost_of_rollout(p, u);
        if penalty > 0.0 {
            let rows = p.rows.as_slice();
            let mut sum = 0.0;
            for j in 0..self.settings.horizon {
                for k in 0..rows.len() {
                    let m = self.shifted_g(rows, j, k, penalty, y).max(0.0);
                    sum += m * m;
                }
            }
            value += 0.5 * penalty * sum;
        }
        value
    }

    /// `psi(u)` and its exact gradient into `grad` (reverse sweep; see [`Self::augmented_cost`]).
    pub fn augmented_cost_grad(
        &mut self,
        p: &PlanesParams,
        u: &[f64],
        penalty: f64,
        y: Option<&[f64]>,
        grad: &mut [f64],
    ) -> f64 {
        let value = self.augmented_cost(p, u, penalty, y);
        self.backward(p, u, penalty, y, grad);
        value
    }

    #[inline]
    fn shifted_g(&self, rows: &[PlaneRow], j: usize, k: usize, penalty: f64, y: Option<&[f64]>) -> f64 {
        let g = self.g_at(rows, j, k);
        match y {
            Some(y) => g + y[rows.len() * j + k] / penalty,
            None => g,
        }
    }

    /// Reverse sweep over the rollout in the workspace (which must be that of `u`); the
    /// arithmetic of [`crate::ocp::Ocp`]'s sweep with the distance costates `mu_r` per row.
    fn backward(&self, p: &PlanesParams, u: &[f64], penalty: f64, y: Option<&[f64]>, grad: &mut [f64]) {
        let s = &self.settings;
        let ts = s.sample_time_s;
        let n = s.horizon;
        let rows = p.rows.as_slice();
        let ur = hover_input(&self.model);
        let vr = [p.vx_ref_mps, p.vy_ref_mps, 0.0];
        let mut lam = [0.0; NX];
        let mut mu = [0.0; K_MAX];
        for j in (0..n).rev() {
            let x = &self.xs[j + 1];
            lam[idx::Z] += 2.0 * s.weight_altitude * (x[idx::Z] - p.z_ref_m);
            for i in 0..3 {
                lam[idx::VX + i] += 2.0 * s.weight_velocity[i] * (x[idx::VX + i] - vr[i]);
            }
            let mut dist_part = [0.0; K_MAX];
            if penalty > 0.0 {
                for k in 0..rows.len() {
                    let m = penalty * self.shifted_g(rows, j, k, penalty, y).max(0.0);
                    if m > 0.0 {
                        for c in 0..3 {
                            lam[idx::VX + c] += ts * rows[k].normal[c] * m;
                        }
                        dist_part[k] = -m;
                    }
                }
            }
            let uj = [u[NU * j], u[NU * j + 1], u[NU * j + 2]];
            let (lam_prev, bu) = step_adjoint(&self.model, ts, &self.xs[j], &uj, &lam, rows, &mu);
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
            for k in 0..rows.len() {
                mu[k] += dist_part[k];
            }
        }
    }
}

/// [`crate::model::euler_step_adjoint`] with the distance costates `mu` of the rows in
/// place of the five axis entries `lam[6..11]`: `d_r' = -n_r . v` feeds `-n_r mu_r` into the
/// velocity rows, summed in row order after the drag term (the axes' `-lam[6] + lam[7]`).
/// The distance costates pass through unchanged (`d_r` does not depend on `d_r`'s rate), so
/// only the core entries of the returned costate are meaningful.
#[inline]
fn step_adjoint(
    m: &ModelSettings,
    ts_s: f64,
    x: &[f64; NX],
    u: &[f64; NU],
    lam: &[f64; NX],
    rows: &[PlaneRow],
    mu: &[f64; K_MAX],
) -> ([f64; NX], [f64; NU]) {
    let (sphi, cphi) = x[idx::PHI].sin_cos();
    let (sth, cth) = x[idx::THETA].sin_cos();
    let t = u[2];
    let [ax, ay, az] = m.drag_per_s;
    let mut ax_t = *lam;
    let mut dv = [
        -ax * lam[idx::VX],
        -ay * lam[idx::VY],
        lam[idx::Z] - az * lam[idx::VZ],
    ];
    for (c, dvc) in dv.iter_mut().enumerate() {
        for (r, mur) in rows.iter().zip(mu) {
            *dvc += -r.normal[c] * mur;
        }
    }
    ax_t[idx::VX] += ts_s * dv[0];
    ax_t[idx::VY] += ts_s * dv[1];
    ax_t[idx::VZ] += ts_s * dv[2];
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
