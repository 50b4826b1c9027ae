//! The EKF itself: state, covariance, predict from the IMU, fuse flow and range.
//!
//! PX4 style: no clock, no topics. The caller feeds the IMU at its rate with the measured
//! `dt_s` ([`Ekf::predict`]) and each measurement when it arrives ([`Ekf::update_flow`],
//! [`Ekf::update_range_down`]); every call returns an outcome saying what happened. Bad input
//! (NaN, inf, `dt <= 0`, implausible values) is refused and leaves the filter untouched; a
//! filter whose state or covariance left its sane envelope resets itself to a safe prior and
//! says so. The covariance update is the Joseph form, symmetrized, so it stays symmetric
//! positive definite. Nothing allocates.

use super::kinematics::{derivative, euler_rate_map, flow_model, jacobian, sidx, N_STATES};
use super::linalg::{all_finite, cholesky, cholesky_solve, identity, mul, mul_bt, symmetrize, Mat};
use super::settings::{EstimatorSettings, FlowFrame};
use crate::validate::ConfigError;

/// Smallest variance kept on the diagonal of `P` (keeps it positive definite).
const MIN_VARIANCE: f64 = 1e-12;
/// A variance above this counts as divergence.
const MAX_VARIANCE: f64 = 1e8;

/// Why an input was refused. The filter is unchanged when an input is refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rejection {
    /// A NaN or infinite value (measurement, IMU sample, standard deviation or prior).
    NonFinite,
    /// `dt_s <= 0` or above `estimator.max_dt_s`.
    BadDt,
    /// A gyro or accelerometer sample beyond `estimator.gyro_max_rps` / `accel_max_mps2`.
    ImplausibleImu,
    /// A measurement standard deviation `<= 0`.
    BadStd,
    /// A range outside `[estimator.range_min_m, estimator.range_max_m]` (`+inf` = no return).
    RangeOutOfLimits,
    /// Tilt beyond `estimator.range_max_tilt_rad`: the beam does not hit the floor below.
    TooTilted,
    /// The innovation covariance was not positive definite (should not happen).
    Numerical,
}

/// Why the filter reset itself to its safe prior.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ResetReason {
    /// A state or covariance entry became NaN or infinite.
    NonFinite,
    /// Roll or pitch beyond `estimator.diverged_tilt_rad`.
    TiltLimit,
    /// A velocity beyond `estimator.diverged_speed_mps`.
    SpeedLimit,
    /// A variance beyond 1e8 or a covariance that lost positive definiteness.
    Covariance,
}

/// What [`Ekf::predict`] did.
#[must_use]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PredictOutcome {
    /// State and covariance propagated by `dt_s`.
    Propagated,
    /// The sample was refused; nothing changed.
    Rejected(Rejection),
    /// The prediction diverged; the filter reset itself to its safe prior.
    Reset(ResetReason),
}

/// What a measurement update did.
#[must_use]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum UpdateOutcome {
    /// Fused. `test_ratio = (y^T S^-1 y) / gate` is in `[0, 1]`.
    Fused {
        /// Normalized innovation squared over the chi-square gate [-].
        test_ratio: f64,
    },
    /// Outlier: `test_ratio > 1`, not fused; nothing changed.
    Gated {
        /// Normalized innovation squared over the chi-square gate [-].
        test_ratio: f64,
    },
    /// The measurement was refused before the test; nothing changed.
    Rejected(Rejection),
    /// Too many consecutive outliers: the measurement is right and the filter is not.
    /// Range (`estimator.range_reinit_after_gated`): the floor has moved, `z` was set to this
    /// measurement's altitude. Flow (`estimator.flow_reinit_after_gated`): the velocity was
    /// lost (e.g. an IMU outage), `vx, vy` were set to reproduce this measurement.
    Reinitialized,
    /// The update diverged; the filter reset itself to its safe prior.
    Reset(ResetReason),
}

impl UpdateOutcome {
    /// True if the measurement changed the estimate (fused or re-initialized `z`).
    pub fn is_used(&self) -> bool {
        matches!(self, UpdateOutcome::Fused { .. } | UpdateOutcome::Reinitialized)
    }
}

/// An initial state for [`Ekf::reset`]; the biases start at zero, the covariance at the
/// `estimator.init_std_*` settings. `Default` is level and at rest on the floor.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Prior {
    /// Altitude `z` \[m\].
    pub z_m: f64,
    /// Velocity `[vx, vy, vz]` in the yaw-aligned body frame [m/s].
    pub v_body_mps: [f64; 3],
    /// Roll `phi` \[rad\].
    pub roll_rad: f64,
    /// Pitch `theta` \[rad\].
    pub pitch_rad: f64,
}

/// The filter's estimate, in the NMPC's vocabulary.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Altitude above the floor `z` \[m\].
    pub z_m: f64,
    /// Velocity `[vx, vy, vz]` [m/s] in the yaw-aligned body frame (x forward, y left in the
    /// horizontal plane, z up): the NMPC model's `vx, vy, vz`.
    pub v_body_mps: [f64; 3],
    /// Roll `phi` \[rad\] (positive tilts the thrust toward -y).
    pub roll_rad: f64,
    /// Pitch `theta` \[rad\] (positive tilts the thrust toward +x).
    pub pitch_rad: f64,
    /// Gyro biases `[b_p, b_q]` [rad/s] (subtracted from the measured rates).
    pub gyro_bias_rps: [f64; 2],
    /// Accelerometer z bias `b_az` [m/s^2] (subtracted from the measured specific force).
    pub accel_bias_z_mps2: f64,
    /// Diagonal of the covariance, in state order
    /// `[z, vx, vy, vz, phi, theta, b_p, b_q, b_az]` (SI units squared).
    pub variance: [f64; N_STATES],
    /// How many times the filter reset itself since construction (divergence resets only).
    pub resets: u32,
}

impl Estimate {
    /// The first six NMPC states `[z, vx, vy, vz, phi, theta]` (`crate::model::idx` order).
    pub fn model_state(&self) -> [f64; 6] {
        [
            self.z_m,
            self.v_body_mps[0],
            self.v_body_mps[1],
            self.v_body_mps[2],
            self.roll_rad,
            self.pitch_rad,
        ]
    }

    /// Standard deviations (square roots of [`Estimate::variance`]).
    pub fn std(&self) -> [f64; N_STATES] {
        self.variance.map(f64::sqrt)
    }
}

/// Why a fusion did not happen.
enum FuseFailure {
    Gated(f64),
    Numerical,
}

/// Extended Kalman filter for `[z, vx, vy, vz, phi, theta]` plus the biases `b_p, b_q, b_az`
/// (module [`crate::estimator`] documents the model).
#[derive(Debug, Clone)]
pub struct Ekf {
    settings: EstimatorSettings,
    x: [f64; N_STATES],
    p: Mat<N_STATES, N_STATES>,
    range_gated_run: u32,
    flow_gated_run: u32,
    last_range_altitude_m: Option<f64>,
    resets: u32,
}

impl Ekf {
    /// Validates the settings, then builds a filter at the default [`Prior`] (level, at rest,
    /// `z = 0`).
    pub fn new(settings: &EstimatorSettings) -> Result<Self, ConfigError> {
        settings.validate()?;
        let mut ekf = Ekf {
            settings: settings.clone(),
            x: [0.0; N_STATES],
            p: [[0.0; N_STATES]; N_STATES],
            range_gated_run: 0,
            flow_gated_run: 0,
            last_range_altitude_m: None,
            resets: 0,
        };
        ekf.set_prior(&Prior::default());
        Ok(ekf)
    }

    /// The settings the filter runs with.
    pub fn settings(&self) -> &EstimatorSettings {
        &self.settings
    }

    /// Restarts from `prior` (biases zero, covariance from the `init_std_*` settings).
    /// A non-finite prior is refused and the filter is unchanged.
    pub fn reset(&mut self, prior: &Prior) -> Result<(), Rejection> {
        let values = [prior.z_m, prior.roll_rad, prior.pitch_rad];
        if !values
            .iter()
            .chain(prior.v_body_mps.iter())
            .all(|v| v.is_finite())
        {
            return Err(Rejection::NonFinite);
        }
        self.set_prior(prior);
        self.last_range_altitude_m = None;
        Ok(())
    }

    /// Propagates with one IMU sample: body rates `gyro_rps = [p, q, r]` [rad/s] and specific
    /// force `accel_mps2 = [f_x, f_y, f_z]` [m/s^2] (reads `+g` on z at hover), held over
    /// `dt_s` \[s\] (the time since the previous sample).
    pub fn predict(&mut self, gyro_rps: [f64; 3], accel_mps2: [f64; 3], dt_s: f64) -> PredictOutcome {
        let s = &self.settings;
        if !(dt_s.is_finite() && dt_s > 0.0 && dt_s <= s.max_dt_s) {
            return PredictOutcome::Rejected(Rejection::BadDt);
        }
        if !gyro_rps.iter().chain(accel_mps2.iter()).all(|v| v.is_finite()) {
            return PredictOutcome::Rejected(Rejection::NonFinite);
        }
        if gyro_rps.iter().any(|w| w.abs() > s.gyro_max_rps)
            || accel_mps2.iter().any(|a| a.abs() > s.accel_max_mps2)
        {
            return PredictOutcome::Rejected(Rejection::ImplausibleImu);
        }
        self.propagate_state(&gyro_rps, &accel_mps2, dt_s);
        match self.check_health() {
            Some(reason) => PredictOutcome::Reset(reason),
            None => PredictOutcome::Propagated,
        }
    }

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

    /// The flow standard deviation the settings give at the current altitude,
    /// `sigma_f0 + k_f max(z, 0)` [m/s], for callers whose sensor reports no quality.
    pub fn default_flow_std_mps(&self) -> f64 {
        self.settings.flow_std_mps + self.settings.flow_std_per_m * self.x[sidx::Z].max(0.0)
    }

    /// The current estimate.
    pub fn estimate(&self) -> Estimate {
        let x = &self.x;
        let mut variance = [0.0; N_STATES];
        for (i, v) in variance.iter_mut().enumerate() {
            *v = self.p[i][i];
        }
        Estimate {
            z_m: x[sidx::Z],
            v_body_mps: [x[sidx::VX], x[sidx::VY], x[sidx::VZ]],
            roll_rad: x[sidx::PHI],
            pitch_rad: x[sidx::THETA],
            gyro_bias_rps: [x[sidx::BP], x[sidx::BQ]],
            accel_bias_z_mps2: x[sidx::BAZ],
            variance,
            resets: self.resets,
        }
    }

    /// The full state `[z, vx, vy, vz, phi, theta, b_p, b_q, b_az]`.
    pub fn state(&self) -> [f64; N_STATES] {
        self.x
    }

    /// The full covariance `P` (symmetric positive definite), state order as [`Ekf::state`].
    pub fn covariance(&self) -> Mat<N_STATES, N_STATES> {
        self.p
    }

    fn set_prior(&mut self, prior: &Prior) {
        let s = &self.settings;
        let mut x = [0.0; N_STATES];
        x[sidx::Z] = prior.z_m;
        x[sidx::VX] = prior.v_body_mps[0];
        x[sidx::VY] = prior.v_body_mps[1];
        x[sidx::VZ] = prior.v_body_mps[2];
        x[sidx::PHI] = prior.roll_rad;
        x[sidx::THETA] = prior.pitch_rad;
        let stds = [
            s.init_std_z_m,
            s.init_std_velocity_mps,
            s.init_std_velocity_mps,
            s.init_std_velocity_mps,
            s.init_std_tilt_rad,
            s.init_std_tilt_rad,
            s.init_std_gyro_bias_rps,
            s.init_std_gyro_bias_rps,
            s.init_std_accel_bias_mps2,
        ];
        self.p = [[0.0; N_STATES]; N_STATES];
        for (i, sd) in stds.iter().enumerate() {
            self.p[i][i] = sd * sd;
        }
        self.x = x;
        self.range_gated_run = 0;
        self.flow_gated_run = 0;
    }

    /// Euler step of the state, `P <- F P F^T + Q` with `F = I + A dt` and
    /// `Q = G Q_c G^T dt` (accel noise on the velocities, gyro noise through the Euler-rate
    /// map on roll and pitch, bias random walks).
    fn propagate_state(&mut self, gyro: &[f64; 3], accel: &[f64; 3], dt: f64) {
        let s = &self.settings;
        let a = jacobian(&self.x, gyro, accel);
        let d = derivative(&self.x, gyro, accel, s.gravity_mps2);
        for (xi, di) in self.x.iter_mut().zip(d.iter()) {
            *xi += di * dt;
        }
        let mut f = identity::<N_STATES>();
        for i in 0..N_STATES {
            for j in 0..N_STATES {
                f[i][j] += a[i][j] * dt;
            }
        }
        let fp = mul(&f, &self.p);
        let mut p = mul_bt(&fp, &f);

        let acc_var = s.accel_noise_mps2_per_sqrt_hz.powi(2) * dt;
        for i in [sidx::VX, sidx::VY, sidx::VZ] {
            p[i][i] += acc_var;
        }
        let g = euler_rate_map(self.x[sidx::PHI], self.x[sidx::THETA]);
        let gyro_var = s.gyro_noise_rps_per_sqrt_hz.powi(2) * dt;
        let att = [sidx::PHI, sidx::THETA];
        for (ri, &i) in att.iter().enumerate() {
            for (rj, &j) in att.iter().enumerate() {
                let gg: f64 = (0..3).map(|k| g[ri][k] * g[rj][k]).sum();
                p[i][j] += gyro_var * gg;
            }
        }
        let bg_var = s.gyro_bias_walk_rps_per_sqrt_s.powi(2) * dt;
        p[sidx::BP][sidx::BP] += bg_var;
        p[sidx::BQ][sidx::BQ] += bg_var;
        p[sidx::BAZ][sidx::BAZ] += s.accel_bias_walk_mps2_per_sqrt_s.powi(2) * dt;
        self.p = p;
        self.condition_covariance();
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

    /// Symmetrizes `P` and floors its diagonal.
    fn condition_covariance(&mut self) {
        symmetrize(&mut self.p);
        for i in 0..N_STATES {
            if self.p[i][i] < MIN_VARIANCE {
                self.p[i][i] = MIN_VARIANCE;
            }
        }
    }

    /// `outcome`, unless the filter diverged, in which case it resets and says why.
    fn checked(&mut self, outcome: UpdateOutcome) -> UpdateOutcome {
        match self.check_health() {
            Some(reason) => UpdateOutcome::Reset(reason),
            None => outcome,
        }
    }

    /// Detects divergence; on divergence resets to the safe prior (level, at rest, at the
    /// last range altitude) and returns the reason.
    fn check_health(&mut self) -> Option<ResetReason> {
        let reason = self.divergence();
        if let Some(reason) = reason {
            let z_m = self
                .last_range_altitude_m
                .filter(|z| z.is_finite())
                .unwrap_or(0.0);
            self.set_prior(&Prior {
                z_m,
                ..Prior::default()
            });
            self.resets = self.resets.saturating_add(1);
            Some(reason)
        } else {
            None
        }
    }

    fn divergence(&self) -> Option<ResetReason> {
        let s = &self.settings;
        if !(self.x.iter().all(|v| v.is_finite()) && all_finite(&self.p)) {
            return Some(ResetReason::NonFinite);
        }
        if (0..N_STATES).any(|i| !(self.p[i][i] > 0.0 && self.p[i][i] < MAX_VARIANCE))
            || cholesky(&self.p).is_none()
        {
            return Some(ResetReason::Covariance);
        }
        if self.x[sidx::PHI].abs() > s.diverged_tilt_rad || self.x[sidx::THETA].abs() > s.diverged_tilt_rad {
            return Some(ResetReason::TiltLimit);
        }
        if [sidx::VX, sidx::VY, sidx::VZ]
            .iter()
            .any(|&i| self.x[i].abs() > s.diverged_speed_mps)
        {
            return Some(ResetReason::SpeedLimit);
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ekf() -> Ekf {
        Ekf::new(&EstimatorSettings::default()).unwrap()
    }

    const HOVER_F: [f64; 3] = [0.0, 0.0, 9.8];

    #[test]
    fn zero_in_gives_hover_out() {
        let mut e = ekf();
        e.reset(&Prior {
            z_m: 1.0,
            ..Default::default()
        })
        .unwrap();
        for _ in 0..1000 {
            assert_eq!(e.predict([0.0; 3], HOVER_F, 0.005), PredictOutcome::Propagated);
        }
        let est = e.estimate();
        assert!((est.z_m - 1.0).abs() < 1e-12 && est.v_body_mps.iter().all(|v| v.abs() < 1e-12));
        assert!(est.roll_rad.abs() < 1e-12 && est.pitch_rad.abs() < 1e-12);
    }

    #[test]
    fn bad_dt_and_imu_are_refused_without_change() {
        let mut e = ekf();
        let before = (e.state(), e.covariance());
        for dt in [0.0, -0.01, f64::NAN, f64::INFINITY, 0.5] {
            assert_eq!(
                e.predict([0.0; 3], HOVER_F, dt),
                PredictOutcome::Rejected(Rejection::BadDt)
            );
        }
        assert_eq!(
            e.predict([f64::NAN, 0.0, 0.0], HOVER_F, 0.005),
            PredictOutcome::Rejected(Rejection::NonFinite)
        );
        assert_eq!(
            e.predict([0.0; 3], [0.0, f64::NEG_INFINITY, 9.8], 0.005),
            PredictOutcome::Rejected(Rejection::NonFinite)
        );
        assert_eq!(
            e.predict([0.0; 3], [0.0, 0.0, 1e6], 0.005),
            PredictOutcome::Rejected(Rejection::ImplausibleImu)
        );
        assert_eq!(
            e.update_flow([f64::NAN, 0.0], 0.1),
            UpdateOutcome::Rejected(Rejection::NonFinite)
        );
        assert_eq!(
            e.update_flow([0.0, 0.0], f64::NAN),
            UpdateOutcome::Rejected(Rejection::NonFinite)
        );
        assert_eq!(
            e.update_flow([0.0, 0.0], 0.0),
            UpdateOutcome::Rejected(Rejection::BadStd)
        );
        assert_eq!(
            e.update_range_down(f64::NAN),
            UpdateOutcome::Rejected(Rejection::NonFinite)
        );
        assert_eq!(
            e.update_range_down(f64::INFINITY),
            UpdateOutcome::Rejected(Rejection::RangeOutOfLimits)
        );
        assert_eq!(
            e.update_range_down(-1.0),
            UpdateOutcome::Rejected(Rejection::RangeOutOfLimits)
        );
        assert_eq!(
            e.update_range_down(1e3),
            UpdateOutcome::Rejected(Rejection::RangeOutOfLimits)
        );
        assert_eq!(
            e.reset(&Prior {
                z_m: f64::NAN,
                ..Default::default()
            }),
            Err(Rejection::NonFinite)
        );
        assert_eq!((e.state(), e.covariance()), before);
    }

    #[test]
    fn corrupted_state_resets_to_a_safe_prior() {
        let mut e = ekf();
        assert!(e.update_range_down(1.2).is_used());
        e.x[sidx::VX] = f64::NAN;
        assert_eq!(
            e.predict([0.0; 3], HOVER_F, 0.005),
            PredictOutcome::Reset(ResetReason::NonFinite)
        );
        let est = e.estimate();
        assert_eq!(est.resets, 1);
        assert!(e.state().iter().all(|v| v.is_finite()));
        assert!((est.z_m - e.last_range_altitude_m.unwrap()).abs() < 1e-12);
        e.x[sidx::THETA] = 1.5;
        assert_eq!(
            e.update_flow([0.0, 0.0], 0.1),
            UpdateOutcome::Reset(ResetReason::TiltLimit)
        );
        e.p[3][3] = -1.0;
        assert_eq!(
            e.predict([0.0; 3], HOVER_F, 0.005),
            PredictOutcome::Reset(ResetReason::Covariance)
        );
        assert_eq!(e.estimate().resets, 3);
    }

    #[test]
    fn too_tilted_range_is_refused() {
        let mut e = ekf();
        e.reset(&Prior {
            z_m: 1.0,
            roll_rad: 0.8,
            ..Default::default()
        })
        .unwrap();
        assert_eq!(
            e.update_range_down(1.0),
            UpdateOutcome::Rejected(Rejection::TooTilted)
        );
    }

    #[test]
    fn spike_is_gated_and_fusion_keeps_p_symmetric_positive() {
        let mut e = ekf();
        e.reset(&Prior {
            z_m: 1.0,
            ..Default::default()
        })
        .unwrap();
        for _ in 0..200 {
            let _ = e.predict([0.0; 3], HOVER_F, 0.005);
            assert!(e.update_range_down(1.0).is_used());
            assert!(e.update_flow([0.0, 0.0], 0.05).is_used());
        }
        assert!(matches!(e.update_range_down(3.0), UpdateOutcome::Gated { test_ratio } if test_ratio > 1.0));
        assert!((e.estimate().z_m - 1.0).abs() < 1e-6);
        let p = e.covariance();
        for (i, row) in p.iter().enumerate() {
            for (j, pij) in row.iter().enumerate() {
                assert_eq!(*pij, p[j][i]);
            }
        }
        assert!(cholesky(&p).is_some());
    }
}
