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

use super::linear::{StageLin, StepConstants, NR, RP, RPHI, RTH, RUP, RV, RZ};
use super::riccati::{Riccati, StageHessian, StageQp};
use super::settings::SqpSettings;
use crate::model::{euler_step, idx, ModelSettings, NU, NX, N_OBSTACLES, OBSTACLE_RATE};
use crate::ocp::{project_to_box, Ocp, OcpParams, OcpSettings};
use crate::solver::{SolveReport, SolveStatus, Solver, SolverError};

/// Rows per stage: five collision rows, then the box rows `lo_0..lo_2, hi_0..hi_2`.
const NROW: usize = N_OBSTACLES + 2 * NU;
/// Axis (0 = x, 1 = y, 2 = z) of each collision row.
const AXIS: [usize; N_OBSTACLES] = [0, 0, 1, 1, 2];
/// `-s_a`: collision row `a` is `const + (-s_a) h_c`.
const ROW_SIGN: [f64; N_OBSTACLES] = [1.0, -1.0, 1.0, -1.0, 1.0];
/// The (at most) four reduced-state entries of each axis row `h_c`.
const AXIS_IDX: [[usize; 4]; 3] = [
    [RP, RV, RPHI, RTH],
    [RP + 1, RV + 1, RPHI, RTH],
    [RZ, RV + 2, RPHI, RTH],
];

/// Slacks `t` and multipliers `z` of the rows of one stage.
#[derive(Debug, Clone, Copy, Default)]
struct Duals {
    t: [f64; NROW],
    z: [f64; NROW],
}

/// Per-stage work data of one iteration.
#[derive(Debug, Clone, Copy, Default)]
struct Work {
    /// Values of the axis rows' four entries, and their thrust coefficients.
    hv: [[f64; 4]; 3],
    hu: [f64; 3],
    /// Partial gradients of the Lagrangian (state, input).
    lq: [f64; NR],
    lr: [f64; NU],
    /// Costate `lambda_{j+1}`.
    lam: [f64; NR],
    /// Row values (`g`, `lo - u`, `u - hi`) and primal residuals `g + t - z / rho`.
    g: [f64; NROW],
    rp: [f64; NROW],
    /// Elimination weights `D = 1 / (t / z + 1 / rho)`.
    d: [f64; NROW],
    /// `1 / z` and `1 / t`.
    iz: [f64; NROW],
    it: [f64; NROW],
    /// Affine (predictor) step of the rows.
    dta: [f64; NROW],
    dza: [f64; NROW],
    /// Final step of the rows.
    dt: [f64; NROW],
    dz: [f64; NROW],
}

/// How one run of the interior-point loop ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum RunEnd {
    Converged,
    MaxIterations,
    OutOfTime,
    /// Hard mode only: the collision multipliers grew beyond the soft penalty.
    Diverged,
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
    lin: Vec<StageLin>,
    work: Vec<Work>,
    /// Cost Hessian blocks of stages `1..N` (stage 0 has no state term).
    base: StageQp,
    base0: StageQp,
    q_n: [[f64; NR]; NR],
    lq_n: [f64; NR],
    ric: Riccati,
    du: Vec<[f64; NU]>,
    dx: Vec<[f64; NR]>,
    cur: Vec<Duals>,
    prev: Vec<Duals>,
    have_prev: bool,
    /// The previous solve's answer (to recognize a warm start).
    prev_u: Vec<f64>,
    u_entry: Vec<f64>,
    /// `1 / rho` per row (soft mode: the collision rows; 0 otherwise).
    irho: [f64; NROW],
    /// `(J, max violation)` of the last evaluated iterate.
    last_eval: (f64, f64),
    /// Largest collision multiplier of the last evaluated iterate.
    zmax: f64,
    /// `sum max(0, g)^2` of the last evaluated iterate.
    violation_sq: f64,
    /// Soft mode: the iterate with the lowest soft objective so far, and that objective.
    best_u: Vec<f64>,
    best_merit: f64,
}

impl SqpSolver {
    /// Builds the solver and its workspace for the OCP of `m` and `o`, with the
    /// `[solver.sqp]` settings `settings` (all assumed validated).
    pub fn new(m: &ModelSettings, o: &OcpSettings, settings: &SqpSettings) -> Self {
        let n = o.horizon;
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
        let mut base0 = StageQp::default();
        for i in 0..NU {
            base0.q[RUP + i][RUP + i] = 2.0 * o.weight_input_rate[i];
            base0.s[i][RUP + i] = -2.0 * o.weight_input_rate[i];
            base0.r[i][i] = 2.0 * (o.weight_input[i] + o.weight_input_rate[i]);
        }
        let mut base = base0;
        for i in 0..RUP {
            base.q[i][i] = q_n[i][i];
        }
        SqpSolver {
            settings: settings.clone(),
            model: m.clone(),
            ocp_settings: o.clone(),
            consts,
            n,
            ocp: Ocp::new(m, o),
            lo: o.input_min(),
            hi: o.input_max(),
            u_ref: [0.0, 0.0, m.gravity_mps2],
            xs: vec![[0.0; NX]; n + 1],
            lin: vec![StageLin::default(); n],
            work: vec![Work::default(); n],
            base,
            base0,
            q_n,
            lq_n: [0.0; NR],
            ric: Riccati::new(n),
            du: vec![[0.0; NU]; n],
            dx: vec![[0.0; NR]; n + 1],
            cur: vec![Duals::default(); n],
            prev: vec![Duals::default(); n],
            have_prev: false,
            prev_u: vec![0.0; NU * n],
            u_entry: vec![0.0; NU * n],
            irho: [0.0; NROW],
            last_eval: (f64::NAN, f64::NAN),
            zmax: 0.0,
            violation_sq: 0.0,
            best_u: vec![0.0; NU * n],
            best_merit: f64::INFINITY,
        }
    }

    /// Forgets the previous solve's multipliers: the next solve starts cold.
    pub fn reset(&mut self) {
        self.have_prev = false;
    }

    /// Rolls out `u` from `p.x0` and evaluates all rows `g` (collision and box).
    fn rollout(&mut self, p: &OcpParams, u: &[f64]) {
        let ts = self.consts.ts_s;
        self.xs[0] = p.x0;
        for j in 0..self.n {
            let uj = [u[NU * j], u[NU * j + 1], u[NU * j + 2]];
            let next = euler_step(&self.model, ts, &self.xs[j], &uj);
            let x = &self.xs[j];
            let g = &mut self.work[j].g;
            for a in 0..N_OBSTACLES {
                let (comp, sign) = OBSTACLE_RATE[a];
                g[a] = p.safety_distance_m - x[idx::D0 + a] - sign * next[comp] * ts;
            }
            for i in 0..NU {
                g[N_OBSTACLES + i] = self.lo[i] - uj[i];
                g[N_OBSTACLES + NU + i] = uj[i] - self.hi[i];
            }
            self.xs[j + 1] = next;
        }
    }

    /// Cold slacks and multipliers: `t = max(-g, t_min)`, `z = mu_0 / t`, with `t_min = 1`
    /// (collision rows) and `mu_0 = initial_barrier` from hover, and `t_min = 0.01`,
    /// `mu_0 = guess_barrier` from any other guess (a primal warm start).
    fn init_cold(&mut self, from_hover: bool) {
        let (mu0, tmo) = if from_hover {
            (self.settings.initial_barrier, 1.0)
        } else {
            (self.settings.guess_barrier, 0.01)
        };
        for (w, c) in self.work.iter().zip(self.cur.iter_mut()) {
            for r in 0..NROW {
                let tmin = if r < N_OBSTACLES { tmo } else { 1e-3 * tmo };
                let t = (-w.g[r]).max(tmin);
                c.t[r] = t;
                c.z[r] = mu0 / t;
            }
        }
    }

    /// Warm slacks and multipliers: the previous ones shifted a stage, slacks re-fitted to the
    /// new rollout where it is strictly feasible.
    fn init_warm(&mut self, shift: bool) {
        let n = self.n;
        if shift {
            self.cur[..n - 1].copy_from_slice(&self.prev[1..]);
            self.cur[n - 1] = self.prev[n - 1];
        } else {
            self.cur.copy_from_slice(&self.prev);
        }
        let mu = self.settings.warm_barrier;
        let tmin = mu.sqrt();
        for (w, c) in self.work.iter().zip(self.cur.iter_mut()) {
            for r in 0..NROW {
                let t = (-w.g[r]).max(if r < N_OBSTACLES { tmin } else { 1e-3 * tmin });
                c.t[r] = t;
                c.z[r] = c.z[r].max(mu / t);
            }
        }
    }

    /// Linearizes at the current rollout: stage Jacobians, the Lagrangian's partial gradients,
    /// primal residuals, costates. Returns `(||grad_u L||_inf, J, mean z t, max |rp|)`.
    fn evaluate(&mut self, p: &OcpParams, u: &[f64], rolled_out: bool) -> (f64, f64, f64, f64) {
        let s = &self.ocp_settings;
        let n = self.n;
        let ts = self.consts.ts_s;
        let vr = [p.vx_ref_mps, p.vy_ref_mps, 0.0];
        let (mut cost, mut comp, mut rpmax) = (0.0, 0.0, 0.0f64);
        if rolled_out {
            // the caller already rolled `u` out
        } else {
            self.xs[0] = p.x0;
        }
        for j in 0..n {
            let uj = [u[NU * j], u[NU * j + 1], u[NU * j + 2]];
            if !rolled_out {
                // the rollout, fused: x_{j+1} and the rows of stage j
                let next = euler_step(&self.model, ts, &self.xs[j], &uj);
                let (x, g) = (&self.xs[j], &mut self.work[j].g);
                for a in 0..N_OBSTACLES {
                    let (comp, sign) = OBSTACLE_RATE[a];
                    g[a] = p.safety_distance_m - x[idx::D0 + a] - sign * next[comp] * ts;
                }
                for i in 0..NU {
                    g[N_OBSTACLES + i] = self.lo[i] - uj[i];
                    g[N_OBSTACLES + NU + i] = uj[i] - self.hi[i];
                }
                self.xs[j + 1] = next;
            }
            let x = &self.xs[j];
            let lin = StageLin::new(&self.consts, x[idx::PHI], x[idx::THETA], uj[2]);
            let w = &mut self.work[j];
            let du_ = &self.consts.vel_decay;
            w.hv = [
                [1.0, ts * du_[0], ts * lin.e[2], ts * lin.e[3]],
                [1.0, ts * du_[1], ts * lin.e[5], 0.0],
                [1.0, ts * du_[2], ts * lin.e[7], ts * lin.e[8]],
            ];
            w.hu = [ts * lin.b[0], ts * lin.b[1], ts * lin.b[2]];
            self.lin[j] = lin;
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
            let c = &self.cur[j];
            for i in 0..NU {
                let dd = uj[i] - up[i];
                let dr = uj[i] - self.u_ref[i];
                lq[RUP + i] = -2.0 * s.weight_input_rate[i] * dd;
                lr[i] = 2.0 * s.weight_input[i] * dr + 2.0 * s.weight_input_rate[i] * dd;
                cost += s.weight_input[i] * dr * dr + s.weight_input_rate[i] * dd * dd;
                lr[i] += c.z[N_OBSTACLES + NU + i] - c.z[N_OBSTACLES + i];
            }
            let wz = [c.z[0] - c.z[1], c.z[2] - c.z[3], c.z[4]];
            for ax in 0..3 {
                for k in 0..4 {
                    lq[AXIS_IDX[ax][k]] += wz[ax] * w.hv[ax][k];
                }
                lr[2] += wz[ax] * w.hu[ax];
            }
            w.lq = lq;
            w.lr = lr;
            for r in 0..NROW {
                let rp = w.g[r] + c.t[r] - self.irho[r] * c.z[r];
                w.rp[r] = rp;
                rpmax = rpmax.max(rp.abs());
                comp += c.t[r] * c.z[r];
            }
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
        let mut lam = lqn;
        let mut gmax: f64 = 0.0;
        for j in (0..n).rev() {
            let w = &mut self.work[j];
            w.lam = lam;
            let (atl, btl) = self.lin[j].apply_transpose(&lam);
            for i in 0..NU {
                gmax = gmax.max((w.lr[i] + btl[i]).abs());
            }
            let mut next = [0.0; NR];
            for i in 0..NR {
                next[i] = w.lq[i] + atl[i];
            }
            lam = next;
        }
        let (mut viol, mut zmax, mut sq) = (0.0f64, 0.0f64, 0.0);
        for (w, c) in self.work.iter().zip(self.cur.iter()) {
            for a in 0..N_OBSTACLES {
                viol = viol.max(w.g[a]);
                zmax = zmax.max(c.z[a]);
                sq += w.g[a].max(0.0) * w.g[a].max(0.0);
            }
        }
        self.violation_sq = sq;
        self.last_eval = (cost, viol);
        self.zmax = zmax;
        (gmax, cost, comp / (NROW * n) as f64, rpmax)
    }

    /// Factors the Newton system (stage Hessians by [`build_stage`]).
    fn factor(&mut self, exact: bool) -> bool {
        let ts = self.consts.ts_s;
        let (work, cur, lin, irho) = (&mut self.work, &self.cur, &self.lin, &self.irho);
        let (base, base0) = (&self.base, &self.base0);
        self.ric
            .factor_with(lin, &self.q_n, |j, h| {
                let src = if j == 0 { base0 } else { base };
                build_stage(&mut work[j], &cur[j], &lin[j], src, irho, ts, exact && j > 0, h);
            })
            .is_ok()
    }

    /// Forward sweep with row recovery into the affine (`corrector = false`) or the final
    /// step; returns the primal and dual step lengths with fraction-to-the-boundary `tau`.
    fn forward(&mut self, sigma_mu: f64, corrector: bool, tau: f64) -> (f64, f64) {
        let (work, cur, irho) = (&mut self.work, &self.cur, &self.irho);
        let (mut qp, mut qd) = (0.0f64, 0.0f64);
        self.ric
            .forward_with(&self.lin, &mut self.du, &mut self.dx, |j, dx, du| {
                let (a, b) = recover_stage(&mut work[j], &cur[j], irho, dx, du, sigma_mu, corrector);
                qp = qp.max(a);
                qd = qd.max(b);
            });
        let len = |q: f64| if q > tau { tau / q } else { 1.0 };
        (len(qp), len(qd))
    }

    /// Backward sweep for complementarity targets `sigma_mu` (minus `dt_aff dz_aff` in the
    /// corrector).
    fn backward(&mut self, sigma_mu: f64, corrector: bool) {
        let (work, cur) = (&self.work, &self.cur);
        self.ric.backward_with(&self.lin, &self.lq_n, |j| {
            rhs_stage(&work[j], &cur[j], sigma_mu, corrector)
        });
    }

    /// Mean complementarity after the affine step `(ap, ad)`.
    fn affine_complementarity(&self, ap: f64, ad: f64) -> f64 {
        let mut sum = 0.0;
        for (w, c) in self.work.iter().zip(self.cur.iter()) {
            for r in 0..NROW {
                sum += (c.t[r] + ap * w.dta[r]) * (c.z[r] + ad * w.dza[r]);
            }
        }
        sum / (NROW * self.n) as f64
    }

    /// One run of the interior-point loop from the current `u` and `cur`.
    fn run(
        &mut self,
        p: &OcpParams,
        u: &mut [f64],
        started: Instant,
        iters: &mut usize,
        limit: usize,
    ) -> RunEnd {
        let first = *iters;
        let st = self.settings.clone();
        let n = self.n;
        let tau = st.fraction_to_boundary;
        let soft = self.irho[0] > 0.0;
        self.best_merit = f64::INFINITY;
        loop {
            // the first evaluation of a run follows the caller's rollout
            let (gmax, cost, mu, rp) = self.evaluate(p, u, *iters == first);
            let scale = cost.abs().max(1.0);
            if !(gmax.is_finite() && mu.is_finite() && rp.is_finite()) {
                return RunEnd::Failed;
            }
            let merit = cost + 0.5 * st.soft_penalty * self.violation_sq;
            if soft && merit < self.best_merit {
                self.best_merit = merit;
                self.best_u.copy_from_slice(u);
            }
            // a soft run that stops early returns its best iterate (by the soft objective)
            let stop = |this: &mut Self, u: &mut [f64], end: RunEnd| {
                if soft && merit > this.best_merit {
                    u.copy_from_slice(&this.best_u);
                }
                end
            };
            if gmax <= st.tolerance_stationarity * scale / n as f64
                && rp <= st.tolerance_constraint_m
                && mu <= st.tolerance_complementarity * scale
            {
                return RunEnd::Converged;
            }
            if *iters - first >= limit {
                return stop(self, u, RunEnd::MaxIterations);
            }
            if self.irho[0] == 0.0 && self.zmax > st.soft_penalty {
                // hard multipliers beyond rho (per metre of violation): no feasible point
                // in sight, the soft problem takes over
                return RunEnd::Diverged;
            }
            if st.max_time_us > 0 && started.elapsed().as_micros() as u64 >= st.max_time_us {
                return stop(self, u, RunEnd::OutOfTime);
            }
            *iters += 1;
            if !self.factor(st.exact_hessian) && !self.factor(false) {
                return RunEnd::Failed;
            }
            // predictor
            self.backward(0.0, false);
            let (ap, ad) = self.forward(0.0, false, 1.0);
            let mu_aff = self.affine_complementarity(ap, ad);
            let sigma = (mu_aff / mu).powi(3).min(1.0);
            // corrector
            self.backward(sigma * mu, true);
            // fraction to the boundary max(tau, 1 - mu) (as IPOPT): a fixed tau would cap the
            // complementarity reduction at (1 - tau) per iteration
            let tau_k = tau.max(1.0 - mu);
            let (ap, ad) = self.forward(sigma * mu, true, tau_k);
            for j in 0..n {
                for i in 0..NU {
                    u[NU * j + i] += ap * self.du[j][i];
                }
                let (w, c) = (&self.work[j], &mut self.cur[j]);
                for r in 0..NROW {
                    c.t[r] += ap * w.dt[r];
                    c.z[r] += ad * w.dz[r];
                }
            }
        }
    }

    /// Whether the entry guess (`u_entry`) is the previous answer shifted one stage
    /// (`Some(true)`, as `ocp::shift_warm_start` makes it) or unchanged (`Some(false)`): then
    /// the previous multipliers fit it. Any other guess starts the multipliers cold.
    fn warm_kind(&self) -> Option<bool> {
        if !(self.have_prev && self.settings.warm_start_duals) {
            return None;
        }
        let (u, prev) = (&self.u_entry, &self.prev_u);
        let nd = u.len();
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * (1.0 + b.abs());
        let shifted =
            (0..nd - NU).all(|i| close(u[i], prev[i + NU])) && (nd - NU..nd).all(|i| close(u[i], prev[i]));
        if shifted {
            return Some(true);
        }
        if u.iter().zip(prev.iter()).all(|(a, b)| close(*a, *b)) {
            return Some(false);
        }
        None
    }

    /// Moves `u` strictly inside the box (by 1e-6 of each range).
    fn keep_inside_box(&self, u: &mut [f64]) {
        for j in 0..self.n {
            for i in 0..NU {
                let m = 1e-6 * (self.hi[i] - self.lo[i]);
                u[NU * j + i] = u[NU * j + i].clamp(self.lo[i] + m, self.hi[i] - m);
            }
        }
    }

    /// Hard (`g + t = 0`) or soft (`g + t - z / rho = 0`) collision rows.
    fn set_soft(&mut self, soft: bool) {
        let inv_rho = if soft {
            1.0 / self.settings.soft_penalty
        } else {
            0.0
        };
        self.irho = [0.0; NROW];
        self.irho[..N_OBSTACLES].fill(inv_rho);
    }

    fn starts_inside(p: &OcpParams) -> bool {
        (0..N_OBSTACLES).any(|a| p.x0[idx::D0 + a] < p.safety_distance_m)
    }
}

/// Stage `j`'s Hessian blocks into `qp`: cost Hessian `src`, rows' `C^T D C`, curvature
/// (`exact`); stores `D`, `1/z`, `1/t` in `w`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn build_stage(
    w: &mut Work,
    c: &Duals,
    lin: &StageLin,
    src: &StageQp,
    irho: &[f64; NROW],
    ts: f64,
    exact: bool,
    qp: &mut StageHessian,
) {
    *qp.q = src.q;
    qp.s = src.s;
    qp.r = src.r;
    for r in 0..NROW {
        w.iz[r] = 1.0 / c.z[r];
        w.it[r] = 1.0 / c.t[r];
    }
    let mut dsum = [0.0; 3];
    for a in 0..N_OBSTACLES {
        let d = c.z[a] / (c.t[a] + irho[a] * c.z[a]);
        w.d[a] = d;
        dsum[AXIS[a]] += d;
    }
    for ax in 0..3 {
        let (hv, hu, dc) = (&w.hv[ax], w.hu[ax], dsum[ax]);
        let id = &AXIS_IDX[ax];
        for k in 0..4 {
            let wk = dc * hv[k];
            for l in 0..4 {
                qp.q[id[k]][id[l]] += wk * hv[l];
            }
            qp.s[2][id[k]] += wk * hu;
        }
        qp.r[2][2] += dc * hu * hu;
    }
    for k in 0..2 * NU {
        let r = N_OBSTACLES + k;
        let d = c.z[r] * w.it[r];
        w.d[r] = d;
        qp.r[k % NU][k % NU] += d;
    }
    if exact {
        let lam = &w.lam;
        let mu = [
            lam[RV] + ts * (c.z[0] - c.z[1]),
            lam[RV + 1] + ts * (c.z[2] - c.z[3]),
            lam[RV + 2] + ts * c.z[4],
        ];
        let hc = lin.curvature(ts, &mu);
        qp.q[RPHI][RPHI] += hc[0];
        qp.q[RPHI][RTH] += hc[1];
        qp.q[RTH][RPHI] += hc[1];
        qp.q[RTH][RTH] += hc[2];
        qp.s[2][RPHI] += hc[3];
        qp.s[2][RTH] += hc[4];
    }
}

/// The Newton system's gradients of one stage for complementarity targets `sigma_mu` (minus
/// the affine products in the corrector).
#[inline(always)]
fn rhs_stage(w: &Work, c: &Duals, sigma_mu: f64, corrector: bool) -> ([f64; NR], [f64; NU]) {
    let mut rt = [0.0; NROW];
    for r in 0..NROW {
        let mut target = sigma_mu;
        if corrector {
            target -= w.dta[r] * w.dza[r];
        }
        rt[r] = w.rp[r] - c.t[r] + target * w.iz[r];
    }
    let mut wsum = [0.0; 3];
    for a in 0..N_OBSTACLES {
        wsum[AXIS[a]] += ROW_SIGN[a] * w.d[a] * rt[a];
    }
    let mut qv = w.lq;
    let mut rv = w.lr;
    for ax in 0..3 {
        let id = &AXIS_IDX[ax];
        for k in 0..4 {
            qv[id[k]] += wsum[ax] * w.hv[ax][k];
        }
        rv[2] += wsum[ax] * w.hu[ax];
    }
    for k in 0..NU {
        let (rl, rh) = (N_OBSTACLES + k, N_OBSTACLES + NU + k);
        rv[k] += w.d[rh] * rt[rh] - w.d[rl] * rt[rl];
    }
    (qv, rv)
}

/// Row steps of one stage from `(dxi_j, du_j)`; returns the largest `-dt / t` and `-dz / z`.
#[inline(always)]
fn recover_stage(
    w: &mut Work,
    c: &Duals,
    irho: &[f64; NROW],
    dx: &[f64; NR],
    du: &[f64; NU],
    sigma_mu: f64,
    corrector: bool,
) -> (f64, f64) {
    let mut hd = [0.0; 3];
    for ax in 0..3 {
        let id = &AXIS_IDX[ax];
        let mut v = w.hu[ax] * du[2];
        for k in 0..4 {
            v += w.hv[ax][k] * dx[id[k]];
        }
        hd[ax] = v;
    }
    let mut cd = [0.0; NROW];
    for a in 0..N_OBSTACLES {
        cd[a] = ROW_SIGN[a] * hd[AXIS[a]];
    }
    for i in 0..NU {
        cd[N_OBSTACLES + i] = -du[i];
        cd[N_OBSTACLES + NU + i] = du[i];
    }
    let mut dt = [0.0; NROW];
    let mut dz = [0.0; NROW];
    let mut rel_t = [0.0; NROW];
    let mut rel_z = [0.0; NROW];
    for r in 0..NROW {
        let mut target = sigma_mu;
        if corrector {
            target -= w.dta[r] * w.dza[r];
        }
        let rt = w.rp[r] - c.t[r] + target * w.iz[r];
        dz[r] = w.d[r] * (cd[r] + rt);
        dt[r] = -w.rp[r] - cd[r] + irho[r] * dz[r];
        rel_t[r] = -dt[r] * w.it[r];
        rel_z[r] = -dz[r] * w.iz[r];
    }
    let (qp, qd) = (tree_max(&rel_t), tree_max(&rel_z));
    if corrector {
        w.dt = dt;
        w.dz = dz;
    } else {
        w.dta = dt;
        w.dza = dz;
    }
    (qp, qd)
}

/// `max(0, v_0, ..., v_10)` as a balanced tree (independent comparisons, not one chain).
#[inline(always)]
fn tree_max(v: &[f64; NROW]) -> f64 {
    let m = |a: f64, b: f64| if a > b { a } else { b };
    let a = m(m(v[0], v[1]), m(v[2], v[3]));
    let b = m(m(v[4], v[5]), m(v[6], v[7]));
    let c = m(m(v[8], v[9]), m(v[10], 0.0));
    m(m(a, b), c)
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
        self.keep_inside_box(u);
        let mut soft = Self::starts_inside(p);
        self.set_soft(soft);
        self.rollout(p, u);
        match self.warm_kind() {
            Some(shift) => self.init_warm(shift),
            None => {
                let hover = self.ocp.input_reference();
                let from_hover = self.u_entry.chunks_exact(NU).all(|uj| uj == hover);
                self.init_cold(from_hover)
            }
        }
        let mut iters = 0;
        let hard_limit = if soft {
            self.settings.max_iterations
        } else {
            self.settings.max_iterations / 2
        };
        let mut end = self.run(p, u, started, &mut iters, hard_limit.max(1));
        if !soft && matches!(end, RunEnd::MaxIterations | RunEnd::Diverged | RunEnd::Failed) {
            // the hard problem was not solved (it may have no feasible point although the start
            // is outside d_s): the soft problem, cold from the entry guess
            soft = true;
            self.set_soft(true);
            u.copy_from_slice(&self.u_entry);
            self.keep_inside_box(u);
            self.rollout(p, u);
            self.init_cold(true);
            let left = self.settings.max_iterations.saturating_sub(iters);
            end = self.run(p, u, started, &mut iters, left);
        }
        if end == RunEnd::Failed {
            u.copy_from_slice(&self.u_entry);
        }
        // the box rows hold `u` inside the box up to their primal residual: clamp it away
        let mut clamped = false;
        for j in 0..self.n {
            for i in 0..NU {
                let v = u[NU * j + i].clamp(self.lo[i], self.hi[i]);
                clamped |= v != u[NU * j + i];
                u[NU * j + i] = v;
            }
        }
        // a converged run ends with the evaluation of the returned u (the same Euler rollout
        // and constraint formula as `Ocp`); otherwise evaluate it
        let (cost, max_violation_m) = if end == RunEnd::Converged && !clamped {
            self.last_eval
        } else {
            self.ocp.cost_and_violation(p, u)
        };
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
        self.prev.copy_from_slice(&self.cur);
        self.prev_u.copy_from_slice(u);
        self.have_prev = true;
        let status = match end {
            RunEnd::Converged if soft && max_violation_m > self.settings.tolerance_constraint_m.max(1e-6) => {
                SolveStatus::Infeasible
            }
            RunEnd::Converged => SolveStatus::Converged,
            RunEnd::MaxIterations | RunEnd::Diverged => SolveStatus::NotConverged,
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
