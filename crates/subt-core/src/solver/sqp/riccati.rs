//! Riccati recursion for the stagewise Newton system of the interior-point SQP: minimize
//! `sum_j 1/2 [dxi; du]^T [Q S^T; S R] [dxi; du] + q^T dxi + r^T du` plus the terminal
//! `1/2 dxi_N^T Q_N dxi_N + q_N^T dxi_N`, subject to `dxi_{j+1} = A_j dxi_j + B_j du_j` and
//! `dxi_0 = 0` (the iterate is a rollout, so the linearized dynamics have no defect).
//!
//! The factorization ([`Riccati::factor_with`]) keeps per stage the feedback
//! `K_j = -Rt^{-1} St` and the Cholesky factor of `Rt_j = R_j + B^T P B`; a solve is two vector
//! sweeps ([`Riccati::backward_with`], [`Riccati::forward_with`]), so the predictor and the
//! corrector share one factorization. The products with `A = I + E` and `B` use their fixed
//! sparsity (16 and 8 entries).

use super::linear::{StageLin, B_COL, B_ROW, E_COL, E_ROW, NR, RP, RPHI, RTH, RUP, RV, RZ};

/// Physical part of the reduced state (without `u_prev`).
const NPHYS: usize = RUP;
/// Entries of `E` in the physical block (the pattern lists them first).
const NE_PHYS: usize = 13;
/// Entries of `B` in the physical rows (listed first).
const NB_PHYS: usize = 5;

/// One stage's quadratic model (Hessian blocks and gradients) in `(xi_j, u_j)`.
#[derive(Debug, Clone, Copy)]
pub struct StageQp {
    /// `Q_j` (11 x 11, full symmetric storage).
    pub q: [[f64; NR]; NR],
    /// `S_j` (3 x 11): the input-state block.
    pub s: [[f64; NR]; 3],
    /// `R_j` (3 x 3).
    pub r: [[f64; 3]; 3],
    /// State gradient `q_j`.
    pub qv: [f64; NR],
    /// Input gradient `r_j`.
    pub rv: [f64; 3],
}

impl Default for StageQp {
    fn default() -> Self {
        StageQp {
            q: [[0.0; NR]; NR],
            s: [[0.0; NR]; 3],
            r: [[0.0; 3]; 3],
            qv: [0.0; NR],
            rv: [0.0; 3],
        }
    }
}

/// The Hessian blocks of one stage as the factorization's callback writes them: `Q_j` into
/// the recursion's own buffer (every entry must be written), `S_j` and `R_j` (zeroed).
pub struct StageHessian<'a> {
    /// `Q_j` (11 x 11, full symmetric storage).
    pub q: &'a mut [[f64; NR]; NR],
    /// `S_j` (3 x 11).
    pub s: [[f64; NR]; 3],
    /// `R_j` (3 x 3).
    pub r: [[f64; 3]; 3],
}

/// Factor of one stage.
#[derive(Debug, Clone, Copy, Default)]
struct StageFactor {
    /// `K_j` (3 x 11).
    k: [[f64; NR]; 3],
    /// Lower Cholesky factor of `Rt_j`; the diagonal is stored inverted.
    l: [[f64; 3]; 3],
    /// Feedforward `k_j = -Rt^{-1} (r_j + B^T p_{j+1})` of the last backward sweep.
    kv: [f64; 3],
}

/// The recursion's workspace for a horizon of `N` stages (allocated once).
#[derive(Debug, Clone)]
pub struct Riccati {
    factors: Vec<StageFactor>,
}

/// Which stage's `Rt_j` was not positive definite.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NotPositiveDefinite(pub usize);

#[inline(always)]
fn chol3(a: &[[f64; 3]; 3]) -> Option<[[f64; 3]; 3]> {
    let mut l = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..=i {
            let mut s = a[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            if i == j {
                if s.is_nan() || s <= 1e-12 * (1.0 + a[i][i].abs()) {
                    return None;
                }
                l[i][i] = 1.0 / s.sqrt();
            } else {
                l[i][j] = s * l[j][j];
            }
        }
    }
    Some(l)
}

/// Solves `L L^T y = b` in place (`L` with inverted diagonal).
#[inline(always)]
fn chol3_solve(l: &[[f64; 3]; 3], b: &mut [f64; 3]) {
    for i in 0..3 {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i][k] * b[k];
        }
        b[i] = s * l[i][i];
    }
    for i in (0..3).rev() {
        let mut s = b[i];
        for k in i + 1..3 {
            s -= l[k][i] * b[k];
        }
        b[i] = s * l[i][i];
    }
}

/// Row `c` of `P_j`: `row[..8] = (row[..8] + m) + sum_t a_t x_t`, then `row -= (V^T V)[c]`
/// (each entry's terms in that order).
#[inline(always)]
fn add_rows(
    row: &mut [f64; NR],
    m: &[f64; NPHYS],
    terms: &[(f64, &[f64; NPHYS])],
    v: &[[f64; NR]; 3],
    c: usize,
) {
    let mut acc = *row;
    for i in 0..NPHYS {
        acc[i] += m[i];
    }
    for &(a, x) in terms {
        for i in 0..NPHYS {
            acc[i] += a * x[i];
        }
    }
    sub_vtv(&mut acc, v, c);
    *row = acc;
}

/// `row -= (V^T V)[c]`.
#[inline(always)]
fn sub_vtv(row: &mut [f64; NR], v: &[[f64; NR]; 3], c: usize) {
    let (a0, a1, a2) = (v[0][c], v[1][c], v[2][c]);
    for jj in 0..NR {
        row[jj] -= a0 * v[0][jj] + a1 * v[1][jj] + a2 * v[2][jj];
    }
}

/// One stage of [`Riccati::factor_with`]: from `P_{j+1}` (`p`) and the stage's Hessian blocks
/// (`Q_j` in `q`, `S_j`, `R_j`) the factor `f`, and unless `last`, `P_j` in `q`; `None` when
/// `Rt_j` is not positive definite.
#[inline(always)]
fn factor_stage(
    lin: &StageLin,
    p: &[[f64; NR]; NR],
    q: &mut [[f64; NR]; NR],
    s_j: &[[f64; NR]; 3],
    r_j: &[[f64; 3]; 3],
    f: &mut StageFactor,
    last: bool,
) -> Option<()> {
    let (e, b) = (&lin.e, &lin.b);
    // B^T P (3 x 11): identity part (u_prev rows) plus the 5 physical entries
    let mut btp = [p[RUP], p[RUP + 1], p[RUP + 2]];
    for k in 0..NB_PHYS {
        let (r, c) = (B_ROW[k], B_COL[k]);
        let bk = b[k];
        let pr = &p[r];
        let row = &mut btp[c];
        for i in 0..NR {
            row[i] += bk * pr[i];
        }
    }
    // St = S + B^T P A; A has zero u_prev columns
    let mut s_t = *s_j;
    for c in 0..3 {
        for i in 0..NPHYS {
            s_t[c][i] += btp[c][i];
        }
    }
    for k in 0..NE_PHYS {
        let (r, c) = (E_ROW[k], E_COL[k]);
        let ek = e[k];
        for row in 0..3 {
            s_t[row][c] += ek * btp[row][r];
        }
    }
    // Rt = R + B^T P B
    let mut r_t = *r_j;
    for c in 0..3 {
        for cc in 0..3 {
            r_t[c][cc] += btp[c][RUP + cc];
        }
    }
    for k in 0..NB_PHYS {
        let (r, c) = (B_ROW[k], B_COL[k]);
        for row in 0..3 {
            r_t[row][c] += b[k] * btp[row][r];
        }
    }
    let l = chol3(&r_t)?;
    // V = L^{-1} St (rows), K = -L^{-T} V
    let mut v = [[0.0; NR]; 3];
    for i in 0..NR {
        let v0 = s_t[0][i] * l[0][0];
        let v1 = (s_t[1][i] - l[1][0] * v0) * l[1][1];
        let v2 = (s_t[2][i] - l[2][0] * v0 - l[2][1] * v1) * l[2][2];
        v[0][i] = v0;
        v[1][i] = v1;
        v[2][i] = v2;
    }
    let mut kk = [[0.0; NR]; 3];
    for i in 0..NR {
        let k2 = -v[2][i] * l[2][2];
        let k1 = (-v[1][i] - l[2][1] * k2) * l[1][1];
        let k0 = (-v[0][i] - l[1][0] * k1 - l[2][0] * k2) * l[0][0];
        kk[0][i] = k0;
        kk[1][i] = k1;
        kk[2][i] = k2;
    }
    f.k = kk;
    f.l = l;
    if last {
        return Some(());
    }
    // P_j = Q + A^T P A - V^T V in the stage buffer; physical block of A^T P A:
    // M = P_pp (I + E), A^T P A = M + E^T M
    // (the columns of E in the pattern's order: each sum as the loop over the pattern)
    let mut m = [[0.0; NPHYS]; NPHYS];
    for i in 0..NPHYS {
        let pi = &p[i];
        m[i] = [
            pi[RZ],
            pi[RV] + e[1] * pi[RV] + e[11] * pi[RP],
            pi[RV + 1] + e[4] * pi[RV + 1] + e[12] * pi[RP + 1],
            pi[RV + 2] + e[0] * pi[RZ] + e[6] * pi[RV + 2],
            pi[RPHI] + e[2] * pi[RV] + e[5] * pi[RV + 1] + e[7] * pi[RV + 2] + e[9] * pi[RPHI],
            pi[RTH] + e[3] * pi[RV] + e[8] * pi[RV + 2] + e[10] * pi[RTH],
            pi[RP],
            pi[RP + 1],
        ];
    }
    // Q + M + E^T M row by row: row c of E^T M is the sum of e_k M[E_ROW[k]] over the
    // entries k of column c of E, in the pattern's order
    add_rows(&mut q[RZ], &m[RZ], &[], &v, RZ);
    add_rows(&mut q[RV], &m[RV], &[(e[1], &m[RV]), (e[11], &m[RP])], &v, RV);
    add_rows(
        &mut q[RV + 1],
        &m[RV + 1],
        &[(e[4], &m[RV + 1]), (e[12], &m[RP + 1])],
        &v,
        RV + 1,
    );
    add_rows(
        &mut q[RV + 2],
        &m[RV + 2],
        &[(e[0], &m[RZ]), (e[6], &m[RV + 2])],
        &v,
        RV + 2,
    );
    add_rows(
        &mut q[RPHI],
        &m[RPHI],
        &[
            (e[2], &m[RV]),
            (e[5], &m[RV + 1]),
            (e[7], &m[RV + 2]),
            (e[9], &m[RPHI]),
        ],
        &v,
        RPHI,
    );
    add_rows(
        &mut q[RTH],
        &m[RTH],
        &[(e[3], &m[RV]), (e[8], &m[RV + 2]), (e[10], &m[RTH])],
        &v,
        RTH,
    );
    add_rows(&mut q[RP], &m[RP], &[], &v, RP);
    add_rows(&mut q[RP + 1], &m[RP + 1], &[], &v, RP + 1);
    for i in RUP..NR {
        sub_vtv(&mut q[i], &v, i);
    }
    Some(())
}

impl Riccati {
    /// Workspace for `n` stages.
    pub fn new(n: usize) -> Self {
        Riccati {
            factors: vec![StageFactor::default(); n],
        }
    }

    /// Factors the system whose stage `j` Hessian blocks `stage(j, &mut h)` writes (see
    /// [`StageHessian`]), with terminal Hessian `q_n`.
    ///
    /// (A backward vector sweep fused into this loop was miscompiled by rustc 1.95 at
    /// `opt-level = 3`, giving wrong steps that the unit test below caught; opt-levels 1 and 2
    /// were correct. The vector sweep is therefore always the separate [`Riccati::backward_with`].)
    ///
    /// Uses `A = diag(I_8 + E_phys, 0_3)` (the `u_prev` block of `A` is zero) and
    /// `B = [B_phys; I_3]`; `P_j = Q_j + A^T P A - V^T V` with `V = L^{-1} St`, `Rt = L L^T`.
    #[inline(always)]
    pub fn factor_with<F: FnMut(usize, &mut StageHessian)>(
        &mut self,
        lin: &[StageLin],
        q_n: &[[f64; NR]; NR],
        mut stage: F,
    ) -> Result<(), NotPositiveDefinite> {
        let n = self.factors.len();
        // P_{j+1} and the stage buffer (Q_j, becoming P_j) alternate between two buffers
        let mut bufs = [*q_n, [[0.0; NR]; NR]];
        let (lo, hi) = bufs.split_at_mut(1);
        let (mut p, mut q) = (&mut lo[0], &mut hi[0]);
        for j in (0..n).rev() {
            let mut h = StageHessian {
                q: &mut *q,
                s: [[0.0; NR]; 3],
                r: [[0.0; 3]; 3],
            };
            stage(j, &mut h);
            let StageHessian { q: qb, s, r } = h;
            factor_stage(&lin[j], p, qb, &s, &r, &mut self.factors[j], j == 0)
                .ok_or(NotPositiveDefinite(j))?;
            if j == 0 {
                break;
            }
            std::mem::swap(&mut p, &mut q);
        }
        Ok(())
    }

    /// Backward vector sweep with the last factorization for the gradients `rhs(j) = (q_j, r_j)`
    /// and the terminal gradient `qv_n`.
    #[inline(always)]
    pub fn backward_with<F: FnMut(usize) -> ([f64; NR], [f64; 3])>(
        &mut self,
        lin: &[StageLin],
        qv_n: &[f64; NR],
        mut rhs: F,
    ) {
        let n = self.factors.len();
        let mut p = *qv_n;
        for j in (0..n).rev() {
            let (qv, rv) = rhs(j);
            let (atp, btp) = lin[j].apply_transpose(&p);
            let f = &mut self.factors[j];
            let rt = [rv[0] + btp[0], rv[1] + btp[1], rv[2] + btp[2]];
            let mut kv = [-rt[0], -rt[1], -rt[2]];
            chol3_solve(&f.l, &mut kv);
            f.kv = kv;
            if j == 0 {
                break;
            }
            let mut pn = [0.0; NR];
            for i in 0..NR {
                pn[i] = qv[i] + atp[i] + f.k[0][i] * rt[0] + f.k[1][i] * rt[1] + f.k[2][i] * rt[2];
            }
            p = pn;
        }
    }

    /// Forward sweep: `du_j = K_j dxi_j + k_j`, `dxi_{j+1} = A dxi_j + B du_j` (`dxi_0 = 0`),
    /// calling `visit(j, dxi_j, du_j)` at every stage.
    #[inline(always)]
    pub fn forward_with<F: FnMut(usize, &[f64; NR], &[f64; 3])>(
        &self,
        lin: &[StageLin],
        du: &mut [[f64; 3]],
        dx: &mut [[f64; NR]],
        mut visit: F,
    ) {
        dx[0] = [0.0; NR];
        for (j, f) in self.factors.iter().enumerate() {
            let x = dx[j];
            let mut u = f.kv;
            if j > 0 {
                for (c, uc) in u.iter_mut().enumerate() {
                    let mut s = 0.0;
                    for i in 0..NR {
                        s += f.k[c][i] * x[i];
                    }
                    *uc += s;
                }
            }
            du[j] = u;
            visit(j, &x, &u);
            dx[j + 1] = lin[j].apply(&x, &u);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::linear::{StageLin, StepConstants};
    use super::*;

    /// Dense check: the Riccati step satisfies the KKT conditions of a small random problem,
    /// with the model's linearizations and with every entry of the `E` and `B` patterns
    /// random (the factorization spells the pattern out entry by entry: a wrong index there
    /// shows only where two entries differ, which the model's often do not).
    #[test]
    fn riccati_matches_condensed_optimality() {
        kkt_residual_is_small(false);
        kkt_residual_is_small(true);
    }

    fn kkt_residual_is_small(random_pattern: bool) {
        let c = StepConstants {
            ts_s: 0.05,
            vel_decay: [0.995, 0.995, 0.99],
            att_decay: [-0.1, -0.1],
            att_gain: [0.1, 0.1],
        };
        let n = 6;
        let mut seed = 1u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let mut lin: Vec<StageLin> = (0..n)
            .map(|_| StageLin::new(&c, rnd(), rnd(), 9.8 + rnd()))
            .collect();
        if random_pattern {
            // the physical entries; the u_prev shift (E's -1, B's 1) is structure
            for l in lin.iter_mut() {
                let (e, b) = (&mut l.e[..NE_PHYS], &mut l.b[..NB_PHYS]);
                e.iter_mut().chain(b.iter_mut()).for_each(|v| *v = rnd());
            }
        }
        let mut qp = vec![StageQp::default(); n];
        for st in qp.iter_mut() {
            for i in 0..NR {
                st.q[i][i] = 1.0 + rnd().abs();
                st.qv[i] = rnd();
            }
            for i in 0..3 {
                st.r[i][i] = 2.0 + rnd().abs();
                st.rv[i] = rnd();
                st.s[i][RUP_TEST + i] = -0.5;
                st.s[i][i + 3] = 0.1 * rnd();
            }
            let off = 0.1 * rnd();
            st.q[4][5] += off;
            st.q[5][4] += off;
        }
        let mut qn = [[0.0; NR]; NR];
        let mut qnv = [0.0; NR];
        for i in 0..NR {
            qn[i][i] = 1.0;
            qnv[i] = rnd();
        }
        let mut ric = Riccati::new(n);
        ric.factor_with(&lin, &qn, |j, h| {
            *h.q = qp[j].q;
            h.s = qp[j].s;
            h.r = qp[j].r;
        })
        .unwrap();
        let mut du = vec![[0.0; 3]; n];
        let mut dx = vec![[0.0; NR]; n + 1];
        // KKT residual of a step: lam_N = Qn x_N + q_N; lam_j = Q x + S^T u + q + A^T lam_{j+1};
        // stationarity in u: R u + S x + r + B^T lam_{j+1} = 0
        let kkt = |du: &[[f64; 3]], dx: &[[f64; NR]]| -> f64 {
            let mut worst: f64 = 0.0;
            let mut lam = [0.0; NR];
            for i in 0..NR {
                lam[i] = qnv[i];
                for k in 0..NR {
                    lam[i] += qn[i][k] * dx[n][k];
                }
            }
            for j in (0..n).rev() {
                let (atl, btl) = lin[j].apply_transpose(&lam);
                for c in 0..3 {
                    let mut g = qp[j].rv[c] + btl[c];
                    for k in 0..3 {
                        g += qp[j].r[c][k] * du[j][k];
                    }
                    for k in 0..NR {
                        g += qp[j].s[c][k] * dx[j][k];
                    }
                    worst = worst.max(g.abs());
                }
                let mut nl = [0.0; NR];
                for i in 0..NR {
                    nl[i] = qp[j].qv[i] + atl[i];
                    for k in 0..NR {
                        nl[i] += qp[j].q[i][k] * dx[j][k];
                    }
                    for k in 0..3 {
                        nl[i] += qp[j].s[k][i] * du[j][k];
                    }
                }
                lam = nl;
            }
            worst
        };
        ric.backward_with(&lin, &qnv, |j| (qp[j].qv, qp[j].rv));
        ric.forward_with(&lin, &mut du, &mut dx, |_, _, _| {});
        let residual = kkt(&du, &dx);
        assert!(
            residual < 1e-10,
            "KKT residual {residual:e} (random pattern: {random_pattern})"
        );
    }

    const RUP_TEST: usize = super::super::linear::RUP;
}
