//! [`BaselineNavigator`]: a baseline behind `Navigator`'s interface. The same inputs
//! (`on_imu`, `on_flow`, `on_range_down` into subt-core's EKF; `step` with the scan, the
//! upward range, the gyro z and the references), the same heading correction
//! (`free_direction` + `HeadingFilter`, the yaw rate of the command) and the same
//! `StepOutput`; between them a reactive law instead of the OCP:
//!
//! 1. estimate `[z, vx, vy, vz, phi, theta]` from the EKF (a non-finite one: level hover,
//!    reported as the fallback `NonFiniteEstimate`, as the navigator does);
//! 2. the newest scan is kept; older than [`STALE_SCAN_S`] (PX4's `RANGE_STREAM_TIMEOUT_US`,
//!    0.5 s) it no longer counts: the clamp then has no data and stops, the field gets the
//!    same treatment (zero references) so neither flies blind;
//! 3. desired velocity: [`VelocityClamp::constrain`] of the reference velocity on the 72 bins,
//!    or [`PotentialField::desired`] on the returns;
//! 4. altitude reference, capped `d_s` below the ceiling the upward range finder sees (the
//!    NMPC's z+ constraint, as a reactive limit);
//! 5. [`InnerLoop::command`].
//!
//! No allocation per step once the first scan has been copied (`Vec::clone_from` keeps the
//! capacity).

use subt_core::estimator::{Ekf, PredictOutcome, UpdateOutcome};
use subt_core::heading::{free_direction, HeadingFilter};
use subt_core::model::{idx, N_OBSTACLES};
use subt_core::navigator::{Fallback, StepInput, StepOutput};
use subt_core::ocp::planes::PlaneRows;
use subt_core::perception::{obstacle_distances, upward_distance, LaserScan};
use subt_core::{ConfigError, Settings};

use crate::bins::ObstacleBins;
use crate::clamp::VelocityClamp;
use crate::field::PotentialField;
use crate::inner::InnerLoop;
use crate::settings::{BaselineSettings, ControllerKind};

/// Age after which a scan (or an upward range) no longer counts [s] (PX4
/// `RANGE_STREAM_TIMEOUT_US` = 500 ms).
pub const STALE_SCAN_S: f64 = 0.5;

/// Which law, built.
#[derive(Debug, Clone)]
enum Law {
    Clamp(VelocityClamp),
    Field(PotentialField),
}

/// A reactive baseline with the navigator's inputs and outputs.
#[derive(Debug, Clone)]
pub struct BaselineNavigator {
    settings: Settings,
    law: Law,
    inner: InnerLoop,
    ekf: Ekf,
    heading: HeadingFilter,
    scan: LaserScan,
    scan_age_s: f64,
    bins: ObstacleBins,
    up_m: f64,
    up_age_s: f64,
    held_m: [f64; N_OBSTACLES],
}

impl BaselineNavigator {
    /// Validates both settings and builds the baseline `kind` (an error for `nmpc`, which is
    /// `subt_core::navigator::Navigator`).
    pub fn new(
        kind: ControllerKind,
        settings: &Settings,
        baseline: &BaselineSettings,
    ) -> Result<Self, ConfigError> {
        settings.validate()?;
        baseline.validate()?;
        let law = match kind {
            ControllerKind::VelocityClamp => Law::Clamp(VelocityClamp::new(&baseline.velocity_clamp)),
            ControllerKind::PotentialField => Law::Field(PotentialField::new(&baseline.potential_field)),
            ControllerKind::Nmpc => {
                return Err(ConfigError::bad(
                    "controller",
                    "`nmpc` is the navigator itself, not a baseline",
                ))
            }
        };
        Ok(BaselineNavigator {
            inner: InnerLoop::new(&baseline.inner_loop, &settings.ocp, settings.model.gravity_mps2),
            ekf: Ekf::new(&settings.estimator, settings.model.gravity_mps2)?,
            heading: HeadingFilter::new(&settings.heading)?,
            law,
            scan: LaserScan::default(),
            scan_age_s: f64::INFINITY,
            bins: ObstacleBins::empty(),
            up_m: f64::INFINITY,
            up_age_s: f64::INFINITY,
            held_m: [settings.navigator.unknown_distance_m; N_OBSTACLES],
            settings: settings.clone(),
        })
    }

    /// Which baseline this is.
    pub fn kind(&self) -> ControllerKind {
        match self.law {
            Law::Clamp(_) => ControllerKind::VelocityClamp,
            Law::Field(_) => ControllerKind::PotentialField,
        }
    }

    /// The estimator (read-only).
    pub fn estimator(&self) -> &Ekf {
        &self.ekf
    }

    /// Whether the newest scan is at most [`STALE_SCAN_S`] old; if not, the step stops (the
    /// reference velocity zero, no obstacle constraining it).
    pub fn scan_is_fresh(&self) -> bool {
        self.scan_age_s <= STALE_SCAN_S
    }

    /// The bins of the newest scan.
    pub fn bins(&self) -> &ObstacleBins {
        &self.bins
    }

    /// IMU sample (EKF prediction).
    pub fn on_imu(&mut self, gyro_rps: [f64; 3], accel_mps2: [f64; 3], dt_s: f64) -> PredictOutcome {
        self.ekf.predict(gyro_rps, accel_mps2, dt_s)
    }

    /// Optical-flow velocity with its standard deviation (EKF update).
    pub fn on_flow(&mut self, v_body_mps: [f64; 2], std_mps: f64) -> UpdateOutcome {
        self.ekf.update_flow(v_body_mps, std_mps)
    }

    /// Downward range (EKF update).
    pub fn on_range_down(&mut self, range_m: f64) -> UpdateOutcome {
        self.ekf.update_range_down(range_m)
    }

    /// One control step (`dt_s` since the previous one); the command is always finite.
    pub fn step(&mut self, input: &StepInput<'_>, dt_s: f64) -> StepOutput {
        let dt_s = if dt_s.is_finite() && dt_s > 0.0 {
            dt_s
        } else {
            self.settings.ocp.sample_time_s
        };
        let perception = &self.settings.perception;
        let state = input
            .estimate
            .unwrap_or_else(|| self.ekf.estimate().model_state());
        // Perception: keep the newest scan and its bins; the five distances for the log.
        let mut measured_m = [None; N_OBSTACLES];
        let mut scan_rejected = false;
        self.scan_age_s += dt_s;
        self.up_age_s += dt_s;
        if let Some(scan) = input.scan {
            self.scan.clone_from(scan);
            self.scan_age_s = 0.0;
            self.bins = ObstacleBins::from_scan(scan, perception);
            match obstacle_distances(scan, input.range_up.as_ref(), perception) {
                Ok(d) => measured_m = d.distances_m,
                Err(_) => scan_rejected = true,
            }
        }
        if let Some(up) = &input.range_up {
            if let Some(d) = upward_distance(up, perception).distance_m {
                self.up_m = d;
                self.up_age_s = 0.0;
                measured_m[N_OBSTACLES - 1] = Some(d);
            }
        }
        for (held, m) in self.held_m.iter_mut().zip(&measured_m) {
            if let Some(d) = m.filter(|d| d.is_finite()) {
                *held = d;
            }
        }
        // Heading correction, exactly the navigator's.
        let psi = input
            .scan
            .and_then(|scan| free_direction(scan, perception).ok())
            .and_then(|f| f.psi_rad);
        let heading = self.heading.update_with_rate(input.yaw_rate_rps, dt_s, psi);
        let yaw_rate = heading.yaw_rate_ref_rps;
        let fresh = self.scan_is_fresh();
        let r = &input.references;
        let reference = if fresh { [r.vx_mps, r.vy_mps] } else { [0.0, 0.0] };
        let finite_state = state.iter().all(|x| x.is_finite());
        let (command, fallback) = if finite_state {
            let velocity = [state[idx::VX], state[idx::VY]];
            let v_d = match &self.law {
                Law::Clamp(clamp) => {
                    let empty = ObstacleBins::empty();
                    let bins = if fresh { &self.bins } else { &empty };
                    clamp.constrain(reference, velocity, bins, self.scan_age_s)
                }
                Law::Field(field) => field.desired(reference, fresh.then_some(&self.scan), perception),
            };
            let mut z_r = r.altitude_m;
            if self.up_age_s <= STALE_SCAN_S && self.up_m.is_finite() {
                let ceiling_cap = state[idx::Z] + self.up_m - self.settings.navigator.safety_distance_m;
                z_r = z_r.min(ceiling_cap);
            }
            (self.inner.command(&state, v_d, z_r, yaw_rate), None)
        } else {
            (self.inner.hover(yaw_rate), Some(Fallback::NonFiniteEstimate))
        };
        StepOutput {
            command,
            distances_m: self.held_m,
            planes: PlaneRows::new(),
            measured_m,
            free_direction_rad: psi,
            heading_rad: heading.heading_rad,
            report: None,
            fallback,
            held_plan: false,
            scan_rejected,
        }
    }
}
