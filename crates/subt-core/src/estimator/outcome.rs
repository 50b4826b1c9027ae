//! What each call of the [`Ekf`](super::Ekf) reports: why an input was refused, why the
//! filter reset itself, and the outcomes of a prediction and of a measurement update.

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

/// What [`Ekf::predict`](super::Ekf::predict) did.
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
