//! One Newton step of the `sqp` backend: the rows are eliminated stage by stage
//! (`dz = D (C d + r~)`, `D = 1 / (t / z + 1 / rho)`), which adds `C^T D C` to the stage
//! Hessians; every collision row of axis `c` is `+-h_c` ([`super::linear::StageLin`]), so this
//! is three rank-one updates per stage. The Hessian is the cost's (exact: the cost is quadratic
//! in `(xi, u)`) plus, with [`HessianKind::Exact`], the thrust-direction curvature weighted by
//! the costates. Then the Riccati sweeps ([`super::riccati`]) of a Mehrotra predictor and
//! corrector ([`Sweep`]), and the row steps recovered stage by stage.

use super::linear::{StageLin, NR, RPHI, RTH, RV};
use super::riccati::{StageHessian, StageQp};
use super::workspace::{Duals, SqpSolver, Work, AXIS, AXIS_IDX, NROW, ROW_SIGN};
use crate::model::{NU, N_OBSTACLES};

/// Which Hessian of the Lagrangian a factorization uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum HessianKind {
    /// The cost's plus the thrust-direction curvature weighted by the costates.
    Exact,
    /// The cost's alone (positive semidefinite).
    GaussNewton,
}

/// Which step a sweep computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Sweep {
    /// The affine step (complementarity target 0), stored in `dta`, `dza`.
    Predictor,
    /// The final step (target `sigma mu` minus the affine products), stored in `dt`, `dz`.
    Corrector,
}

/// Primal (`u`, `t`) and dual (`z`) step lengths, or before the fraction-to-the-boundary rule
/// the largest `-dt / t` and `-dz / z`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct StepLengths {
    pub(super) primal: f64,
    pub(super) dual: f64,
}

impl SqpSolver {
    /// Factors the Newton system (stage Hessians by [`build_stage`]); `false` when a stage's
    /// reduced Hessian is not positive definite.
    pub(super) fn factor(&mut self, hessian: HessianKind) -> bool {
        let ts = self.consts.ts_s;
        let (work, cur, lin, irho) = (&mut self.work, &self.cur, &self.lin, &self.irho);
        let (base, base0) = (&self.base, &self.base0);
        self.ric
            .factor_with(lin, &self.q_n, |j, h| {
                let src = if j == 0 { base0 } else { base };
                // stage 0's state is fixed: no curvature term
                let stage_hessian = if j > 0 { hessian } else { HessianKind::GaussNewton };
                build_stage(&mut work[j], &cur[j], &lin[j], src, irho, ts, stage_hessian, h);
            })
            .is_ok()
    }

    /// Forward sweep with row recovery into the affine (predictor) or the final (corrector)
    /// step; returns the primal and dual step lengths with fraction-to-the-boundary `tau`.
    pub(super) fn forward(&mut self, sigma_mu: f64, sweep: Sweep, tau: f64) -> StepLengths {
        let (work, cur, irho) = (&mut self.work, &self.cur, &self.irho);
        let (mut qp, mut qd) = (0.0f64, 0.0f64);
        self.ric
            .forward_with(&self.lin, &mut self.du, &mut self.dx, |j, dx, du| {
                let ratios = recover_stage(&mut work[j], &cur[j], irho, dx, du, sigma_mu, sweep);
                qp = qp.max(ratios.primal);
                qd = qd.max(ratios.dual);
            });
        let len = |q: f64| if q > tau { tau / q } else { 1.0 };
        StepLengths {
            primal: len(qp),
            dual: len(qd),
        }
    }

    /// Backward sweep for complementarity targets `sigma_mu` (minus `dt_aff dz_aff` in the
    /// corrector).
    pub(super) fn backward(&mut self, sigma_mu: f64, sweep: Sweep) {
        let (work, cur) = (&self.work, &self.cur);
        self.ric.backward_with(&self.lin, &self.lq_n, |j| {
            rhs_stage(&work[j], &cur[j], sigma_mu, sweep)
        });
    }

    /// Mean complementarity after the affine step `step`.
    pub(super) fn affine_complementarity(&self, step: StepLengths) -> f64 {
        let (ap, ad) = (step.primal, step.dual);
        let mut sum = 0.0;
        for (w, c) in self.work.iter().zip(self.cur.iter()) {
            for r in 0..NROW {
                sum += (c.t[r] + ap * w.dta[r]) * (c.z[r] + ad * w.dza[r]);
            }
        }
        sum / (NROW * self.n) as f64
    }
}

/// Stage `j`'s Hessian blocks into `qp`: cost Hessian `src`, rows' `C^T D C`, curvature
/// (with [`HessianKind::Exact`]); stores `D`, `1/z`, `1/t` in `w`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn build_stage(
    w: &mut Work,
    c: &Duals,
    lin: &StageLin,
    src: &StageQp,
    irho: &[f64; NROW],
    ts: f64,
    hessian: HessianKind,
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
    if hessian == HessianKind::Exact {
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
fn rhs_stage(w: &Work, c: &Duals, sigma_mu: f64, sweep: Sweep) -> ([f64; NR], [f64; NU]) {
    let mut rt = [0.0; NROW];
    for r in 0..NROW {
        let mut target = sigma_mu;
        if sweep == Sweep::Corrector {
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

/// Row steps of one stage from `(dxi_j, du_j)`; returns the largest `-dt / t` (as `primal`)
/// and `-dz / z` (as `dual`).
#[inline(always)]
fn recover_stage(
    w: &mut Work,
    c: &Duals,
    irho: &[f64; NROW],
    dx: &[f64; NR],
    du: &[f64; NU],
    sigma_mu: f64,
    sweep: Sweep,
) -> StepLengths {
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
        if sweep == Sweep::Corrector {
            target -= w.dta[r] * w.dza[r];
        }
        let rt = w.rp[r] - c.t[r] + target * w.iz[r];
        dz[r] = w.d[r] * (cd[r] + rt);
        dt[r] = -w.rp[r] - cd[r] + irho[r] * dz[r];
        rel_t[r] = -dt[r] * w.it[r];
        rel_z[r] = -dz[r] * w.iz[r];
    }
    let ratios = StepLengths {
        primal: tree_max(&rel_t),
        dual: tree_max(&rel_z),
    };
    match sweep {
        Sweep::Corrector => {
            w.dt = dt;
            w.dz = dz;
        }
        Sweep::Predictor => {
            w.dta = dt;
            w.dza = dz;
        }
    }
    ratios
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
