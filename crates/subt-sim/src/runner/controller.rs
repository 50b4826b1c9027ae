//! The closed loop's one seam: what turns the sensor samples into the attitude command that
//! the plant flies (`crates/subt-sim/src/runner/closed_loop.rs`).
//!
//! [`InProcess`] (the default) is `Navigator::step` (`crates/subt-core/src/navigator.rs`)
//! in the simulator's own thread, exactly as the loop has always called it. Another
//! implementation can put anything between the samples and the command: `subt sim --link
//! mavlink:URL` (`crates/subt-cli/src/sim_link.rs`) plays a flight controller over MAVLink
//! and lets a separate `subt fly` process be the navigator.
//!
//! The loop calls, in this order: [`Controller::on_imu`], [`Controller::on_flow`],
//! [`Controller::on_range_down`], [`Controller::on_range_up`], [`Controller::on_scan`] for
//! every sample as it is delivered (after each plant sub-step), then
//! [`Controller::on_substep`] once per sub-step, and [`Controller::step`] once per control
//! period `Ts`. The command `step` returns is held for `Ts`.

use subt_core::navigator::{Navigator, StepInput, StepOutput};
use subt_core::{ConfigError, Settings};

use super::mission::MissionPhase;
use crate::plant::Plant;
use crate::sensors::{FlowSample, ImuSample, LidarScanSample, RangeSample};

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
    /// After each plant sub-step and its sensors, at simulated time `t_s`.
    fn on_substep(&mut self, _t_s: f64, _plant: &Plant) {}
    /// The estimate `[z, vx, vy, vz, phi, theta]` the mission and the log use.
    fn estimate(&self) -> [f64; 6];
    /// One control step: the output whose `command` (always finite) the plant flies for `Ts`.
    fn step(&mut self, input: &StepInput<'_>, ctx: &ControlContext<'_>) -> StepOutput;
}

/// The navigator in process (the simulator's default): EKF on the IMU, flow and downward
/// range; `Navigator::step` every period; the mission's yaw-rate override replaces the
/// heading correction's command.
pub struct InProcess {
    navigator: Navigator,
}

impl InProcess {
    /// Builds the navigator from the scenario's controller settings.
    pub fn new(settings: &Settings) -> Result<Self, ConfigError> {
        Ok(InProcess {
            navigator: Navigator::new(settings)?,
        })
    }

    /// The navigator.
    pub fn navigator(&self) -> &Navigator {
        &self.navigator
    }
}

impl Controller for InProcess {
    #[inline]
    fn on_imu(&mut self, imu: &ImuSample, dt_s: Option<f64>) {
        if let Some(dt) = dt_s {
            let _ = self
                .navigator
                .on_imu(imu.angular_velocity_body_radps, imu.specific_force_body_mps2, dt);
        }
    }

    #[inline]
    fn on_flow(&mut self, flow: &FlowSample, std_mps: f64) {
        let _ = self.navigator.on_flow(flow.v_body_mps, std_mps);
    }

    #[inline]
    fn on_range_down(&mut self, range: &RangeSample) {
        let _ = self.navigator.on_range_down(range.reading.range_m);
    }

    #[inline]
    fn estimate(&self) -> [f64; 6] {
        self.navigator.estimator().estimate().model_state()
    }

    #[inline]
    fn step(&mut self, input: &StepInput<'_>, ctx: &ControlContext<'_>) -> StepOutput {
        let mut out = self.navigator.step(input, ctx.ts_s);
        if let Some(r) = ctx.yaw_rate_override_rps {
            out.command.yaw_rate_rps = r;
        }
        out
    }
}
