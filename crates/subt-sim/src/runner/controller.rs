//! The closed loop's one seam: what turns the sensor samples into the attitude command that
//! the plant flies (`crates/subt-sim/src/runner/closed_loop.rs`).
//!
//! [`InProcess`] (the default) is `Navigator::step` (`crates/subt-core/src/navigator.rs`)
//! in the simulator's own thread, behind the same `subt_onboard::Onboard` checks that
//! `subt fly` runs (`crates/subt-onboard/src/core.rs`): every sample is validated (a
//! malformed one never reaches the EKF or the NMPC), each sensor's freshness is checked every
//! step, and a stale one brakes (a stale scan: zero velocity references; a stale IMU, flow or
//! downward range: a level hover without the NMPC) until fresh data resumes the mission.
//! Another implementation can put anything between the samples and the command: `subt sim
//! --link mavlink:URL` (`crates/subt-cli/src/sim_link.rs`) plays a flight controller over
//! MAVLink and lets a separate `subt fly` process be the navigator.
//!
//! The loop calls, in this order: [`Controller::on_imu`], [`Controller::on_flow`],
//! [`Controller::on_range_down`], [`Controller::on_range_up`], [`Controller::on_scan`],
//! [`Controller::on_cloud`] (with `[sensors.lidar3d] enabled = true`) for every sample as it
//! is delivered (after each plant sub-step), then
//! [`Controller::on_substep`] once per sub-step, and [`Controller::step`] once per control
//! period `Ts`. The command `step` returns is held for `Ts`.

use subt_core::navigator::{Navigator, StepInput, StepOutput};
use subt_core::{ConfigError, Settings};
use subt_onboard::{Flow, Imu, MissionOutput, Onboard, OnboardSettings, ScanHeader, Sensor, VelocitySource};

use super::mission::MissionPhase;
use super::scenario::Scenario;
use crate::plant::Plant;
use crate::sensors::{
    FlowSample, ImuSample, Lidar3dSample, LidarScanSample, RangeSample, SensorSuiteSettings,
};

/// What one control step hands the controller besides the navigator's input.
#[derive(Debug, Clone, Copy)]
pub struct ControlContext<'a> {
    /// Simulated time of the step, s.
    pub t_s: f64,
    /// The control period `Ts`, s.
    pub ts_s: f64,
    /// The mission's yaw-rate override (the turn of a `return`), rad/s.
    pub yaw_rate_override_rps: Option<f64>,
    /// The mission's phase after this step's update.
    pub phase: MissionPhase,
    /// The plant (the truth, for a flight controller's own estimator).
    pub plant: &'a Plant,
}

/// Turns sensor samples into the attitude command the plant flies.
pub trait Controller {
    /// An IMU sample; `dt_s` is the time since the previous one (`None` for the first).
    fn on_imu(&mut self, imu: &ImuSample, dt_s: Option<f64>);
    /// An optical-flow sample; `std_mps` is its standard deviation as handed to an EKF
    /// (floored at `FLOW_STD_FLOOR_MPS` of `closed_loop.rs`).
    fn on_flow(&mut self, flow: &FlowSample, std_mps: f64);
    /// A downward range.
    fn on_range_down(&mut self, range: &RangeSample);
    /// An upward range (the loop also buffers it for [`StepInput::range_up`]).
    fn on_range_up(&mut self, _range: &RangeSample) {}
    /// A 2D scan (the loop also buffers it for [`StepInput::scan`]).
    fn on_scan(&mut self, _scan: &LidarScanSample) {}
    /// A 3D lidar sweep (the loop also hands it to [`StepInput::cloud`] of the next step).
    fn on_cloud(&mut self, _cloud: &Lidar3dSample) {}
    /// After each plant sub-step and its sensors, at simulated time `t_s`.
    fn on_substep(&mut self, _t_s: f64, _plant: &Plant) {}
    /// The estimate `[z, vx, vy, vz, phi, theta]` the mission and the log use.
    fn estimate(&self) -> [f64; 6];
    /// One control step: the output whose `command` (always finite) the plant flies for `Ts`.
    fn step(&mut self, input: &StepInput<'_>, ctx: &ControlContext<'_>) -> StepOutput;
    /// The navigator's counts against late, spiky and vanished inputs (`metrics.json`
    /// `inputs`; none without the navigator).
    fn input_metrics(&self) -> super::metrics::InputMetrics {
        super::metrics::InputMetrics::default()
    }
    /// The log's `fallback` when the last step was held in a stale-sensor brake rather than
    /// flying the NMPC's answer (`brake:stale_<sensor>`), if it was.
    fn brake_name(&self) -> Option<&'static str> {
        None
    }
}

/// The navigator in process (the simulator's default): `subt_onboard::Onboard` around
/// `Navigator::step`, with its EKF on the IMU, flow and downward range (there is no attitude
/// source: the EKF estimates roll and pitch, the plant flies the yaw rate). The simulator's
/// mission ([`ControlContext`]) gives the references and the turn's yaw-rate override;
/// every sample is stamped with its measurement time. `StepInput::scan`, `StepInput::cloud`
/// and `StepInput::range_up` are not read: the onboard core keeps the latest valid sample
/// itself.
pub struct InProcess {
    onboard: Onboard,
    brake: Option<Sensor>,
}

/// The onboard settings of the simulated vehicle: `subt fly`'s defaults with the EKF as the
/// velocity source and the control rate `1 / Ts`; a sensor slower than its default timeout
/// allows gets `latency + 3` periods instead (so only a real outage goes stale). With the 3D
/// lidar enabled its cloud is required (a stale cloud brakes like a stale scan).
pub fn onboard_settings(ts_s: f64, sensors: &SensorSuiteSettings) -> OnboardSettings {
    let d = OnboardSettings::default();
    let timeout = |default_s: f64, rate_hz: f64, latency_s: f64| default_s.max(latency_s + 3.0 / rate_hz);
    let s = sensors;
    OnboardSettings {
        control_rate_hz: 1.0 / ts_s,
        velocity_source: VelocitySource::Ekf,
        scan_timeout_s: timeout(d.scan_timeout_s, s.lidar.rate_hz, s.lidar.latency_s),
        range_down_timeout_s: timeout(
            d.range_down_timeout_s,
            s.range_down.rate_hz,
            s.range_down.latency_s,
        ),
        range_up_timeout_s: timeout(d.range_up_timeout_s, s.range_up.rate_hz, s.range_up.latency_s),
        imu_timeout_s: timeout(d.imu_timeout_s, s.imu.rate_hz, s.imu.latency_s),
        flow_timeout_s: timeout(d.flow_timeout_s, s.flow.rate_hz, s.flow.latency_s),
        min_scan_beams: d.min_scan_beams.min(s.lidar.beam_count).max(3),
        cloud_timeout_s: timeout(d.cloud_timeout_s, s.lidar3d.rate_hz, s.lidar3d.latency_s),
        cloud_max_points: d.cloud_max_points.max(s.lidar3d.rings * s.lidar3d.columns),
        cloud_required: s.lidar3d.enabled,
        ..d
    }
}

impl InProcess {
    /// Builds the navigator and its onboard core from the scenario's controller settings
    /// and sensor suite. Without `run.wall_clock_budget` the solver runs without its wall-clock budget (see
    /// [`subt_core::solver::SolverSettings::without_time_budget`]).
    pub fn new(scenario: &Scenario) -> Result<Self, ConfigError> {
        let mut settings = scenario.controller.clone();
        if !scenario.run.wall_clock_budget {
            settings.solver = settings.solver.without_time_budget();
        }
        Self::with_settings(
            &settings,
            &onboard_settings(scenario.controller.ocp.sample_time_s, &scenario.sensors),
        )
    }

    /// Builds the navigator and its onboard core from explicit settings.
    pub fn with_settings(settings: &Settings, onboard: &OnboardSettings) -> Result<Self, ConfigError> {
        let mut onboard = Onboard::new(settings, onboard)?;
        onboard.set_attitude_required(false);
        Ok(InProcess { onboard, brake: None })
    }

    /// The navigator.
    pub fn navigator(&self) -> &Navigator {
        self.onboard.navigator()
    }

    /// The onboard core (its counters, its sensor store).
    pub fn onboard(&self) -> &Onboard {
        &self.onboard
    }

    /// The sensor whose staleness held the last step in a brake, if any.
    pub fn brake(&self) -> Option<Sensor> {
        self.brake
    }
}

impl Controller for InProcess {
    #[inline]
    fn on_imu(&mut self, imu: &ImuSample, _dt_s: Option<f64>) {
        let sample = Imu {
            gyro_rps: imu.angular_velocity_body_rps,
            accel_mps2: imu.specific_force_body_mps2,
        };
        let _ = self.onboard.on_imu(sample, imu.stamp_s);
    }

    #[inline]
    fn on_flow(&mut self, flow: &FlowSample, std_mps: f64) {
        let sample = Flow {
            v_body_mps: flow.v_body_mps,
        };
        let _ = self.onboard.on_flow_with_std(sample, std_mps, flow.stamp_s);
    }

    #[inline]
    fn on_range_down(&mut self, range: &RangeSample) {
        let _ = self.onboard.on_range_down(range.reading, range.stamp_s);
    }

    #[inline]
    fn on_range_up(&mut self, range: &RangeSample) {
        let _ = self.onboard.on_range_up(range.reading, range.stamp_s);
    }

    #[inline]
    fn on_scan(&mut self, sample: &LidarScanSample) {
        let scan = &sample.scan;
        let header = ScanHeader {
            angle_min_rad: scan.angle_min_rad,
            angle_increment_rad: scan.angle_increment_rad,
            range_min_m: scan.range_min_m,
            range_max_m: scan.range_max_m,
        };
        let _ = self
            .onboard
            .on_scan(header, scan.ranges.iter().copied(), sample.stamp_s);
    }

    #[inline]
    fn on_cloud(&mut self, sample: &Lidar3dSample) {
        let _ = self.onboard.on_cloud(&sample.cloud(), sample.stamp_s);
    }

    #[inline]
    fn estimate(&self) -> [f64; 6] {
        self.navigator().estimator().estimate().model_state()
    }

    #[inline]
    fn step(&mut self, input: &StepInput<'_>, ctx: &ControlContext<'_>) -> StepOutput {
        let mission = MissionOutput {
            references: input.references,
            yaw_rate_override_rps: ctx.yaw_rate_override_rps,
        };
        let flying = ctx.phase.is_flying();
        self.onboard.set_input_ages(Some(input.ages));
        let step = self
            .onboard
            .guarded_step(ctx.t_s, ctx.ts_s, input.yaw_rate_rps, &mission, flying);
        self.brake = step.brake;
        step.output
    }

    fn input_metrics(&self) -> super::metrics::InputMetrics {
        super::metrics::InputMetrics::of(self.navigator())
    }

    fn brake_name(&self) -> Option<&'static str> {
        self.brake.map(|s| s.brake_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::runner::{shipped_scenario, ClosedLoop};

    /// The in-process navigator behind the seam, counting the calls.
    struct Counting {
        inner: InProcess,
        calls: [u64; 7],
    }

    impl Controller for Counting {
        fn on_imu(&mut self, imu: &ImuSample, dt_s: Option<f64>) {
            self.calls[0] += 1;
            self.inner.on_imu(imu, dt_s);
        }
        fn on_flow(&mut self, flow: &FlowSample, std_mps: f64) {
            self.calls[1] += 1;
            self.inner.on_flow(flow, std_mps);
        }
        fn on_range_down(&mut self, range: &RangeSample) {
            self.calls[2] += 1;
            self.inner.on_range_down(range);
        }
        fn on_range_up(&mut self, range: &RangeSample) {
            self.calls[3] += 1;
            self.inner.on_range_up(range);
        }
        fn on_scan(&mut self, scan: &LidarScanSample) {
            self.calls[4] += 1;
            self.inner.on_scan(scan);
        }
        fn on_substep(&mut self, _t_s: f64, _plant: &Plant) {
            self.calls[5] += 1;
        }
        fn estimate(&self) -> [f64; 6] {
            self.inner.estimate()
        }
        fn step(&mut self, input: &StepInput<'_>, ctx: &ControlContext<'_>) -> StepOutput {
            self.calls[6] += 1;
            self.inner.step(input, ctx)
        }
    }

    #[test]
    fn a_controller_behind_the_seam_flies_the_in_process_run_exactly() {
        let mut scenario = shipped_scenario("paper_tunnel_6x4").unwrap();
        scenario.run.duration = 4.0;
        let reference = ClosedLoop::new(&scenario).unwrap().finish();
        let counting = Counting {
            inner: InProcess::new(&scenario).unwrap(),
            calls: [0; 7],
        };
        let mut closed_loop = ClosedLoop::with_controller(&scenario, counting).unwrap();
        closed_loop.run_to_end();
        let calls = closed_loop.controller().calls;
        let steps = (4.0 / scenario.controller.ocp.sample_time_s).round() as u64;
        let ts = scenario.controller.ocp.sample_time_s;
        let substeps = (ts * scenario.plant.integration_rate_hz).ceil() as u64;
        let outcome = closed_loop.finish();
        assert_eq!(outcome.rows.len(), reference.rows.len());
        for (a, b) in outcome.rows.iter().zip(&reference.rows) {
            let strip = |r: &crate::runner::LogRow| crate::runner::LogRow {
                solve_us: 0.0,
                solve_cpu_us: 0.0,
                ..*r
            };
            assert_eq!(strip(a), strip(b), "at t = {} s", a.t_s);
        }
        assert_eq!(calls[6], steps, "one step per period");
        assert_eq!(calls[5], steps * substeps, "one on_substep per plant sub-step");
        let s = &scenario.sensors;
        for (k, rate_hz) in [
            (0, s.imu.rate_hz),
            (1, s.flow.rate_hz),
            (3, s.range_up.rate_hz),
            (4, s.lidar.rate_hz),
        ] {
            let expected = 4.0 * rate_hz;
            assert!(
                (calls[k] as f64 - expected).abs() <= 0.05 * expected + 2.0,
                "call {k}: {} for {expected} expected",
                calls[k]
            );
        }
        assert!(calls[2] > 0);
    }
}
