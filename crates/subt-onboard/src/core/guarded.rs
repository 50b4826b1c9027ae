//! [`Onboard::guarded_step`]: the control step of a host that runs its own mission (the
//! simulator's in-process navigator, `crates/subt-sim/src/runner/controller.rs`): the
//! freshness checks, the stale brake and the navigator call of [`Onboard::step`], with the
//! mission's references, the yaw rate and the period handed in.

use subt_core::model::N_OBSTACLES;
use subt_core::navigator::{References, StepOutput};

use super::{Notice, Onboard};
use crate::mission::MissionOutput;
use crate::sensors::Sensor;

/// What one [`Onboard::guarded_step`] produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuardedStep {
    /// The navigator's output (with the mission's yaw-rate override); under a brake on a
    /// stale state sensor a level hover that the NMPC never saw (no report).
    pub output: StepOutput,
    /// The sensor whose staleness holds the vehicle in a brake, if any.
    pub brake: Option<Sensor>,
    /// A brake that started or ended in this step.
    pub notice: Option<Notice>,
}

impl Onboard {
    /// One control step at `now_s` for a host that runs its own mission: `mission` (its
    /// references and yaw-rate override), `flying` (whether a brake applies: not before
    /// take-off or after the end), the gyro z rate `yaw_rate_rps` for the heading filter and
    /// the period `dt_s` handed to `Navigator::step`. The checks are [`Self::step`]'s: a stale
    /// state sensor holds a level hover without the NMPC; a stale scan (or a stale cloud
    /// when `cloud_required`) zeroes the velocity references and keeps the old one out. Mission, yaw setpoint and thrust are the host's.
    pub fn guarded_step(
        &mut self,
        now_s: f64,
        dt_s: f64,
        yaw_rate_rps: f64,
        mission: &MissionOutput,
        flying: bool,
    ) -> GuardedStep {
        self.last_step_s = Some(now_s);
        let notice = self.update_brake(self.stale_sensor(now_s), flying);
        let mut output = match self.brake {
            Some(_) if !self.perception_brake(now_s) => {
                self.hover_output(now_s, mission.references.altitude_m)
            }
            brake => {
                let references = if self.perception_brake(now_s) {
                    References {
                        vx_mps: 0.0,
                        vy_mps: 0.0,
                        ..mission.references
                    }
                } else {
                    mission.references
                };
                let estimate = self.external_estimate(self.altitude_m(now_s), self.fresh_attitude(now_s));
                let out = self.navigator_step(estimate, yaw_rate_rps, references, dt_s);
                if brake.is_none() && out.fallback.is_some() {
                    self.counters.fallbacks += 1;
                }
                out
            }
        };
        if let Some(r) = mission.yaw_rate_override_rps {
            output.command.yaw_rate_rps = r;
        }
        GuardedStep {
            output,
            brake: self.brake,
            notice,
        }
    }

    /// A level hover that did not go through the NMPC (the sectors count as free), holding
    /// the altitude when the downward range is fresh ([`Onboard::stale_hover`]).
    fn hover_output(&self, now_s: f64, z_ref_m: f64) -> StepOutput {
        let free_m = self.navigator.settings().navigator.unknown_distance_m;
        StepOutput {
            command: self.stale_hover(now_s, z_ref_m),
            distances_m: [free_m; N_OBSTACLES],
            planes: subt_core::ocp::planes::PlaneRows::new(),
            measured_m: [None; N_OBSTACLES],
            free_direction_rad: None,
            heading_rad: 0.0,
            report: None,
            fallback: None,
            held_plan: false,
            scan_rejected: false,
        }
    }
}
