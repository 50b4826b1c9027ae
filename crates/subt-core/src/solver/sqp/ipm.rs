//! The outer loop: a primal-dual interior-point SQP on the single-shooting OCP, one Riccati
//! factorization per iteration (each SQP step takes one Mehrotra predictor-corrector step of
//! its QP, then re-linearizes at the rolled-out iterate).
//!
//! Rows, per stage `j`: the five collision constraints `g_{j,a}(u) + t_{j,a} = 0`, `t >= 0`,
//! with multipliers `z_{j,a}`, and the six input bounds `lo - u_j + t = 0`, `u_j - hi + t = 0`.
//! In the soft mode (start already inside `d_s`) a collision row is `g + t - z / rho = 0`,
//! which is the KKT system of the anchors' soft problem `J + (rho/2) sum s^2, g <= s` with the
//! soft slack `s = z / rho` eliminated.
//!
//! Newton step: the rows are eliminated stage by stage (`dz = D (C d + r~)`,
//! `D = 1 / (t / z + 1 / rho)`), which adds `C^T D C` to the stage Hessians; every collision row
//! of axis `c` is `+-h_c` ([`super::linear::StageLin::axis_row`]), so this is three rank-one
//! updates per stage. The Hessian is the cost's (exact: the cost is quadratic in `(xi, u)`)
//! plus, with `exact_hessian`, the thrust-direction curvature weighted by the costates.

use std::time::Instant;

use super::linear::{StageLin, StepConstants, NR, RPHI, RTH, RUP, RV, RZ};
use super::riccati::{Riccati, StageQp};
use super::settings::SqpSettings;
use crate::config::Settings;
use crate::model::{euler_step, idx, ModelSettings, NU, NX, N_OBSTACLES, OBSTACLE_RATE};
use crate::ocp::{project_to_box, Ocp, OcpParams, OcpSettings};
use crate::solver::{SolveReport, SolveStatus, Solver, SolverError};

/// Axis (0 = x, 1 = y, 2 = z) of each obstacle row.
const AXIS: [usize; N_OBSTACLES] = [0, 0, 1, 1, 2];
/// Number of box rows per stage: `lo_0..lo_2, hi_0..hi_2`.
const NBOX: usize = 2 * NU;

/// Slacks and multipliers of all rows (one entry per stage).
#[derive(Debug, Clone)]
struct Duals {
    t: Vec<[f64; N_OBSTACLES]>,
    z: Vec<[f64; N_OBSTACLES]>,
    tb: Vec<[f64; NBOX]>,
    zb: Vec<[f64; NBOX]>,
}

impl Duals {
    fn new(n: usize) -> Self {
        Duals {
            t: vec![[0.0; N_OBSTACLES]; n],
            z: vec![[0.0; N_OBSTACLES]; n],
            tb: vec![[0.0; NBOX]; n],
            zb: vec![[0.0; NBOX]; n],
        }
    }

    fn copy_from(&mut self, o: &Duals) {
        self.t.copy_from_slice(&o.t);
        self.z.copy_from_slice(&o.z);
        self.tb.copy_from_slice(&o.tb);
        self.zb.copy_from_slice(&o.zb);
    }

    /// Shifts one stage earlier; the last stage is repeated.
    fn shift(&mut self) {
        fn sh<T: Copy>(v: &mut [T]) {
            if v.len() >= 2 {
                v.copy_within(1.., 0);
                let n = v.len();
                v[n - 1] = v[n - 2];
            }
        }
        sh(&mut self.t);
        sh(&mut self.z);
        sh(&mut self.tb);
        sh(&mut self.zb);
    }
}

/// How one run of the interior-point loop ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum RunEnd {
    Converged,
    MaxIterations,
    OutOfTime,
    Failed,
}

/// The `sqp` backend: Riccati-based primal-dual interior-point SQP (see the module docs).
/// Workspace built once in [`SqpSolver::new`]; `solve` allocates nothing.
pub struct SqpSolver {
    settings: SqpSettings,
    model: ModelSettings,
    ocp_settings: OcpSettings,
    consts: StepConstants,
    n: usize,
    ocp: Ocp,
    lo: [f64; NU],
    hi: [f64; NU],
    u_ref: [f64; NU],
    xs: Vec<[f64; NX]>,
    g: Vec<[f64; N_OBSTACLES]>,
    lin: Vec<StageLin>,
    /// Axis rows `h_c` (state part) and their thrust coefficients, per stage.
    hx: Vec<[[f64; NR]; 3]>,
    hu: Vec<[f64; 3]>,
    /// Partial gradients of the Lagrangian at each stage (state, input).
    lq: Vec<[f64; NR]>,
    lr: Vec<[f64; 3]>,
    lq_n: [f64; NR],
    qp: Vec<StageQp>,
    q_n: [[f64; NR]; NR],
    /// Elimination weights `D` of the rows.
    d: Vec<[f64; N_OBSTACLES]>,
    db: Vec<[f64; NBOX]>,
    ric: Riccati,
    du: Vec<[f64; NU]>,
    dx: Vec<[f64; NR]>,
    cur: Duals,
    step: Duals,
    aff: Duals,
    prev: Duals,
    have_prev: bool,
    u_entry: Vec<f64>,
    /// Soft mode's `1 / rho` (0 in the hard mode).
    inv_rho: f64,
    last_iterations: usize,
}

impl SqpSolver {
    /// Builds the solver and its workspace for `settings` (assumed validated).
    pub fn new(settings: &Settings) -> Self {
        let n = settings.ocp.horizon;
        let m = &settings.model;
        let o = &settings.ocp;
        let ts = o.sample_time_s;
        let consts = StepConstants {
            ts_s: ts,
            vel_decay: [
                1.0 - ts * m.drag_per_s[0],
                1.0 - ts * m.drag_per_s[1],
                1.0 - ts * m.drag_per_s[2],
            ],
            att_decay: [-ts / m.tau_roll_s, -ts / m.tau_pitch_s],
            att_gain: [ts * m.gain_roll / m.tau_roll_s, ts * m.gain_pitch / m.tau_pitch_s],
        };
        let mut q_n = [[0.0; NR]; NR];
        q_n[RZ][RZ] = 2.0 * o.weight_altitude;
        for i in 0..3 {
            q_n[RV + i][RV + i] = 2.0 * o.weight_velocity[i];
        }
        SqpSolver {
            settings: settings.solver.sqp.clone(),
            model: m.clone(),
            ocp_settings: o.clone(),
            consts,
            n,
            ocp: Ocp::new(m, o),
            lo: o.input_min(),
            hi: o.input_max(),
            u_ref: [0.0, 0.0, m.gravity_mps2],
            xs: vec![[0.0; NX]; n + 1],
            g: vec![[0.0; N_OBSTACLES]; n],
            lin: vec![StageLin::default(); n],
            hx: vec![[[0.0; NR]; 3]; n],
            hu: vec![[0.0; 3]; n],
            lq: vec![[0.0; NR]; n],
            lr: vec![[0.0; 3]; n],
            lq_n: [0.0; NR],
            qp: vec![StageQp::default(); n],
            q_n,
            d: vec![[0.0; N_OBSTACLES]; n],
            db: vec![[0.0; NBOX]; n],
            ric: Riccati::new(n),
            du: vec![[0.0; NU]; n],
            dx: vec![[0.0; NR]; n + 1],
            cur: Duals::new(n),
            step: Duals::new(n),
            aff: Duals::new(n),
            prev: Duals::new(n),
            have_prev: false,
            u_entry: vec![0.0; NU * n],
            inv_rho: 0.0,
            last_iterations: 0,
        }
    }

    /// Forgets the previous solve's multipliers: the next solve starts cold.
    pub fn reset(&mut self) {
        self.have_prev = false;
    }

    /// Rolls out `u` from `p.x0` and evaluates the collision rows `g`.
    fn rollout(&mut self, p: &OcpParams, u: &[f64]) {
        let ts = self.consts.ts_s;
        self.xs[0] = p.x0;
        for j in 0..self.n {
            let uj = [u[NU * j], u[NU * j + 1], u[NU * j + 2]];
            self.xs[j + 1] = euler_step(&self.model, ts, &self.xs[j], &uj);
            for a in 0..N_OBSTACLES {
                let (comp, sign) = OBSTACLE_RATE[a];
                self.g[j][a] =
                    p.safety_distance_m - self.xs[j][idx::D0 + a] - sign * self.xs[j + 1][comp] * ts;
            }
        }
    }

    /// Box row values `lo - u` and `u - hi` of stage `j`.
    #[inline]
    fn box_rows(&self, u: &[f64], j: usize) -> [f64; NBOX] {
        let mut r = [0.0; NBOX];
        for i in 0..NU {
            r[i] = self.lo[i] - u[NU * j + i];
            r[NU + i] = u[NU * j + i] - self.hi[i];
        }
        r
    }

    /// Cold slacks and multipliers at the current rollout.
    fn init_cold(&mut self, u: &[f64]) {
        let mu0 = self.settings.initial_barrier;
        for j in 0..self.n {
            for a in 0..N_OBSTACLES {
                let t = (-self.g[j][a]).max(1.0);
                self.cur.t[j][a] = t;
                self.cur.z[j][a] = mu0 / t;
            }
            let b = self.box_rows(u, j);
            for k in 0..NBOX {
                let t = (-b[k]).max(1e-3);
                self.cur.tb[j][k] = t;
                self.cur.zb[j][k] = mu0 / t;
            }
        }
    }

    /// Warm slacks and multipliers: the previous ones shifted a stage, slacks re-fitted to the
    /// new rollout where it is strictly feasible.
    fn init_warm(&mut self, u: &[f64]) {
        self.cur.copy_from(&self.prev);
        self.cur.shift();
        let mu = self.settings.warm_barrier;
        let tmin = mu.sqrt();
        for j in 0..self.n {
            for a in 0..N_OBSTACLES {
                let t = (-self.g[j][a]).max(tmin);
                self.cur.t[j][a] = t;
                self.cur.z[j][a] = self.cur.z[j][a].max(mu / t);
            }
            let b = self.box_rows(u, j);
            for k in 0..NBOX {
                let t = (-b[k]).max(1e-3 * tmin);
                self.cur.tb[j][k] = t;
                self.cur.zb[j][k] = self.cur.zb[j][k].max(mu / t);
            }
        }
    }

    /// Linearizes at the current rollout, fills the Lagrangian's partial gradients, the
    /// costates and the reduced gradient; returns `(||grad_u L||_inf, J)`.
    fn linearize(&mut self, p: &OcpParams, u: &[f64]) -> (f64, f64) {
        let s = &self.ocp_settings;
        let n = self.n;
        let vr = [p.vx_ref_mps, p.vy_ref_mps, 0.0];
        let mut cost = 0.0;
        for j in 0..n {
            let x = &self.xs[j];
            let uj = [u[NU * j], u[NU * j + 1], u[NU * j + 2]];
            self.lin[j] = StageLin::new(&self.consts, x[idx::PHI], x[idx::THETA], uj[2]);
            for c in 0..3 {
                let (h, hu) = self.lin[j].axis_row(&self.consts, c);
                self.hx[j][c] = h;
                self.hu[j][c] = hu;
            }
            let up = if j == 0 {
                p.u_prev
            } else {
                [u[NU * (j - 1)], u[NU * (j - 1) + 1], u[NU * (j - 1) + 2]]
            };
            let mut lq = [0.0; NR];
            let mut lr = [0.0; NU];
            if j > 0 {
                let dz = x[idx::Z] - p.z_ref_m;
                lq[RZ] = 2.0 * s.weight_altitude * dz;
                cost += s.weight_altitude * dz * dz;
                for i in 0..3 {
                    let dv = x[idx::VX + i] - vr[i];
                    lq[RV + i] = 2.0 * s.weight_velocity[i] * dv;
                    cost += s.weight_velocity[i] * dv * dv;
                }
            }
            for i in 0..NU {
                let du = uj[i] - up[i];
                let dr = uj[i] - self.u_ref[i];
                lq[RUP + i] = -2.0 * s.weight_input_rate[i] * du;
                lr[i] = 2.0 * s.weight_input[i] * dr + 2.0 * s.weight_input_rate[i] * du;
                cost += s.weight_input[i] * dr * dr + s.weight_input_rate[i] * du * du;
                lr[i] += self.cur.zb[j][NU + i] - self.cur.zb[j][i];
            }
            let z = &self.cur.z[j];
            let zsum = [z[1] - z[0], z[3] - z[2], -z[4]];
            for c in 0..3 {
                // g_a = const - s_a h_c, s_a = +-1, so grad g_a = -s_a h_c
                let w = -zsum[c];
                for i in 0..NR {
                    lq[i] += w * self.hx[j][c][i];
                }
                lr[2] += w * self.hu[j][c];
            }
            self.lq[j] = lq;
            self.lr[j] = lr;
        }
        let x = &self.xs[n];
        let mut lqn = [0.0; NR];
        let dz = x[idx::Z] - p.z_ref_m;
        lqn[RZ] = 2.0 * s.weight_altitude * dz;
        cost += s.weight_altitude * dz * dz;
        for i in 0..3 {
            let dv = x[idx::VX + i] - vr[i];
            lqn[RV + i] = 2.0 * s.weight_velocity[i] * dv;
            cost += s.weight_velocity[i] * dv * dv;
        }
        self.lq_n = lqn;
        // reduced gradient by the adjoint sweep (dx uses as costate storage)
        let mut lam = lqn;
        let mut gmax: f64 = 0.0;
        for j in (0..n).rev() {
            self.dx[j + 1] = lam;
            let (atl, btl) = self.lin[j].apply_transpose(&lam);
            for i in 0..NU {
                gmax = gmax.max((self.lr[j][i] + btl[i]).abs());
            }
            let mut nl = [0.0; NR];
            for i in 0..NR {
                nl[i] = self.lq[j][i] + atl[i];
            }
            lam = nl;
        }
        (gmax, cost)
    }

    /// Builds the stage Hessians (cost, curvature, rows' `C^T D C`) and the weights `D`.
    /// Needs the costates of [`Self::linearize`] in `dx`.
    fn build_hessians(&mut self, exact: bool) {
        let s = &self.ocp_settings;
        let n = self.n;
        for j in 0..n {
            let qp = &mut self.qp[j];
            qp.q = [[0.0; NR]; NR];
            qp.s = [[0.0; NR]; 3];
            qp.r = [[0.0; 3]; 3];
            if j > 0 {
                qp.q[RZ][RZ] = 2.0 * s.weight_altitude;
                for i in 0..3 {
                    qp.q[RV + i][RV + i] = 2.0 * s.weight_velocity[i];
                }
            }
            for i in 0..NU {
                qp.q[RUP + i][RUP + i] = 2.0 * s.weight_input_rate[i];
                qp.s[i][RUP + i] = -2.0 * s.weight_input_rate[i];
                qp.r[i][i] = 2.0 * (s.weight_input[i] + s.weight_input_rate[i]);
            }
            let t = &self.cur.t[j];
            let z = &self.cur.z[j];
            let mut dsum = [0.0; 3];
            for a in 0..N_OBSTACLES {
                let d = 1.0 / (t[a] / z[a] + self.inv_rho);
                self.d[j][a] = d;
                dsum[AXIS[a]] += d;
            }
            for (c, &dc) in dsum.iter().enumerate() {
                let h = &self.hx[j][c];
                let hu = self.hu[j][c];
                for i in 0..NR {
                    if h[i] == 0.0 {
                        continue;
                    }
                    let w = dc * h[i];
                    for k in 0..NR {
                        qp.q[i][k] += w * h[k];
                    }
                    qp.s[2][i] += dc * hu * h[i];
                }
                qp.r[2][2] += dc * hu * hu;
            }
            for k in 0..NBOX {
                let d = self.cur.zb[j][k] / self.cur.tb[j][k];
                self.db[j][k] = d;
                qp.r[k % NU][k % NU] += d;
            }
            if exact && j > 0 {
                let lam = &self.dx[j + 1];
                let ts = self.consts.ts_s;
                let mu = [
                    lam[RV] + ts * (z[0] - z[1]),
                    lam[RV + 1] + ts * (z[2] - z[3]),
                    lam[RV + 2] + ts * z[4],
                ];
                let hc = self.lin[j].curvature(ts, &mu);
                qp.q[RPHI][RPHI] += hc[0];
                qp.q[RPHI][RTH] += hc[1];
                qp.q[RTH][RPHI] += hc[1];
                qp.q[RTH][RTH] += hc[2];
                qp.s[2][RPHI] += hc[3];
                qp.s[2][RTH] += hc[4];
            }
        }
    }

    /// Fills the gradients of the Newton system for complementarity targets `target` (rows
    /// `z t - target`), with the affine products added when `corrector`.
    fn build_rhs(&mut self, u: &[f64], sigma_mu: f64, corrector: bool) {
        let n = self.n;
        for j in 0..n {
            let mut qv = self.lq[j];
            let mut rv = self.lr[j];
            let t = &self.cur.t[j];
            let z = &self.cur.z[j];
            let mut wsum = [0.0; 3];
            for a in 0..N_OBSTACLES {
                let rp = self.g[j][a] + t[a] - self.inv_rho * z[a];
                let mut rc = z[a] * t[a] - sigma_mu;
                if corrector {
                    rc += self.aff.t[j][a] * self.aff.z[j][a];
                }
                let rt = rp - rc / z[a];
                // C_a = -s_a h_c; s_a = OBSTACLE_RATE sign
                wsum[AXIS[a]] += -OBSTACLE_RATE[a].1 * self.d[j][a] * rt;
            }
            for c in 0..3 {
                for i in 0..NR {
                    qv[i] += wsum[c] * self.hx[j][c][i];
                }
                rv[2] += wsum[c] * self.hu[j][c];
            }
            let b = self.box_rows(u, j);
            for k in 0..NBOX {
                let (tb, zb) = (self.cur.tb[j][k], self.cur.zb[j][k]);
                let rp = b[k] + tb;
                let mut rc = zb * tb - sigma_mu;
                if corrector {
                    rc += self.aff.tb[j][k] * self.aff.zb[j][k];
                }
                let rt = rp - rc / zb;
                let sign = if k < NU { -1.0 } else { 1.0 };
                rv[k % NU] += sign * self.db[j][k] * rt;
            }
            self.qp[j].qv = qv;
            self.qp[j].rv = rv;
        }
    }

    /// Recovers the row steps from `du`, `dx` into `out`.
    fn recover(&mut self, u: &[f64], sigma_mu: f64, corrector: bool, into_aff: bool) {
        let n = self.n;
        for j in 0..n {
            let mut hd = [0.0; 3];
            for (c, h) in hd.iter_mut().enumerate() {
                let mut v = self.hu[j][c] * self.du[j][2];
                for i in 0..NR {
                    v += self.hx[j][c][i] * self.dx[j][i];
                }
                *h = v;
            }
            let t = self.cur.t[j];
            let z = self.cur.z[j];
            let aff_t = self.aff.t[j];
            let aff_z = self.aff.z[j];
            let out = if into_aff { &mut self.aff } else { &mut self.step };
            for a in 0..N_OBSTACLES {
                let cd = -OBSTACLE_RATE[a].1 * hd[AXIS[a]];
                let rp = self.g[j][a] + t[a] - self.inv_rho * z[a];
                let mut rc = z[a] * t[a] - sigma_mu;
                if corrector {
                    rc += aff_t[a] * aff_z[a];
                }
                let dz = self.d[j][a] * (cd + rp - rc / z[a]);
                out.z[j][a] = dz;
                out.t[j][a] = -rp - cd + self.inv_rho * dz;
            }
            let b = {
                let mut r = [0.0; NBOX];
                for i in 0..NU {
                    r[i] = self.lo[i] - u[NU * j + i];
                    r[NU + i] = u[NU * j + i] - self.hi[i];
                }
                r
            };
            let aff_tb = self.aff.tb[j];
            let aff_zb = self.aff.zb[j];
            let out = if into_aff { &mut self.aff } else { &mut self.step };
            for k in 0..NBOX {
                let (tb, zb) = (self.cur.tb[j][k], self.cur.zb[j][k]);
                let cd = if k < NU {
                    -self.du[j][k]
                } else {
                    self.du[j][k - NU]
                };
                let rp = b[k] + tb;
                let mut rc = zb * tb - sigma_mu;
                if corrector {
                    rc += aff_tb[k] * aff_zb[k];
                }
                let dz = self.db[j][k] * (cd + rp - rc / zb);
                out.zb[j][k] = dz;
                out.tb[j][k] = -rp - cd;
            }
        }
    }

    /// Largest steps in (0, 1] keeping slacks and multipliers at `(1 - tau)` of their value.
    fn step_lengths(&self, st: &Duals, tau: f64) -> (f64, f64) {
        let (mut ap, mut ad) = (1.0f64, 1.0f64);
        for j in 0..self.n {
            for a in 0..N_OBSTACLES {
                if st.t[j][a] < 0.0 {
                    ap = ap.min(-tau * self.cur.t[j][a] / st.t[j][a]);
                }
                if st.z[j][a] < 0.0 {
                    ad = ad.min(-tau * self.cur.z[j][a] / st.z[j][a]);
                }
            }
            for k in 0..NBOX {
                if st.tb[j][k] < 0.0 {
                    ap = ap.min(-tau * self.cur.tb[j][k] / st.tb[j][k]);
                }
                if st.zb[j][k] < 0.0 {
                    ad = ad.min(-tau * self.cur.zb[j][k] / st.zb[j][k]);
                }
            }
        }
        (ap, ad)
    }

    /// Average complementarity, optionally after steps `(ap, ad)` along `st`.
    fn complementarity(&self, st: Option<(&Duals, f64, f64)>) -> f64 {
        let mut sum = 0.0;
        for j in 0..self.n {
            for a in 0..N_OBSTACLES {
                let (mut t, mut z) = (self.cur.t[j][a], self.cur.z[j][a]);
                if let Some((s, ap, ad)) = st {
                    t += ap * s.t[j][a];
                    z += ad * s.z[j][a];
                }
                sum += t * z;
            }
            for k in 0..NBOX {
                let (mut t, mut z) = (self.cur.tb[j][k], self.cur.zb[j][k]);
                if let Some((s, ap, ad)) = st {
                    t += ap * s.tb[j][k];
                    z += ad * s.zb[j][k];
                }
                sum += t * z;
            }
        }
        sum / ((N_OBSTACLES + NBOX) * self.n) as f64
    }

    /// Largest primal residual of the rows [m, or input units for the box].
    fn primal_residual(&self, u: &[f64]) -> f64 {
        let mut r: f64 = 0.0;
        for j in 0..self.n {
            for a in 0..N_OBSTACLES {
                r = r.max((self.g[j][a] + self.cur.t[j][a] - self.inv_rho * self.cur.z[j][a]).abs());
            }
            let b = self.box_rows(u, j);
            for k in 0..NBOX {
                r = r.max((b[k] + self.cur.tb[j][k]).abs());
            }
        }
        r
    }

    /// One run of the interior-point loop from the current `u` and `cur`.
    fn run(&mut self, p: &OcpParams, u: &mut [f64], started: Instant, iters: &mut usize) -> RunEnd {
        let st = self.settings.clone();
        let n = self.n;
        let tau = st.fraction_to_boundary;
        loop {
            let (gmax, cost) = self.linearize(p, u);
            let scale = cost.abs().max(1.0);
            let mu = self.complementarity(None);
            let rp = self.primal_residual(u);
            if !(gmax.is_finite() && mu.is_finite() && rp.is_finite()) {
                return RunEnd::Failed;
            }
            if gmax <= st.tolerance_stationarity * scale / n as f64
                && rp <= st.tolerance_constraint_m
                && mu <= st.tolerance_complementarity * scale
            {
                return RunEnd::Converged;
            }
            if *iters >= st.max_iterations {
                return RunEnd::MaxIterations;
            }
            if st.max_time_us > 0 && started.elapsed().as_micros() as u64 >= st.max_time_us {
                return RunEnd::OutOfTime;
            }
            *iters += 1;
            self.build_hessians(st.exact_hessian);
            if self.ric.factor(&self.lin, &self.qp, &self.q_n).is_err() {
                self.build_hessians(false);
                if self.ric.factor(&self.lin, &self.qp, &self.q_n).is_err() {
                    return RunEnd::Failed;
                }
            }
            // predictor
            self.build_rhs(u, 0.0, false);
            self.ric
                .solve(&self.lin, &self.qp, &self.lq_n, &mut self.du, &mut self.dx);
            self.recover(u, 0.0, false, true);
            let aff = std::mem::replace(&mut self.aff, Duals::new(0));
            let (ap, ad) = self.step_lengths(&aff, 1.0);
            let mu_aff = self.complementarity(Some((&aff, ap, ad)));
            self.aff = aff;
            let sigma = (mu_aff / mu).powi(3).min(1.0);
            // corrector
            self.build_rhs(u, sigma * mu, true);
            self.ric
                .solve(&self.lin, &self.qp, &self.lq_n, &mut self.du, &mut self.dx);
            self.recover(u, sigma * mu, true, false);
            let step = std::mem::replace(&mut self.step, Duals::new(0));
            let (ap, ad) = self.step_lengths(&step, tau);
            for j in 0..n {
                for i in 0..NU {
                    u[NU * j + i] += ap * self.du[j][i];
                }
                for a in 0..N_OBSTACLES {
                    self.cur.t[j][a] += ap * step.t[j][a];
                    self.cur.z[j][a] += ad * step.z[j][a];
                }
                for k in 0..NBOX {
                    self.cur.tb[j][k] += ap * step.tb[j][k];
                    self.cur.zb[j][k] += ad * step.zb[j][k];
                }
            }
            self.step = step;
            self.rollout(p, u);
        }
    }

    fn starts_inside(p: &OcpParams) -> bool {
        (0..N_OBSTACLES).any(|a| p.x0[idx::D0 + a] < p.safety_distance_m)
    }
}

impl Solver for SqpSolver {
    fn solve(&mut self, p: &OcpParams, u: &mut [f64]) -> Result<SolveReport, SolverError> {
        let started = Instant::now();
        let nd = NU * self.n;
        if u.len() != nd {
            return Err(SolverError::WrongDimension {
                got: u.len(),
                expected: nd,
            });
        }
        if let Some(field) = p.first_non_finite() {
            self.ocp.hover_guess(u);
            self.have_prev = false;
            return Err(SolverError::NonFiniteParameter(field));
        }
        if u.iter().any(|v| !v.is_finite()) {
            self.ocp.hover_guess(u);
        }
        project_to_box(&self.ocp_settings, u);
        self.u_entry.copy_from_slice(u);
        // keep the iterate strictly inside the box
        for j in 0..self.n {
            for i in 0..NU {
                let m = 1e-6 * (self.hi[i] - self.lo[i]);
                u[NU * j + i] = u[NU * j + i].clamp(self.lo[i] + m, self.hi[i] - m);
            }
        }
        let soft = Self::starts_inside(p);
        self.inv_rho = if soft {
            1.0 / self.settings.soft_penalty
        } else {
            0.0
        };
        self.rollout(p, u);
        if self.have_prev && self.settings.warm_start_duals {
            self.init_warm(u);
        } else {
            self.init_cold(u);
        }
        let mut iters = 0;
        let mut end = self.run(p, u, started, &mut iters);
        if end == RunEnd::Failed {
            u.copy_from_slice(&self.u_entry);
        }
        self.last_iterations = iters;
        let (cost, max_violation_m) = self.ocp.cost_and_violation(p, u);
        if !(cost.is_finite() && max_violation_m.is_finite()) {
            u.copy_from_slice(&self.u_entry);
            end = RunEnd::Failed;
        }
        if end == RunEnd::Failed {
            self.have_prev = false;
            return Err(SolverError::Backend {
                backend: "sqp",
                reason: format!("non-finite or indefinite Newton system after {iters} iterations"),
            });
        }
        self.prev.copy_from(&self.cur);
        self.have_prev = true;
        let status = match end {
            RunEnd::Converged if soft && max_violation_m > self.settings.tolerance_constraint_m.max(1e-6) => {
                SolveStatus::Infeasible
            }
            RunEnd::Converged => SolveStatus::Converged,
            RunEnd::MaxIterations => SolveStatus::NotConverged,
            _ => SolveStatus::OutOfTime,
        };
        Ok(SolveReport {
            status,
            cost,
            max_violation_m,
            iterations: iters,
            outer_iterations: iters,
            penalty: if soft { self.settings.soft_penalty } else { 0.0 },
        })
    }

    fn name(&self) -> &'static str {
        "sqp"
    }
}
