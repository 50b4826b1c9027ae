//! Linearization of the `sqp` backend's KKT system at a rollout: the Euler rollout of `u`
//! and its rows `g` (collision rows `s_k - d_{k,j} + Ts n_k . v_{j+1}`, docs/ocp_planes.md
//! "Constraints", the paper's `d_s - d^a_j - ddot^a_{j+1} Ts` for the axis normals; box rows), the stage Jacobians ([`StageLin`]), the Lagrangian's partial gradients, the primal
//! residuals `g + t - z / rho` and the costates (a backward sweep), and the residuals of the
//! convergence test.

use super::linear::{StageLin, NR, RUP, RV, RZ};
use super::newton::row_sum;
use super::workspace::{CostAndViolation, SqpSolver, AXIS_IDX};
use crate::model::{euler_step_trig, idx, NU, NX};
use crate::ocp::planes::PlanesParams;

/// Whether [`SqpSolver::evaluate`] finds `u` rolled out already.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Rollout {
    /// [`SqpSolver::rollout`] ran on this `u` (the first evaluation of a run).
    Done,
    /// Roll out while linearizing (one pass over the stages).
    Fused,
}

/// The residuals of one evaluated iterate, as the convergence test reads them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Residuals {
    /// `||grad_u L||_inf`.
    pub(super) stationarity: f64,
    /// The cost `J`.
    pub(super) cost: f64,
    /// Mean `z t` over all rows.
    pub(super) complementarity: f64,
    /// Largest primal residual `|g + t - z / rho|`.
    pub(super) primal: f64,
}

impl SqpSolver {
    /// Starts a rollout at `p.x0` (the core states; the model's five distance entries stay 0,
    /// the rows' distances are `ds`).
    #[inline(always)]
    fn start_rollout(&mut self, p: &PlanesParams) {
        self.xs[0] = [0.0; NX];
        self.xs[0][..6].copy_from_slice(&p.x0);
        for (d, r) in self.ds[0].iter_mut().zip(self.rows.as_slice()) {
            *d = r.distance_m;
        }
    }

    /// Stage `j` of the rollout: `x_{j+1}`, the row distances `d_{k,j+1}` and the rows `g` of
    /// stage `j` (in the order of `ocp::planes::PlanesOcp`, which for the axis normals is
    /// `Ocp`'s to the bit).
    #[inline(always)]
    fn rollout_stage(&mut self, j: usize, uj: &[f64; NU]) {
        let ts = self.consts.ts_s;
        // the roll and pitch sines and cosines, kept for the stage's linearization
        let x = &self.xs[j];
        let trig = (x[idx::PHI].sin_cos(), x[idx::THETA].sin_cos());
        self.trig[j] = trig;
        let next = euler_step_trig(&self.model, ts, x, uj, trig.0, trig.1);
        let rows = self.rows.as_slice();
        let k = rows.len();
        let (x, g) = (&self.xs[j], &mut self.work[j].g);
        let (v, vn) = (&x[idx::VX..=idx::VZ], &next[idx::VX..=idx::VZ]);
        for (r, row) in rows.iter().enumerate() {
            let d = self.ds[j][r];
            g[r] = row.safety_at(ts * (j + 1) as f64) - d + ts * row.along_normal(vn);
            self.ds[j + 1][r] = d + ts * -row.along_normal(v);
        }
        for i in 0..NU {
            g[k + i] = self.lo[i] - uj[i];
            g[k + NU + i] = uj[i] - self.hi[i];
        }
        self.xs[j + 1] = next;
    }

    /// Rolls out `u` from `p.x0` and evaluates all rows `g` (collision and box).
    #[inline(always)]
    pub(super) fn rollout(&mut self, p: &PlanesParams, u: &[f64]) {
        self.start_rollout(p);
        for j in 0..self.n {
            let uj = [u[NU * j], u[NU * j + 1], u[NU * j + 2]];
            self.rollout_stage(j, &uj);
        }
    }

    /// Linearizes at the rollout of `u`: stage Jacobians, the Lagrangian's partial gradients,
    /// primal residuals, costates; and the residuals the convergence test reads.
    #[inline(always)]
    pub(super) fn evaluate(&mut self, p: &PlanesParams, u: &[f64], rollout: Rollout) -> Residuals {
        // a copy (plain numbers, no allocation): the fused rollout borrows `self` mutably
        let s = &self.ocp_settings.clone();
        let n = self.n;
        let ts = self.consts.ts_s;
        let vr = [p.vx_ref_mps, p.vy_ref_mps, 0.0];
        let (mut cost, mut comp, mut rpmax) = (0.0, 0.0, 0.0f64);
        let (k, nrow) = (self.k(), self.nrow());
        if rollout == Rollout::Fused {
            self.start_rollout(p);
        }
        for j in 0..n {
            let uj = [u[NU * j], u[NU * j + 1], u[NU * j + 2]];
            if rollout == Rollout::Fused {
                // the rollout, fused: x_{j+1} and the rows of stage j
                self.rollout_stage(j, &uj);
            }
            let x = &self.xs[j];
            // (the sines and cosines of the rollout of x_j: as StageLin::new computes them)
            let (phi, theta) = self.trig[j];
            let lin = StageLin::from_trig(&self.consts, phi, theta, uj[2]);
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
                lr[i] += c.z[k + NU + i] - c.z[k + i];
            }
            // sum_k z_k n_k (for the axes: [z_x+ - z_x-, z_y+ - z_y-, z_z+] to the bit)
            let wz = row_sum(self.rows.as_slice(), self.axes.as_ref(), &c.z);
            for ax in 0..3 {
                for k in 0..4 {
                    lq[AXIS_IDX[ax][k]] += wz[ax] * w.hv[ax][k];
                }
                lr[2] += wz[ax] * w.hu[ax];
            }
            w.lq = lq;
            w.lr = lr;
            for r in 0..nrow {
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
            for a in 0..k {
                viol = viol.max(w.g[a]);
                zmax = zmax.max(c.z[a]);
                sq += w.g[a].max(0.0) * w.g[a].max(0.0);
            }
        }
        self.violation_sq = sq;
        self.last_eval = CostAndViolation {
            cost,
            max_violation_m: viol,
        };
        self.zmax = zmax;
        Residuals {
            stationarity: gmax,
            cost,
            complementarity: comp / (nrow * n) as f64,
            primal: rpmax,
        }
    }
}
