//! [`Onboard`]: one real-flight control step around `Navigator::step`
//! (`crates/subt-core/src/navigator.rs`), with no I/O and no clock (every time stamp is an
//! input). It keeps the latest sample of each sensor, brakes to a hover when one goes stale,
//! runs the mission, integrates the heading correction's yaw rate into a yaw setpoint and
//! normalizes the thrust; the adapters (MAVLink, ROS 2) only convert frames and move bytes.
//!
//! A host that runs its own mission (the simulator's in-process navigator,
//! `crates/subt-sim/src/runner/controller.rs`) calls [`Onboard::guarded_step`] instead of
//! [`Onboard::step`]: the same freshness checks, stale brake and navigator call, with the
//! mission's references, the yaw rate and the period handed in.

use std::f64::consts::PI;

use subt_core::navigator::{Command, InputAges, Navigator, References, StepInput, StepOutput};
use subt_core::perception::{wrap_angle_rad, PointCloud, RangeReading};
use subt_core::{ConfigError, Settings};

use crate::log::LogRow;
use crate::mission::{Mission, MissionEvent, MissionPhase};
use crate::sensors::{Attitude, Flow, Imu, Rejection, ScanHeader, Sensor, SensorSet, Velocity};
use crate::settings::{OnboardSettings, VelocitySource};

mod guarded;
pub use guarded::GuardedStep;

/// The attitude target of one step, FLU, relative to the z-up world frame of [`Attitude`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeTarget {
    /// Roll setpoint `phi_d` [rad].
    pub roll_rad: f64,
    /// Pitch setpoint `theta_d` [rad] (positive: nose down, the model's sign).
    pub pitch_rad: f64,
    /// Yaw setpoint [rad], CCW: the integral of the yaw-rate command since engagement.
    pub yaw_rad: f64,
    /// Yaw-rate command [rad/s], CCW (a feed-forward for the autopilot).
    pub yaw_rate_rps: f64,
    /// Normalized thrust `T / g * hover_throttle`, clamped to 0..1.
    pub thrust: f64,
}

/// Event counters of a flight.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counters {
    /// Control steps that started later than one period after the previous one.
    pub overruns: u64,
    /// Times a brake started because a sensor went stale.
    pub stale_events: u64,
    /// Incoming messages dropped for a missing or wrong signature.
    pub signing_drops: u64,
    /// Steps flown with the navigator's fallback command.
    pub fallbacks: u64,
}

/// Something the pilot must know (the adapter turns it into a status text and a log line).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Notice {
    /// Braking to a hover: this sensor went stale.
    Brake(Sensor),
    /// Fresh data again: the mission resumes.
    Resume,
    /// The mission entered this phase.
    Phase(MissionPhase),
}

/// What one step produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OnboardStep {
    /// The setpoint to send.
    pub target: AttitudeTarget,
    /// The sensor whose staleness holds the vehicle in a brake, if any.
    pub brake: Option<Sensor>,
    /// What the pilot must know from this step: a phase change, a brake or a resume.
    pub notices: [Option<Notice>; 2],
    /// The step's log row (the adapter fills `solve_us`).
    pub row: LogRow,
}

/// The onboard adapter core.
pub struct Onboard {
    settings: OnboardSettings,
    gravity_mps2: f64,
    navigator: Navigator,
    sensors: SensorSet,
    mission: Mission,
    counters: Counters,
    yaw_sp_rad: f64,
    last_step_s: Option<f64>,
    last_imu_s: Option<f64>,
    brake: Option<Sensor>,
    last_phase: MissionPhase,
    attitude_required: bool,
    /// Input ages a host knows better than `now - stamp` ([`Onboard::set_input_ages`]).
    host_ages: Option<InputAges>,
}

impl Onboard {
    /// Validates both settings and builds the navigator.
    pub fn new(settings: &Settings, onboard: &OnboardSettings) -> Result<Self, ConfigError> {
        onboard.validate()?;
        let navigator = Navigator::new(settings)?;
        Ok(Onboard {
            settings: onboard.clone(),
            gravity_mps2: settings.model.gravity_mps2,
            navigator,
            sensors: SensorSet::default(),
            mission: Mission::new(onboard),
            counters: Counters::default(),
            yaw_sp_rad: 0.0,
            last_step_s: None,
            last_imu_s: None,
            brake: None,
            last_phase: MissionPhase::Idle,
            attitude_required: true,
            host_ages: None,
        })
    }

    /// Whether a fresh attitude is part of a trustworthy state (default: yes; the yaw
    /// setpoint and the tilt correction need it). A host without an attitude source (the
    /// simulator's in-process navigator: its EKF estimates roll and pitch, the plant flies
    /// the yaw rate) turns it off; a stale IMU, flow or downward range still brakes.
    pub fn set_attitude_required(&mut self, required: bool) {
        self.attitude_required = required;
    }

    /// The input ages handed to the navigator's latency compensation: `None` (default) =
    /// `now - stamp` of each sample ([`SensorSet::age_s`]; the estimate's is the IMU's with
    /// the `ekf` velocity source, the velocity's with `autopilot`); `Some` = these, for a
    /// host whose stamps are not the measurement times but that knows its sensors'
    /// latencies (the simulator: `crates/subt-sim/src/runner/closed_loop.rs`).
    pub fn set_input_ages(&mut self, ages: Option<InputAges>) {
        self.host_ages = ages;
    }

    /// The input ages of a step at `now_s` (see [`Onboard::set_input_ages`]).
    fn input_ages(&self, now_s: f64) -> InputAges {
        if let Some(ages) = self.host_ages {
            return ages;
        }
        let estimate = match self.settings.velocity_source {
            VelocitySource::Ekf => Sensor::Imu,
            VelocitySource::Autopilot => Sensor::Velocity,
        };
        InputAges {
            scan_s: self.sensors.age_s(Sensor::Scan, now_s),
            cloud_s: self.sensors.age_s(Sensor::Cloud, now_s),
            range_up_s: self.sensors.age_s(Sensor::RangeUp, now_s),
            estimate_s: self.sensors.age_s(estimate, now_s),
        }
    }

    /// The navigator (read-only).
    pub fn navigator(&self) -> &Navigator {
        &self.navigator
    }

    /// The onboard settings.
    pub fn settings(&self) -> &OnboardSettings {
        &self.settings
    }

    /// The sensor store (read-only).
    pub fn sensors(&self) -> &SensorSet {
        &self.sensors
    }

    /// The counters.
    pub fn counters(&self) -> Counters {
        self.counters
    }

    /// The mission's phase.
    pub fn phase(&self) -> MissionPhase {
        self.mission.phase()
    }

    /// Counts a message dropped for its signature.
    pub fn count_signing_drop(&mut self) {
        self.counters.signing_drops += 1;
    }

    /// Attitude sample at `t_s`.
    pub fn on_attitude(&mut self, a: Attitude, t_s: f64) -> Result<(), Rejection> {
        self.sensors.set_attitude(a, t_s, &self.settings)
    }

    /// Velocity estimate (heading frame) at `t_s`.
    pub fn on_velocity(&mut self, v: Velocity, t_s: f64) -> Result<(), Rejection> {
        self.sensors.set_velocity(v, t_s, &self.settings)
    }

    /// Downward range at `t_s` (also an EKF update with the `ekf` velocity source).
    pub fn on_range_down(&mut self, r: RangeReading, t_s: f64) -> Result<(), Rejection> {
        self.sensors.set_range_down(r, t_s)?;
        if self.settings.velocity_source == VelocitySource::Ekf {
            let _ = self.navigator.on_range_down(r.range_m);
        }
        Ok(())
    }

    /// Upward range at `t_s`.
    pub fn on_range_up(&mut self, r: RangeReading, t_s: f64) -> Result<(), Rejection> {
        self.sensors.set_range_up(r, t_s)
    }

    /// IMU sample at `t_s` (an EKF prediction with the `ekf` velocity source).
    pub fn on_imu(&mut self, imu: Imu, t_s: f64) -> Result<(), Rejection> {
        self.sensors.set_imu(imu, t_s)?;
        let dt = self.last_imu_s.map(|t0| t_s - t0);
        self.last_imu_s = Some(t_s);
        if self.settings.velocity_source == VelocitySource::Ekf {
            if let Some(dt) = dt.filter(|dt| *dt > 0.0 && *dt <= self.settings.imu_timeout_s) {
                let _ = self.navigator.on_imu(imu.gyro_rps, imu.accel_mps2, dt);
            }
        }
        Ok(())
    }

    /// Optical-flow velocity at `t_s` (an EKF update with the `ekf` velocity source).
    pub fn on_flow(&mut self, f: Flow, t_s: f64) -> Result<(), Rejection> {
        self.on_flow_with_std(f, self.settings.flow_std_mps, t_s)
    }

    /// [`Self::on_flow`] with the sample's own standard deviation [m/s] for the EKF.
    pub fn on_flow_with_std(&mut self, f: Flow, std_mps: f64, t_s: f64) -> Result<(), Rejection> {
        self.sensors.set_flow(f, t_s, &self.settings)?;
        if self.settings.velocity_source == VelocitySource::Ekf {
            let _ = self.navigator.on_flow(f.v_body_mps, std_mps);
        }
        Ok(())
    }

    /// A scan at `t_s` (CCW, radians, metres).
    pub fn on_scan(
        &mut self,
        header: ScanHeader,
        ranges_m: impl ExactSizeIterator<Item = f64>,
        t_s: f64,
    ) -> Result<(), Rejection> {
        self.sensors.set_scan(header, ranges_m, t_s, &self.settings)
    }

    /// A 3D lidar sweep at `t_s` (sensor frame, FLU axes; NaN points are no-returns); a valid
    /// one is reduced to planes now ([`Navigator::on_cloud`]), not in the next step.
    pub fn on_cloud(&mut self, cloud: &PointCloud<'_>, t_s: f64) -> Result<(), Rejection> {
        self.sensors.set_cloud(cloud, t_s, &self.settings)?;
        let estimate = self.external_estimate(self.altitude_m(t_s), self.fresh_attitude(t_s));
        self.navigator.on_cloud(cloud, estimate);
        Ok(())
    }

    /// A mission event; returns the new phase when it changed.
    pub fn event(&mut self, event: MissionEvent) -> Option<MissionPhase> {
        let z = self.altitude_m(f64::NAN);
        let was_idle = !self.mission.phase().is_flying();
        if self.mission.handle(event, z) {
            if was_idle && self.mission.phase().is_flying() {
                self.yaw_sp_rad = self.current_yaw();
            }
            Some(self.mission.phase())
        } else {
            None
        }
    }

    fn current_yaw(&self) -> f64 {
        self.sensors.attitude.as_ref().map_or(0.0, |a| a.value.yaw_rad)
    }

    /// Tilt-corrected downward range, when it is fresh at `now_s` (NaN: do not check).
    fn altitude_m(&self, now_s: f64) -> Option<f64> {
        if !now_s.is_nan() && !self.sensors.is_fresh(Sensor::RangeDown, now_s, &self.settings) {
            return None;
        }
        let r = self.sensors.range_down.as_ref()?.value.range_m;
        let (phi, theta) = self
            .sensors
            .attitude
            .as_ref()
            .map_or((0.0, 0.0), |a| (a.value.roll_rad, a.value.pitch_rad));
        Some(r * phi.cos() * theta.cos())
    }

    /// The sensors a flight needs, stale first-found at `now_s`.
    fn stale_state_sensor(&self, now_s: f64) -> Option<Sensor> {
        let s = &self.settings;
        let needed: &[Sensor] = match s.velocity_source {
            VelocitySource::Autopilot => &[Sensor::Attitude, Sensor::RangeDown, Sensor::Velocity],
            VelocitySource::Ekf => &[Sensor::Attitude, Sensor::RangeDown, Sensor::Imu, Sensor::Flow],
        };
        needed
            .iter()
            .copied()
            .filter(|x| self.attitude_required || *x != Sensor::Attitude)
            .find(|x| match x {
                // a stale flow within its dead reckoning is no state brake (see stale_sensor)
                Sensor::Flow => !self.sensors.flow_within_dead_reckoning(now_s, s),
                _ => !self.sensors.is_fresh(*x, now_s, s),
            })
    }

    /// The stale sensor a flight brakes for at `now_s`: a state sensor first, then the scan,
    /// then the cloud when `cloud_required`.
    fn stale_sensor(&self, now_s: f64) -> Option<Sensor> {
        let stale = |x: Sensor| !self.sensors.is_fresh(x, now_s, &self.settings);
        let ekf = self.settings.velocity_source == VelocitySource::Ekf;
        self.stale_state_sensor(now_s)
            .or_else(|| (ekf && stale(Sensor::Flow)).then_some(Sensor::Flow))
            .or_else(|| stale(Sensor::Scan).then_some(Sensor::Scan))
            .or_else(|| (self.settings.cloud_required && stale(Sensor::Cloud)).then_some(Sensor::Cloud))
    }

    /// Whether the brake lets the NMPC fly with zero velocity references: a stale scan or
    /// cloud (the state is trustworthy), or a flow within its dead reckoning (checked by
    /// `stale_state_sensor` first: past it, the flow is a state brake, the level hover).
    fn perception_brake(&self, now_s: f64) -> bool {
        match self.brake {
            Some(Sensor::Scan | Sensor::Cloud) => true,
            Some(Sensor::Flow) => {
                self.settings.velocity_source == VelocitySource::Ekf
                    && self.sensors.flow_within_dead_reckoning(now_s, &self.settings)
            }
            _ => false,
        }
    }

    /// Updates the brake (only while `flying`) and counts a new one; the notice of a change.
    fn update_brake(&mut self, stale: Option<Sensor>, flying: bool) -> Option<Notice> {
        let notice = if flying && stale != self.brake {
            match stale {
                Some(sensor) => {
                    if self.brake.is_none() {
                        self.counters.stale_events += 1;
                    }
                    Some(Notice::Brake(sensor))
                }
                None => Some(Notice::Resume),
            }
        } else {
            None
        };
        self.brake = if flying { stale } else { None };
        notice
    }

    /// The external estimate `[z, vx, vy, vz, phi, theta]` (autopilot velocity source), from
    /// the fresh altitude `z` and attitude `att`.
    fn external_estimate(&self, z: Option<f64>, att: Option<Attitude>) -> Option<[f64; 6]> {
        match (
            self.settings.velocity_source,
            z,
            att,
            self.sensors.velocity.as_ref(),
        ) {
            (VelocitySource::Autopilot, Some(z), Some(a), Some(v)) => {
                let v = v.value.v_mps;
                Some([z, v[0], v[1], v[2], a.roll_rad, a.pitch_rad])
            }
            _ => None,
        }
    }

    fn fresh_attitude(&self, now_s: f64) -> Option<Attitude> {
        self.sensors
            .attitude
            .as_ref()
            .filter(|_| self.sensors.is_fresh(Sensor::Attitude, now_s, &self.settings))
            .map(|a| a.value)
    }

    /// The level hover of a stale-state brake: `Navigator::hover_command` with the fresh
    /// altitude (downward range) and the vertical velocity that is still known (the EKF's,
    /// from the IMU and the range, or a fresh autopilot velocity), toward `z_ref_m`.
    fn stale_hover(&self, now_s: f64, z_ref_m: f64) -> Command {
        let z_m = self.altitude_m(now_s);
        let vz_mps = match self.settings.velocity_source {
            VelocitySource::Ekf => z_m.map(|_| self.navigator.estimator().estimate().model_state()[3]),
            VelocitySource::Autopilot => self
                .sensors
                .velocity
                .as_ref()
                .filter(|_| self.sensors.is_fresh(Sensor::Velocity, now_s, &self.settings))
                .map(|v| v.value.v_mps[2]),
        };
        self.navigator.hover_command(z_m, vz_mps, z_ref_m)
    }

    /// One control step at `now_s`.
    pub fn step(&mut self, now_s: f64) -> OnboardStep {
        let period = self.settings.control_period_s();
        let dt_s = match self.last_step_s {
            Some(t0) if now_s > t0 => now_s - t0,
            _ => period,
        };
        if self.last_step_s.is_some() && dt_s > 1.5 * period {
            self.counters.overruns += 1;
        }
        self.last_step_s = Some(now_s);

        let z = self.altitude_m(now_s);
        let att = self.fresh_attitude(now_s);
        let gyro_z = att.map_or(0.0, |a| a.rates_rps[2]);
        let mission = self.mission.update(z, gyro_z, dt_s);
        let phase = self.mission.phase();
        let mut notices = [(phase != self.last_phase).then_some(Notice::Phase(phase)), None];
        self.last_phase = phase;

        notices[1] = self.update_brake(self.stale_sensor(now_s), phase.is_flying());
        let estimate = self.external_estimate(z, att);
        let mut row = LogRow::empty(now_s);
        if let Some(a) = att {
            row.attitude_rad = [a.roll_rad, a.pitch_rad, a.yaw_rad];
        }
        if let Some(v) = self.sensors.velocity.as_ref() {
            row.velocity_mps = v.value.v_mps;
        }
        row.mission_phase = phase.as_str();

        let hover = Command {
            roll_rad: 0.0,
            pitch_rad: 0.0,
            thrust_mps2: self.gravity_mps2,
            yaw_rate_rps: 0.0,
        };
        let command = if !phase.is_flying() {
            self.yaw_sp_rad = self.current_yaw();
            if phase == MissionPhase::Landed {
                Command {
                    thrust_mps2: 0.0,
                    ..hover
                }
            } else {
                hover
            }
        } else if let Some(sensor) = self.stale_state_sensor(now_s) {
            // no trustworthy state: nothing goes into the NMPC; level hover (holding the
            // altitude when the downward range is fresh), yaw held
            row.fallback = stale_name(sensor);
            self.stale_hover(now_s, mission.references.altitude_m)
        } else {
            let references = if self.perception_brake(now_s) {
                References {
                    vx_mps: 0.0,
                    vy_mps: 0.0,
                    ..mission.references
                }
            } else {
                mission.references
            };
            let out = self.navigator_step(estimate, gyro_z, references, dt_s);
            let mut c = out.command;
            if let Some(r) = mission.yaw_rate_override_rps {
                c.yaw_rate_rps = r;
            }
            row.fill_from_step(
                &out,
                estimate.unwrap_or_else(|| self.navigator.estimator().estimate().model_state()),
            );
            row.fallback = match (self.brake, out.fallback) {
                (Some(s), _) => stale_name(s),
                (None, Some(_)) => {
                    self.counters.fallbacks += 1;
                    out.fallback_name()
                }
                (None, None) => "",
            };
            c
        };
        let yaw_rate = if command.yaw_rate_rps.is_finite() {
            command.yaw_rate_rps
        } else {
            0.0
        };
        // an infinite gap since the last step (a bad stamp) turns nothing: 0 * inf is NaN
        let turn_rad = yaw_rate * dt_s;
        if phase.is_flying() && turn_rad.is_finite() {
            self.yaw_sp_rad = wrap_angle_rad(self.yaw_sp_rad + turn_rad);
        }
        let thrust = (command.thrust_mps2 / self.gravity_mps2 * self.settings.hover_throttle).clamp(0.0, 1.0);
        let target = AttitudeTarget {
            roll_rad: finite_or_zero(command.roll_rad).clamp(-PI / 2.0, PI / 2.0),
            pitch_rad: finite_or_zero(command.pitch_rad).clamp(-PI / 2.0, PI / 2.0),
            yaw_rad: self.yaw_sp_rad,
            yaw_rate_rps: yaw_rate,
            thrust: if thrust.is_finite() {
                thrust
            } else {
                self.settings.hover_throttle
            },
        };
        row.command = Command {
            yaw_rate_rps: yaw_rate,
            ..command
        };
        OnboardStep {
            target,
            brake: self.brake,
            notices,
            row,
        }
    }

    fn navigator_step(
        &mut self,
        estimate: Option<[f64; 6]>,
        gyro_z: f64,
        references: References,
        dt_s: f64,
    ) -> StepOutput {
        let fresh_scan = self.sensors.scan_is_new && self.brake != Some(Sensor::Scan);
        self.sensors.scan_is_new = false;
        let range_up = self
            .sensors
            .range_up
            .as_ref()
            .filter(|_| {
                self.sensors
                    .is_fresh(Sensor::RangeUp, self.last_step_s.unwrap_or(0.0), &self.settings)
            })
            .map(|r| r.value);
        let scan = self
            .sensors
            .scan
            .as_ref()
            .filter(|_| fresh_scan)
            .map(|s| &s.value);
        let now_s = self.last_step_s.unwrap_or(0.0);
        let fresh_cloud = self.sensors.cloud_is_new
            && self.brake != Some(Sensor::Cloud)
            && self.sensors.is_fresh(Sensor::Cloud, now_s, &self.settings);
        self.sensors.cloud_is_new = false;
        let cloud = self
            .sensors
            .cloud
            .as_ref()
            .filter(|_| fresh_cloud)
            .map(|c| c.value.cloud());
        let input = StepInput {
            scan,
            cloud,
            range_up,
            yaw_rate_rps: gyro_z,
            estimate,
            references,
            ages: self.input_ages(now_s),
        };
        self.navigator.step(&input, dt_s)
    }
}

fn finite_or_zero(v: f64) -> f64 {
    if v.is_finite() {
        v
    } else {
        0.0
    }
}

/// The `fallback` column of a stale-sensor brake.
pub fn stale_name(s: Sensor) -> &'static str {
    match s {
        Sensor::Scan => "stale_scan",
        Sensor::Attitude => "stale_attitude",
        Sensor::Velocity => "stale_velocity",
        Sensor::RangeDown => "stale_range_down",
        Sensor::RangeUp => "stale_range_up",
        Sensor::Imu => "stale_imu",
        Sensor::Flow => "stale_flow",
        Sensor::Cloud => "stale_cloud",
    }
}
