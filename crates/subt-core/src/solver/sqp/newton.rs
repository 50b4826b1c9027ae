//! One Newton step of the `sqp` backend: the rows are eliminated stage by stage
//! (`dz = D (C d + r~)`, `D = 1 / (t / z + 1 / rho)`), which adds `C^T D C` to the stage
//! Hessians; every collision row `k` is `n_k . h` with the three axis forms `h_c`
//! ([`super::linear::StageLin`]), so this is `h^T M h` with the 3 x 3 matrix
//! `M = sum_k D_k n_k n_k^T` per stage (diagonal for the paper's axes: three rank-one updates;
//! zero off-diagonal entries are skipped, so the axes' arithmetic is unchanged). The Hessian is the cost's (exact: the cost is quadratic
//! in `(xi, u)`) plus, with [`HessianKind::Exact`], the thrust-direction curvature weighted by
//! the costates. Then the Riccati sweeps ([`super::riccati`]) of a Mehrotra predictor and
//! corrector ([`Sweep`]), and the row steps recovered stage by stage.

use super::linear::{StageLin, NR, RPHI, RTH, RV};
use super::riccati::{StageHessian, StageQp};
use super::workspace::{Duals, RowAxes, SqpSolver, Work, AXIS_IDX, NROW_MAX};
use crate::model::NU;
use crate::ocp::planes::PlaneRow;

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
    #[inline(always)]
    pub(super) fn factor(&mut self, hessian: HessianKind) -> bool {
        let ts = self.consts.ts_s;
        let (work, cur, lin, irho) = (&mut self.work, &self.cur, &self.lin, &self.irho);
        let (base, base0) = (&self.base, &self.base0);
        let rows = (self.rows.as_slice(), self.axes.as_ref());
        self.ric
            .factor_with(
                lin,
                &self.q_n,
                #[inline(always)]
                |j, h| {
                    let src = if j == 0 { base0 } else { base };
                    // stage 0's state is fixed: no curvature term
                    let stage_hessian = if j > 0 { hessian } else { HessianKind::GaussNewton };
                    build_stage(
                        &mut work[j],
                        &cur[j],
                        &lin[j],
                        src,
                        irho,
                        rows,
                        ts,
                        stage_hessian,
                        h,
                    );
                },
            )
            .is_ok()
    }

    /// Forward sweep with row recovery into the affine (predictor) or the final (corrector)
    /// step; returns the primal and dual step lengths with fraction-to-the-boundary `tau`.
    #[inline(always)]
    pub(super) fn forward(&mut self, sweep: Sweep, tau: f64) -> StepLengths {
        let (work, irho) = (&mut self.work, &self.irho);
        let rows = (self.rows.as_slice(), self.axes.as_ref());
        let (mut qp, mut qd) = (0.0f64, 0.0f64);
        self.ric.forward_with(
            &self.lin,
            &mut self.du,
            &mut self.dx,
            #[inline(always)]
            |j, dx, du| {
                let ratios = recover_stage(&mut work[j], irho, rows, dx, du, sweep);
                qp = qp.max(ratios.primal);
                qd = qd.max(ratios.dual);
            },
        );
        let len = |q: f64| if q > tau { tau / q } else { 1.0 };
        StepLengths {
            primal: len(qp),
            dual: len(qd),
        }
    }

    /// Backward sweep for complementarity targets `sigma_mu` (minus `dt_aff dz_aff` in the
    /// corrector).
    #[inline(always)]
    pub(super) fn backward(&mut self, sigma_mu: f64, sweep: Sweep) {
        let (work, cur) = (&mut self.work, &self.cur);
        let rows = (self.rows.as_slice(), self.axes.as_ref());
        self.ric.backward_with(
            &self.lin,
            &self.lq_n,
            #[inline(always)]
            |j| rhs_stage(&mut work[j], &cur[j], rows, sigma_mu, sweep),
        );
    }

    /// Mean complementarity after the affine step `step`.
    #[inline(always)]
    pub(super) fn affine_complementarity(&self, step: StepLengths) -> f64 {
        let (ap, ad) = (step.primal, step.dual);
        let nrow = self.nrow();
        let mut sum = 0.0;
        for (w, c) in self.work.iter().zip(self.cur.iter()) {
            for r in 0..nrow {
                sum += (c.t[r] + ap * w.dta[r]) * (c.z[r] + ad * w.dza[r]);
            }
        }
        sum / (nrow * self.n) as f64
    }
}

/// The rows of a solve and, when all are axis rows, their axes ([`RowAxes`]).
type Rows<'a> = (&'a [PlaneRow], Option<&'a RowAxes>);

/// `sum_k v_k n_k` over the collision rows (the axes: `[v_x+ - v_x-, v_y+ - v_y-, v_z+]`, the
/// same bits by either form).
#[inline(always)]
pub(super) fn row_sum(rows: &[PlaneRow], axes: Option<&RowAxes>, v: &[f64; NROW_MAX]) -> [f64; 3] {
    let mut out = [0.0; 3];
    match axes {
        Some(ra) => {
            for a in 0..rows.len() {
                out[ra.axis[a]] += ra.sign[a] * v[a];
            }
        }
        None => {
            for (a, row) in rows.iter().enumerate() {
                for ax in 0..3 {
                    out[ax] += row.normal[ax] * v[a];
                }
            }
        }
    }
    out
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
    irho: &[f64; NROW_MAX],
    (rows, axes): Rows,
    ts: f64,
    hessian: HessianKind,
    qp: &mut StageHessian,
) {
    *qp.q = src.q;
    qp.s = src.s;
    qp.r = src.r;
    let nk = rows.len();
    for r in 0..nk + 2 * NU {
        w.iz[r] = 1.0 / c.z[r];
        w.it[r] = 1.0 / c.t[r];
    }
    // M = sum_k D_k n_k n_k^T (for the axes: diag(D_x+ + D_x-, D_y+ + D_y-, D_z+) to the bit)
    let mut dm = [[0.0; 3]; 3];
    for (a, row) in rows.iter().enumerate() {
        let d = c.z[a] / (c.t[a] + irho[a] * c.z[a]);
        w.d[a] = d;
        match axes {
            // d * (+-1) * (+-1) = d, and the zero products are skipped
            Some(ra) => dm[ra.axis[a]][ra.axis[a]] += d,
            None => {
                let n = &row.normal;
                for ax in 0..3 {
                    for bx in 0..3 {
                        dm[ax][bx] += d * n[ax] * n[bx];
                    }
                }
            }
        }
    }
    for ax in 0..3 {
        for bx in 0..3 {
            let dc = dm[ax][bx];
            if ax != bx && dc == 0.0 {
                continue;
            }
            let (ha, hb) = (&w.hv[ax], &w.hv[bx]);
            let (ida, idb) = (&AXIS_IDX[ax], &AXIS_IDX[bx]);
            for k in 0..4 {
                let wk = dc * ha[k];
                for l in 0..4 {
                    qp.q[ida[k]][idb[l]] += wk * hb[l];
                }
                qp.s[2][ida[k]] += wk * w.hu[bx];
            }
            qp.r[2][2] += dc * w.hu[ax] * w.hu[bx];
        }
    }
    for k in 0..2 * NU {
        let r = nk + k;
        let d = c.z[r] * w.it[r];
        w.d[r] = d;
        qp.r[k % NU][k % NU] += d;
    }
    if hessian == HessianKind::Exact {
        let lam = &w.lam;
        // sum_k z_k n_k, as in `evaluate` (the axes: z_x+ - z_x-, ...)
        let wz = row_sum(rows, axes, &c.z);
        let mu = [
            lam[RV] + ts * wz[0],
            lam[RV + 1] + ts * wz[1],
            lam[RV + 2] + ts * wz[2],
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
/// the affine products in the corrector); keeps the rows' right-hand sides `r~` in `w.rt` for
/// the sweep's row recovery ([`recover_stage`]).
#[inline(always)]
fn rhs_stage(
    w: &mut Work,
    c: &Duals,
    (rows, axes): Rows,
    sigma_mu: f64,
    sweep: Sweep,
) -> ([f64; NR], [f64; NU]) {
    let nk = rows.len();
    for r in 0..nk + 2 * NU {
        let mut target = sigma_mu;
        if sweep == Sweep::Corrector {
            target -= w.dta[r] * w.dza[r];
        }
        w.rt[r] = w.rp[r] - c.t[r] + target * w.iz[r];
    }
    let rt = &w.rt;
    let mut wsum = [0.0; 3];
    match axes {
        Some(ra) => {
            for a in 0..rows.len() {
                wsum[ra.axis[a]] += ra.sign[a] * w.d[a] * rt[a];
            }
        }
        None => {
            for (a, row) in rows.iter().enumerate() {
                for ax in 0..3 {
                    wsum[ax] += row.normal[ax] * w.d[a] * rt[a];
                }
            }
        }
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
        let (rl, rh) = (nk + k, nk + NU + k);
        rv[k] += w.d[rh] * rt[rh] - w.d[rl] * rt[rl];
    }
    (qv, rv)
}

/// Row steps of one stage from `(dxi_j, du_j)` and the backward sweep's `r~` (`w.rt`);
/// returns the largest `-dt / t` (as `primal`) and `-dz / z` (as `dual`).
#[inline(always)]
fn recover_stage(
    w: &mut Work,
    irho: &[f64; NROW_MAX],
    (rows, axes): Rows,
    dx: &[f64; NR],
    du: &[f64; NU],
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
    let nk = rows.len();
    let mut cd = [0.0; NROW_MAX];
    match axes {
        Some(ra) => {
            for a in 0..nk {
                cd[a] = ra.sign[a] * hd[ra.axis[a]];
            }
        }
        None => {
            for (a, row) in rows.iter().enumerate() {
                cd[a] = row.along_normal(&hd);
            }
        }
    }
    for i in 0..NU {
        cd[nk + i] = -du[i];
        cd[nk + NU + i] = du[i];
    }
    let (dt, dz) = match sweep {
        Sweep::Corrector => (&mut w.dt, &mut w.dz),
        Sweep::Predictor => (&mut w.dta, &mut w.dza),
    };
    let mut rel_t = [0.0; NROW_MAX];
    let mut rel_z = [0.0; NROW_MAX];
    for r in 0..nk + 2 * NU {
        let dzr = w.d[r] * (cd[r] + w.rt[r]);
        let dtr = -w.rp[r] - cd[r] + irho[r] * dzr;
        dz[r] = dzr;
        dt[r] = dtr;
        rel_t[r] = -dtr * w.it[r];
        rel_z[r] = -dzr * w.iz[r];
    }
    StepLengths {
        primal: tree_max(&rel_t),
        dual: tree_max(&rel_z),
    }
}

/// `max(0, v_0, ..., v_17)` as a balanced tree (independent comparisons, not one chain);
/// unused rows hold 0.
#[inline(always)]
fn tree_max(v: &[f64; NROW_MAX]) -> f64 {
    let m = |a: f64, b: f64| if a > b { a } else { b };
    let a = m(m(v[0], v[1]), m(v[2], v[3]));
    let b = m(m(v[4], v[5]), m(v[6], v[7]));
    let c = m(m(v[8], v[9]), m(v[10], v[11]));
    let d = m(m(v[12], v[13]), m(v[14], v[15]));
    let e = m(m(v[16], v[17]), 0.0);
    m(m(m(a, b), m(c, d)), e)
}
