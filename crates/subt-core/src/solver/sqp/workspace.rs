//! The `sqp` backend's workspace ([`SqpSolver`]): the row layout, the per-stage slacks,
//! multipliers and work data, all allocated once in [`SqpSolver::new`]; and how a solve
//! starts its slacks and multipliers (cold, or warm from the previous solve).
//!
//! Rows, per stage `j`: the `K` collision rows of the solve's planes (`K = 5`, the axes, for
//! the paper's problem; at most `K_MAX`) `g_{j,k}(u) + t_{j,k} = 0`, `t >= 0`, with multipliers
//! `z_{j,k}`, then the six input bounds `lo - u_j + t = 0`, `u_j - hi + t = 0` (rows `K..K+6`).
//! In the soft mode (start already inside `d_s`) a collision row is `g + t - z / rho = 0`,
//! which is the KKT system of the anchors' soft problem `J + (rho/2) sum s^2, g <= s` with the
//! soft slack `s = z / rho` eliminated ([`RowMode`]).

use super::linear::{StageLin, StepConstants, NR, RP, RPHI, RTH, RUP, RV, RZ};
use super::riccati::{Riccati, StageQp};
use super::settings::SqpSettings;
use crate::model::{ModelSettings, NU, NX};
use crate::ocp::planes::{PlaneRows, PlanesOcp, PlanesParams, K_MAX};
use crate::ocp::{Ocp, OcpSettings};

/// Most rows per stage: `K_MAX` collision rows, then the box rows `lo_0..lo_2, hi_0..hi_2`.
pub(super) const NROW_MAX: usize = K_MAX + 2 * NU;
/// The (at most) four reduced-state entries of each axis row `h_c`.
pub(super) const AXIS_IDX: [[usize; 4]; 3] = [
    [RP, RV, RPHI, RTH],
    [RP + 1, RV + 1, RPHI, RTH],
    [RZ, RV + 2, RPHI, RTH],
];

/// Axis (0 = x, 1 = y, 2 = z) and sign of each row whose normal is `+-e_axis`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct RowAxes {
    pub(super) axis: [usize; K_MAX],
    pub(super) sign: [f64; K_MAX],
}

impl RowAxes {
    /// `Some` when every row's normal is exactly a signed unit axis.
    pub(super) fn of(rows: &PlaneRows) -> Option<RowAxes> {
        let mut out = RowAxes {
            axis: [0; K_MAX],
            sign: [0.0; K_MAX],
        };
        for (k, row) in rows.as_slice().iter().enumerate() {
            let n = row.normal;
            let c = (0..3).find(|&c| n[c] == 1.0 || n[c] == -1.0)?;
            if (0..3).any(|o| o != c && n[o] != 0.0) {
                return None;
            }
            out.axis[k] = c;
            out.sign[k] = n[c];
        }
        Some(out)
    }
}

/// Slacks `t` and multipliers `z` of the rows of one stage.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Duals {
    pub(super) t: [f64; NROW_MAX],
    pub(super) z: [f64; NROW_MAX],
}

/// Per-stage work data of one iteration.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Work {
    /// Values of the axis rows' four entries, and their thrust coefficients.
    pub(super) hv: [[f64; 4]; 3],
    pub(super) hu: [f64; 3],
    /// Partial gradients of the Lagrangian (state, input).
    pub(super) lq: [f64; NR],
    pub(super) lr: [f64; NU],
    /// Costate `lambda_{j+1}`.
    pub(super) lam: [f64; NR],
    /// Row values (`g`, `lo - u`, `u - hi`) and primal residuals `g + t - z / rho`.
    pub(super) g: [f64; NROW_MAX],
    pub(super) rp: [f64; NROW_MAX],
    /// The rows' right-hand sides `r~ = rp - t + target / z` of the last backward sweep.
    pub(super) rt: [f64; NROW_MAX],
    /// Elimination weights `D = 1 / (t / z + 1 / rho)`.
    pub(super) d: [f64; NROW_MAX],
    /// `1 / z` and `1 / t`.
    pub(super) iz: [f64; NROW_MAX],
    pub(super) it: [f64; NROW_MAX],
    /// Affine (predictor) step of the rows.
    pub(super) dta: [f64; NROW_MAX],
    pub(super) dza: [f64; NROW_MAX],
    /// Final step of the rows.
    pub(super) dt: [f64; NROW_MAX],
    pub(super) dz: [f64; NROW_MAX],
}

/// The collision rows of a solve: the hard problem or the anchors' soft one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum RowMode {
    /// `g + t = 0`, `t >= 0`: the OCP as stated.
    Hard,
    /// `g + t - z / rho = 0`: the soft problem `J + (rho/2) sum s^2`, `g <= s`.
    Soft,
}

/// Where a cold start's slacks and multipliers start from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum ColdStart {
    /// The guess is hover: collision slacks `t >= 1` m, barrier `initial_barrier`.
    FromHover,
    /// Any other guess (a primal warm start): `t >= 0.01` m, barrier `guess_barrier`.
    FromGuess,
}

/// How the entry guess relates to the previous solve's answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum WarmStart {
    /// The previous answer shifted one stage (`ocp::shift_warm_start`): its duals, shifted.
    Shifted,
    /// The previous answer itself: its duals as they are.
    Unchanged,
    /// Unrelated (or no previous solve, or `warm_start_duals` off): duals start cold.
    Cold(ColdStart),
}

/// `J` and the largest collision violation [m] of an evaluated iterate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct CostAndViolation {
    pub(super) cost: f64,
    pub(super) max_violation_m: f64,
}

/// The `sqp` backend: Riccati-based primal-dual interior-point SQP (see the module docs of
/// `solver::sqp`). Workspace built once in [`SqpSolver::new`]; `solve` allocates nothing.
pub struct SqpSolver {
    pub(super) settings: SqpSettings,
    pub(super) model: ModelSettings,
    pub(super) ocp_settings: OcpSettings,
    pub(super) consts: StepConstants,
    pub(super) n: usize,
    pub(super) ocp: Ocp,
    /// Cost and violation of a K-plane answer that did not converge.
    pub(super) planes_ocp: PlanesOcp,
    /// The collision rows of the current solve, and how many the previous solve had.
    pub(super) rows: PlaneRows,
    pub(super) prev_k: usize,
    /// Row distances `d_{k,j}` of the last rollout.
    pub(super) ds: Vec<[f64; K_MAX]>,
    /// When every row's normal is a signed axis (the paper's five, or any subset), each row's
    /// axis and sign: the row kernels then take the axis form (`+-h_c`, a diagonal `M`), which
    /// gives the same bits as the general form and skips its zero products.
    pub(super) axes: Option<RowAxes>,
    /// Never take the axis form (tests compare both forms).
    pub(super) general_rows_only: bool,
    pub(super) lo: [f64; NU],
    pub(super) hi: [f64; NU],
    pub(super) u_ref: [f64; NU],
    pub(super) xs: Vec<[f64; NX]>,
    /// `(sin, cos)` of the roll and of the pitch of `xs[j]` (the last rollout).
    pub(super) trig: Vec<((f64, f64), (f64, f64))>,
    pub(super) lin: Vec<StageLin>,
    pub(super) work: Vec<Work>,
    /// Cost Hessian blocks of stages `1..N` (stage 0 has no state term).
    pub(super) base: StageQp,
    pub(super) base0: StageQp,
    pub(super) q_n: [[f64; NR]; NR],
    pub(super) lq_n: [f64; NR],
    pub(super) ric: Riccati,
    pub(super) du: Vec<[f64; NU]>,
    pub(super) dx: Vec<[f64; NR]>,
    pub(super) cur: Vec<Duals>,
    pub(super) prev: Vec<Duals>,
    pub(super) have_prev: bool,
    /// The previous solve's answer (to recognize a warm start).
    pub(super) prev_u: Vec<f64>,
    pub(super) u_entry: Vec<f64>,
    /// `1 / rho` per row (soft mode: the collision rows; 0 otherwise).
    pub(super) irho: [f64; NROW_MAX],
    /// Cost and violation of the last evaluated iterate.
    pub(super) last_eval: CostAndViolation,
    /// Largest collision multiplier of the last evaluated iterate.
    pub(super) zmax: f64,
    /// `sum max(0, g)^2` of the last evaluated iterate.
    pub(super) violation_sq: f64,
    /// Soft mode: the iterate with the lowest soft objective so far, and that objective.
    pub(super) best_u: Vec<f64>,
    pub(super) best_merit: f64,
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
            planes_ocp: PlanesOcp::new(m, o),
            rows: PlaneRows::new(),
            prev_k: usize::MAX,
            ds: vec![[0.0; K_MAX]; n + 1],
            axes: None,
            general_rows_only: false,
            lo: o.input_min(),
            hi: o.input_max(),
            u_ref: [0.0, 0.0, m.gravity_mps2],
            xs: vec![[0.0; NX]; n + 1],
            trig: vec![((0.0, 1.0), (0.0, 1.0)); n],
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
            irho: [0.0; NROW_MAX],
            last_eval: CostAndViolation {
                cost: f64::NAN,
                max_violation_m: f64::NAN,
            },
            zmax: 0.0,
            violation_sq: 0.0,
            best_u: vec![0.0; NU * n],
            best_merit: f64::INFINITY,
        }
    }

    /// Always use the general row kernels, even for axis normals (for tests: both forms give
    /// the same bits).
    #[doc(hidden)]
    pub fn set_general_rows_only(&mut self, on: bool) {
        self.general_rows_only = on;
    }

    /// Forgets the previous solve's multipliers: the next solve starts cold.
    pub fn reset(&mut self) {
        self.have_prev = false;
    }

    /// Cold slacks and multipliers: `t = max(-g, t_min)`, `z = mu_0 / t`, with `t_min = 1`
    /// (collision rows) and `mu_0 = initial_barrier` from hover, and `t_min = 0.01`,
    /// `mu_0 = guess_barrier` from any other guess (a primal warm start).
    #[inline(always)]
    pub(super) fn init_cold(&mut self, start: ColdStart) {
        let (mu0, tmo) = match start {
            ColdStart::FromHover => (self.settings.initial_barrier, 1.0),
            ColdStart::FromGuess => (self.settings.guess_barrier, 0.01),
        };
        let (k, nrow) = (self.k(), self.nrow());
        for (w, c) in self.work.iter().zip(self.cur.iter_mut()) {
            for r in 0..nrow {
                let tmin = if r < k { tmo } else { 1e-3 * tmo };
                let t = (-w.g[r]).max(tmin);
                c.t[r] = t;
                c.z[r] = mu0 / t;
            }
        }
    }

    /// Warm slacks and multipliers: the previous ones shifted a stage, slacks re-fitted to the
    /// new rollout where it is strictly feasible.
    #[inline(always)]
    fn init_warm(&mut self, start: WarmStart) {
        let n = self.n;
        if start == WarmStart::Shifted {
            self.cur[..n - 1].copy_from_slice(&self.prev[1..]);
            self.cur[n - 1] = self.prev[n - 1];
        } else {
            self.cur.copy_from_slice(&self.prev);
        }
        let mu = self.settings.warm_barrier;
        let tmin = mu.sqrt();
        let (k, nrow) = (self.k(), self.nrow());
        for (w, c) in self.work.iter().zip(self.cur.iter_mut()) {
            for r in 0..nrow {
                let t = (-w.g[r]).max(if r < k { tmin } else { 1e-3 * tmin });
                c.t[r] = t;
                c.z[r] = c.z[r].max(mu / t);
            }
        }
    }

    /// Starts the slacks and multipliers for the entry guess `u_entry` (rolled out already):
    /// warm when it is the previous answer shifted one stage (as `ocp::shift_warm_start`
    /// makes it) or unchanged, since the previous multipliers fit it; any other guess cold.
    /// `continuation` is [`SqpSolver::continuation`] of this entry guess.
    #[inline(always)]
    pub(super) fn init_duals(&mut self, continuation: Option<WarmStart>) {
        match self.warm_start(continuation) {
            WarmStart::Cold(start) => self.init_cold(start),
            warm => self.init_warm(warm),
        }
    }

    /// How the entry guess `u_entry` relates to the previous answer (see [`WarmStart`]), given
    /// its [`SqpSolver::continuation`].
    #[inline(always)]
    fn warm_start(&self, continuation: Option<WarmStart>) -> WarmStart {
        // the previous duals fit only the same row layout
        let duals_fit = self.settings.warm_start_duals && self.prev_k == self.k();
        match continuation {
            Some(warm) if duals_fit => warm,
            _ => {
                let hover = self.ocp.input_reference();
                if self.u_entry.chunks_exact(NU).all(|uj| uj == hover) {
                    WarmStart::Cold(ColdStart::FromHover)
                } else {
                    WarmStart::Cold(ColdStart::FromGuess)
                }
            }
        }
    }

    /// Whether the entry guess continues the previous answer (`Shifted` one stage, as
    /// `ocp::shift_warm_start` makes it, or `Unchanged`), whatever the row layout: the solves
    /// of the loop, which the real-time limits bound.
    #[inline(always)]
    pub(super) fn continuation(&self) -> Option<WarmStart> {
        if !self.have_prev {
            return None;
        }
        let (u, prev) = (&self.u_entry, &self.prev_u);
        let nd = u.len();
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * (1.0 + b.abs());
        let shifted =
            (0..nd - NU).all(|i| close(u[i], prev[i + NU])) && (nd - NU..nd).all(|i| close(u[i], prev[i]));
        if shifted {
            return Some(WarmStart::Shifted);
        }
        if u.iter().zip(prev.iter()).all(|(a, b)| close(*a, *b)) {
            return Some(WarmStart::Unchanged);
        }
        None
    }

    /// Moves `u` strictly inside the box (by 1e-6 of each range).
    #[inline(always)]
    pub(super) fn keep_inside_box(&self, u: &mut [f64]) {
        for j in 0..self.n {
            for i in 0..NU {
                let m = 1e-6 * (self.hi[i] - self.lo[i]);
                u[NU * j + i] = u[NU * j + i].clamp(self.lo[i] + m, self.hi[i] - m);
            }
        }
    }

    /// Hard (`g + t = 0`) or soft (`g + t - z / rho = 0`) collision rows.
    pub(super) fn set_rows(&mut self, mode: RowMode) {
        let inv_rho = match mode {
            RowMode::Soft => 1.0 / self.settings.soft_penalty,
            RowMode::Hard => 0.0,
        };
        self.irho = [0.0; NROW_MAX];
        let k = self.k();
        self.irho[..k].fill(inv_rho);
    }

    /// Number of collision rows `K` of the current solve.
    #[inline]
    pub(super) fn k(&self) -> usize {
        self.rows.len()
    }

    /// Rows per stage of the current solve, `K + 6`.
    #[inline]
    pub(super) fn nrow(&self) -> usize {
        self.rows.len() + 2 * NU
    }

    /// Whether the start is already inside some row's safety distance (no feasible point).
    pub(super) fn starts_inside(p: &PlanesParams) -> bool {
        p.starts_inside()
    }
}
