//! The measurement updates of the [`Ekf`]: optical-flow velocity and downward range, fused
//! with a chi-square gate and the Joseph-form covariance update, and the re-initializations
//! after a run of outliers.

use super::{Ekf, MIN_VARIANCE};
use crate::estimator::kinematics::{flow_model, sidx, N_STATES};
use crate::estimator::linalg::{cholesky, cholesky_solve, identity, mul, mul_bt, Mat};
use crate::estimator::outcome::{Rejection, UpdateOutcome};
use crate::estimator::settings::FlowFrame;

/// Why a fusion did not happen.
enum FuseFailure {
    Gated(f64),
    Numerical,
}

impl Ekf {
    /// Fuses an optical-flow velocity `v_body_mps = [vx, vy]` [m/s] in the frame of
    /// `estimator.flow_frame` (default: body axes), with standard deviation `std_mps` [m/s]
    /// per axis (raised to `estimator.flow_std_min_mps`; see [`Ekf::default_flow_std_mps`]).
    /// Chi-square gated with `estimator.flow_gate_chi2`; a run of outliers re-initializes
    /// `vx, vy` (`estimator.flow_reinit_after_gated`).
    pub fn update_flow(&mut self, v_body_mps: [f64; 2], std_mps: f64) -> UpdateOutcome {
        if !(v_body_mps.iter().all(|v| v.is_finite()) && std_mps.is_finite()) {
            return UpdateOutcome::Rejected(Rejection::NonFinite);
        }
        if std_mps <= 0.0 {
            return UpdateOutcome::Rejected(Rejection::BadStd);
        }
        let var = std_mps.max(self.settings.flow_std_min_mps).powi(2);
        let (predicted, h) = flow_model(&self.x, self.settings.flow_frame);
        let innovation = [v_body_mps[0] - predicted[0], v_body_mps[1] - predicted[1]];
        let r = [[var, 0.0], [0.0, var]];
        let reinit_after = self.settings.flow_reinit_after_gated;
        let outcome = match self.fuse(&innovation, &h, &r, self.settings.flow_gate_chi2) {
            Ok(test_ratio) => {
                self.flow_gated_run = 0;
                UpdateOutcome::Fused { test_ratio }
            }
            Err(FuseFailure::Gated(test_ratio)) => {
                self.flow_gated_run = self.flow_gated_run.saturating_add(1);
                if reinit_after == 0 || self.flow_gated_run < reinit_after {
                    return UpdateOutcome::Gated { test_ratio };
                }
                self.reinit_horizontal_velocity(&v_body_mps, var);
                UpdateOutcome::Reinitialized
            }
            Err(FuseFailure::Numerical) => UpdateOutcome::Rejected(Rejection::Numerical),
        };
        self.checked(outcome)
    }

    /// Fuses the downward single-beam range `range_m` \[m\] (along body -z) as the altitude
    /// `z_m = r cos(phi) cos(theta)` with standard deviation `estimator.range_std_m` scaled
    /// by the same factor. Chi-square gated with `estimator.range_gate_chi2`, so a spike or a
    /// short step in the floor is ignored; a persistent one re-initializes `z`
    /// (`estimator.range_reinit_after_gated`).
    pub fn update_range_down(&mut self, range_m: f64) -> UpdateOutcome {
        let s = &self.settings;
        if range_m == f64::INFINITY {
            return UpdateOutcome::Rejected(Rejection::RangeOutOfLimits);
        }
        if !range_m.is_finite() {
            return UpdateOutcome::Rejected(Rejection::NonFinite);
        }
        if range_m < s.range_min_m || range_m > s.range_max_m {
            return UpdateOutcome::Rejected(Rejection::RangeOutOfLimits);
        }
        let tilt_cos = self.x[sidx::PHI].cos() * self.x[sidx::THETA].cos();
        if tilt_cos < s.range_max_tilt_rad.cos() {
            return UpdateOutcome::Rejected(Rejection::TooTilted);
        }
        let altitude = range_m * tilt_cos;
        let var = (s.range_std_m * tilt_cos).powi(2);
        let mut h = [[0.0; N_STATES]; 1];
        h[0][sidx::Z] = 1.0;
        let innovation = [altitude - self.x[sidx::Z]];
        let reinit_after = s.range_reinit_after_gated;
        let outcome = match self.fuse(&innovation, &h, &[[var]], s.range_gate_chi2) {
            Ok(test_ratio) => {
                self.range_gated_run = 0;
                self.last_range_altitude_m = Some(altitude);
                UpdateOutcome::Fused { test_ratio }
            }
            Err(FuseFailure::Gated(test_ratio)) => {
                self.range_gated_run = self.range_gated_run.saturating_add(1);
                if reinit_after == 0 || self.range_gated_run < reinit_after {
                    return UpdateOutcome::Gated { test_ratio };
                }
                self.reinit_altitude(altitude, var);
                UpdateOutcome::Reinitialized
            }
            Err(FuseFailure::Numerical) => UpdateOutcome::Rejected(Rejection::Numerical),
        };
        self.checked(outcome)
    }

    /// Kalman update with innovation `y`, Jacobian `H` and noise `R`, gated at `gate`
    /// (chi-square on `y^T S^-1 y`). Joseph form. Returns the test ratio.
    fn fuse<const M: usize>(
        &mut self,
        y: &[f64; M],
        h: &Mat<M, N_STATES>,
        r: &Mat<M, M>,
        gate: f64,
    ) -> Result<f64, FuseFailure> {
        let pht: Mat<N_STATES, M> = mul_bt(&self.p, h);
        let mut s = mul(h, &pht);
        for i in 0..M {
            for j in 0..M {
                s[i][j] += r[i][j];
            }
        }
        let l = cholesky(&s).ok_or(FuseFailure::Numerical)?;
        let s_inv_y = cholesky_solve(&l, y);
        let d2: f64 = y.iter().zip(s_inv_y.iter()).map(|(a, b)| a * b).sum();
        let test_ratio = d2 / gate;
        if !test_ratio.is_finite() {
            return Err(FuseFailure::Numerical);
        }
        if test_ratio > 1.0 {
            return Err(FuseFailure::Gated(test_ratio));
        }
        // K = P H^T S^-1; row i of K solves S k_i = (P H^T)_i since S is symmetric.
        let mut k = [[0.0; M]; N_STATES];
        for (ki, phti) in k.iter_mut().zip(pht.iter()) {
            *ki = cholesky_solve(&l, phti);
        }
        for (xi, ki) in self.x.iter_mut().zip(k.iter()) {
            *xi += ki.iter().zip(y.iter()).map(|(a, b)| a * b).sum::<f64>();
        }
        // Joseph form: P = (I - K H) P (I - K H)^T + K R K^T.
        let mut ikh = identity::<N_STATES>();
        let kh = mul(&k, h);
        for i in 0..N_STATES {
            for j in 0..N_STATES {
                ikh[i][j] -= kh[i][j];
            }
        }
        let ikh_p = mul(&ikh, &self.p);
        let mut p = mul_bt(&ikh_p, &ikh);
        let kr = mul(&k, r);
        let krk = mul_bt(&kr, &k);
        for i in 0..N_STATES {
            for j in 0..N_STATES {
                p[i][j] += krk[i][j];
            }
        }
        self.p = p;
        self.condition_covariance();
        Ok(test_ratio)
    }

    /// `vx, vy <-` the values that reproduce the flow measurement `m` exactly (given `vz`,
    /// roll and pitch), decorrelated from the rest, variance `var` each.
    fn reinit_horizontal_velocity(&mut self, m: &[f64; 2], var: f64) {
        let (vx, vy) = match self.settings.flow_frame {
            FlowFrame::Heading => (m[0], m[1]),
            FlowFrame::Body => {
                // Inverse of kinematics::flow_model, linear in (vx, vy).
                let (sp, cp) = self.x[sidx::PHI].sin_cos();
                let (st, ct) = self.x[sidx::THETA].sin_cos();
                let vz = self.x[sidx::VZ];
                let vx = (m[0] + st * vz) / ct;
                (vx, (m[1] - st * sp * vx - ct * sp * vz) / cp)
            }
        };
        self.x[sidx::VX] = vx;
        self.x[sidx::VY] = vy;
        for k in [sidx::VX, sidx::VY] {
            for i in 0..N_STATES {
                self.p[k][i] = 0.0;
                self.p[i][k] = 0.0;
            }
            self.p[k][k] = var.max(MIN_VARIANCE);
        }
        self.flow_gated_run = 0;
    }

    /// `z <- altitude`, decorrelated from the rest, variance `var` (a floor that moved).
    fn reinit_altitude(&mut self, altitude: f64, var: f64) {
        let z = sidx::Z;
        self.x[z] = altitude;
        for i in 0..N_STATES {
            self.p[z][i] = 0.0;
            self.p[i][z] = 0.0;
        }
        self.p[z][z] = var.max(MIN_VARIANCE);
        self.range_gated_run = 0;
        self.last_range_altitude_m = Some(altitude);
    }
}
