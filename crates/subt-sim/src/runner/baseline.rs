//! The reactive baselines behind the closed loop's seam (`controller.rs`): [`Baseline`] is
//! `subt_baselines::BaselineNavigator` (PX4's CollisionPrevention velocity clamp or the
//! potential field, `crates/subt-baselines`) fed the same samples as the in-process NMPC —
//! subt-core's EKF on the IMU, flow and downward range, the newest scan and upward range at
//! each step, the mission's references and its turn's yaw-rate override.
//!
//! What the NMPC's `subt_onboard::Onboard` adds and a baseline does without: the per-sensor
//! freshness brakes for the IMU, flow and downward range (a baseline stops on a stale *scan*
//! by itself: `subt_baselines` `STALE_SCAN_S`, logged as `brake:stale_scan`) and its sample validation beyond finiteness
//! (a non-finite sample is dropped here before it reaches the EKF).
//!
//! [`Selected`] is the one switch: the controller `run.controller` names, built from the
//! scenario; `ClosedLoop::selected` flies it. With `nmpc` it is exactly [`InProcess`].

use subt_baselines::{BaselineNavigator, ControllerKind};
use subt_core::navigator::{StepInput, StepOutput};
use subt_core::ConfigError;

use super::closed_loop::ClosedLoop;
use super::controller::{ControlContext, Controller, InProcess};
use super::scenario::Scenario;
use crate::error::SimError;
use crate::plant::Plant;
use crate::sensors::{FlowSample, ImuSample, Lidar3dSample, LidarScanSample, RangeSample};

/// A reactive baseline as the closed loop's controller.
pub struct Baseline {
    navigator: BaselineNavigator,
    imu_timeout_s: f64,
}

impl Baseline {
    /// The baseline `scenario.run.controller` names, with the scenario's navigator settings
    /// (estimator, heading, perception, input box) and `[baseline]` settings.
    pub fn new(scenario: &Scenario) -> Result<Self, ConfigError> {
        let onboard =
            super::controller::onboard_settings(scenario.controller.ocp.sample_time_s, &scenario.sensors);
        Ok(Baseline {
            navigator: BaselineNavigator::new(
                scenario.run.controller,
                &scenario.controller,
                &scenario.baseline,
            )?,
            imu_timeout_s: onboard.imu_timeout_s,
        })
    }

    /// The baseline navigator.
    pub fn navigator(&self) -> &BaselineNavigator {
        &self.navigator
    }
}

impl Controller for Baseline {
    fn on_imu(&mut self, imu: &ImuSample, dt_s: Option<f64>) {
        let finite = imu
            .angular_velocity_body_rps
            .iter()
            .chain(&imu.specific_force_body_mps2)
            .all(|v| v.is_finite());
        if let Some(dt) = dt_s.filter(|dt| finite && *dt > 0.0 && *dt <= self.imu_timeout_s) {
            let _ = self
                .navigator
                .on_imu(imu.angular_velocity_body_rps, imu.specific_force_body_mps2, dt);
        }
    }

    fn on_flow(&mut self, flow: &FlowSample, std_mps: f64) {
        if flow.v_body_mps.iter().all(|v| v.is_finite()) {
            let _ = self.navigator.on_flow(flow.v_body_mps, std_mps);
        }
    }

    fn on_range_down(&mut self, range: &RangeSample) {
        if range.reading.range_m.is_finite() {
            let _ = self.navigator.on_range_down(range.reading.range_m);
        }
    }

    fn estimate(&self) -> [f64; 6] {
        self.navigator.estimator().estimate().model_state()
    }

    fn step(&mut self, input: &StepInput<'_>, ctx: &ControlContext<'_>) -> StepOutput {
        let mut out = self.navigator.step(input, ctx.ts_s);
        if let Some(r) = ctx.yaw_rate_override_rps {
            out.command.yaw_rate_rps = r;
        }
        out
    }

    /// `brake:stale_scan` (`subt_onboard::Sensor::brake_str`) while the baseline stops for a
    /// stale scan by itself; its other inputs have no freshness brake.
    fn brake_name(&self) -> Option<&'static str> {
        (!self.navigator.scan_is_fresh()).then(|| subt_onboard::Sensor::Scan.brake_str())
    }
}

/// The controller `run.controller` selects.
pub enum Selected {
    /// The NMPC (`nmpc`).
    Nmpc(Box<InProcess>),
    /// A reactive baseline.
    Baseline(Box<Baseline>),
}

impl Selected {
    /// Builds the scenario's controller.
    pub fn new(scenario: &Scenario) -> Result<Self, ConfigError> {
        Ok(match scenario.run.controller {
            ControllerKind::Nmpc => Selected::Nmpc(Box::new(InProcess::new(scenario)?)),
            _ => Selected::Baseline(Box::new(Baseline::new(scenario)?)),
        })
    }
}

impl Controller for Selected {
    #[inline]
    fn on_imu(&mut self, imu: &ImuSample, dt_s: Option<f64>) {
        match self {
            Selected::Nmpc(c) => c.on_imu(imu, dt_s),
            Selected::Baseline(c) => c.on_imu(imu, dt_s),
        }
    }
    #[inline]
    fn on_flow(&mut self, flow: &FlowSample, std_mps: f64) {
        match self {
            Selected::Nmpc(c) => c.on_flow(flow, std_mps),
            Selected::Baseline(c) => c.on_flow(flow, std_mps),
        }
    }
    #[inline]
    fn on_range_down(&mut self, range: &RangeSample) {
        match self {
            Selected::Nmpc(c) => c.on_range_down(range),
            Selected::Baseline(c) => c.on_range_down(range),
        }
    }
    #[inline]
    fn on_range_up(&mut self, range: &RangeSample) {
        match self {
            Selected::Nmpc(c) => c.on_range_up(range),
            Selected::Baseline(c) => c.on_range_up(range),
        }
    }
    #[inline]
    fn on_scan(&mut self, scan: &LidarScanSample) {
        match self {
            Selected::Nmpc(c) => c.on_scan(scan),
            Selected::Baseline(c) => c.on_scan(scan),
        }
    }
    #[inline]
    fn on_cloud(&mut self, cloud: &Lidar3dSample) {
        match self {
            Selected::Nmpc(c) => c.on_cloud(cloud),
            Selected::Baseline(c) => c.on_cloud(cloud),
        }
    }
    #[inline]
    fn on_substep(&mut self, t_s: f64, plant: &Plant) {
        match self {
            Selected::Nmpc(c) => c.on_substep(t_s, plant),
            Selected::Baseline(c) => c.on_substep(t_s, plant),
        }
    }
    #[inline]
    fn estimate(&self) -> [f64; 6] {
        match self {
            Selected::Nmpc(c) => c.estimate(),
            Selected::Baseline(c) => c.estimate(),
        }
    }
    #[inline]
    fn step(&mut self, input: &StepInput<'_>, ctx: &ControlContext<'_>) -> StepOutput {
        match self {
            Selected::Nmpc(c) => c.step(input, ctx),
            Selected::Baseline(c) => c.step(input, ctx),
        }
    }
    fn input_metrics(&self) -> super::metrics::InputMetrics {
        match self {
            Selected::Nmpc(c) => c.input_metrics(),
            Selected::Baseline(c) => c.input_metrics(),
        }
    }
    fn brake_name(&self) -> Option<&'static str> {
        match self {
            Selected::Nmpc(c) => c.brake_name(),
            Selected::Baseline(c) => c.brake_name(),
        }
    }
}

impl ClosedLoop<Selected> {
    /// [`ClosedLoop::new`] with the controller `run.controller` names (the NMPC by default,
    /// then flying exactly as `ClosedLoop::new`).
    pub fn selected(scenario: &Scenario) -> Result<Self, SimError> {
        let controller = Selected::new(scenario).map_err(|e| SimError::bad("controller", e.to_string()))?;
        Self::with_controller(scenario, controller)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::runner::shipped_scenario;

    #[test]
    fn selected_nmpc_flies_the_in_process_run_exactly() {
        // a 2D scan with sensor latency (its compensation is counted), and a 3D lidar's cloud
        // (every sample the in-process navigator takes must reach it through the seam)
        for name in ["paper_tunnel_6x4", "subt_cave_straight_3d"] {
            let mut scenario = shipped_scenario(name).unwrap();
            scenario.run.duration = 3.0;
            scenario.sensors.lidar.latency_s = 0.05;
            let a = ClosedLoop::new(&scenario).unwrap().finish();
            let b = ClosedLoop::selected(&scenario).unwrap().finish();
            assert_eq!(a.rows.len(), b.rows.len(), "{name}");
            for (x, y) in a.rows.iter().zip(&b.rows) {
                assert_eq!(x.command, y.command, "{name} at t = {} s", x.t_s);
                assert_eq!(x.position_world_m, y.position_world_m, "{name}");
            }
            assert_eq!(a.metrics.inputs, b.metrics.inputs, "{name}: input metrics differ");
        }
    }
}
