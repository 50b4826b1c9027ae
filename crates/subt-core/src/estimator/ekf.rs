//! The EKF itself: state, covariance, predict from the IMU, fuse flow and range (the
//! measurement updates are in `ekf/update.rs`).
//!
//! PX4 style: no clock, no topics. The caller feeds the IMU at its rate with the measured
//! `dt_s` ([`Ekf::predict`]) and each measurement when it arrives ([`Ekf::update_flow`],
//! [`Ekf::update_range_down`]); every call returns an outcome saying what happened. Bad input
//! (NaN, inf, `dt <= 0`, implausible values) is refused and leaves the filter untouched; a
//! filter whose state or covariance left its sane envelope resets itself to a safe prior and
//! says so. The covariance update is the Joseph form, symmetrized, so it stays symmetric
//! positive definite. Nothing allocates.

mod update;

use super::estimate::{Estimate, Prior};
use super::kinematics::{derivative, euler_rate_map, jacobian, sidx, N_STATES};
use super::linalg::{all_finite, cholesky, identity, mul, mul_bt, symmetrize, Mat};
use super::outcome::{PredictOutcome, Rejection, ResetReason, UpdateOutcome};
use super::settings::EstimatorSettings;
use crate::validate::{check_positive, ConfigError};

/// Smallest variance kept on the diagonal of `P` (keeps it positive definite).
const MIN_VARIANCE: f64 = 1e-12;
/// A variance above this counts as divergence.
const MAX_VARIANCE: f64 = 1e8;

/// Extended Kalman filter for `[z, vx, vy, vz, phi, theta]` plus the biases `b_p, b_q, b_az`
/// (module [`crate::estimator`] documents the model).
#[derive(Debug, Clone)]
pub struct Ekf {
    settings: EstimatorSettings,
    /// Gravity `g` [m/s^2] subtracted from the vertical specific force (`model.gravity_mps2`;
    /// a mismatch with the world's gravity is absorbed by the accel-z bias).
    gravity_mps2: f64,
    x: [f64; N_STATES],
    p: Mat<N_STATES, N_STATES>,
    range_gated_run: u32,
    flow_gated_run: u32,
    last_range_altitude_m: Option<f64>,
    resets: u32,
}

impl Ekf {
    /// Validates the settings and gravity `g` [m/s^2] (the model's, `model.gravity_mps2`), then builds a filter at the default [`Prior`] (level, at rest,
    /// `z = 0`).
    pub fn new(settings: &EstimatorSettings, gravity_mps2: f64) -> Result<Self, ConfigError> {
        settings.validate()?;
        check_positive("model.gravity_mps2", gravity_mps2)?;
        let mut ekf = Ekf {
            settings: settings.clone(),
            gravity_mps2,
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
        let d = derivative(&self.x, gyro, accel, self.gravity_mps2);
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
        Ekf::new(&EstimatorSettings::default(), 9.8).unwrap()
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
