//! The flight-controller side of the conversation, for the simulator playing PX4 or
//! ArduCopter (`subt sim --link mavlink:URL`, glue in `crates/subt-cli/src/sim_link.rs`).
//! No I/O, no clock and no simulator types: samples in (core FLU frame, SI units, through
//! [`crate::frames`]), MAVLink messages out; SET_ATTITUDE_TARGET in, the command the plant
//! flies out, applied the way that autopilot applies it:
//!
//! * **PX4** (OFFBOARD, `custom_mode = 6 << 16`): roll, pitch and yaw from `q`; the yaw rate
//!   is `MC_YAW_P * (yaw_q - yaw)` plus `body_yaw_rate` as a feed-forward (PX4 has no
//!   roll + pitch + yaw-rate mode); thrust `T = thrust / MPC_THR_HOVER * g`. OFFBOARD is
//!   entered only after > 2 Hz of setpoints for > 1 s; no setpoint for `COM_OF_LOSS_T`
//!   (1 s) is the offboard-loss failsafe (here: level, hold the climb rate at 0, i.e. PX4's
//!   altitude mode without GPS), left only when the pilot switches back to OFFBOARD.
//! * **ArduCopter** (GUIDED_NOGPS, mode 20): the three rate-ignore bits must be equal, a
//!   mix is a guided stop (level, climb rate 0); `q` must be a unit quaternion (1e-3) or
//!   the setpoint is dropped; `thrust` is a thrust only with `GUID_OPTIONS` bit 3 (8), else
//!   a climb rate (0.5 = hold, 1 = `WPNAV_SPEED_UP`, 0 = `-WPNAV_SPEED_DN`) that the
//!   autopilot's vertical-velocity loop tracks; without setpoints for `GUID_TIMEOUT` (3 s)
//!   it levels and holds the climb rate at 0 until the next one.
//!
//! The simulated pilot (on by default) switches to the offboard mode and arms once the
//! setpoint stream has run > 2 Hz for > 1 s, as a pilot does; the navigator can also ask
//! for both itself (`subt fly --engage`: DO_SET_MODE, COMPONENT_ARM_DISARM). The sensor
//! messages it sends are built in `crates/subt-mavlink/src/fc_messages.rs`.

use mavlink::dialects::common::{
    AttitudeTargetTypemask, MavAutopilot, MavCmd, MavMessage, MavModeFlag, MavResult, MavState, MavType,
    COMMAND_ACK_DATA, COMMAND_LONG_DATA, HEARTBEAT_DATA, SET_ATTITUDE_TARGET_DATA,
};
use subt_core::perception::wrap_angle_rad;

use crate::codec::{ARDUCOPTER_MODE_GUIDED_NOGPS, PX4_MAIN_MODE_OFFBOARD};
use crate::frames;
use crate::settings::Autopilot;

/// PX4's main mode ALTCTL (the pilot's mode before OFFBOARD and the failsafe without GPS).
pub const PX4_MAIN_MODE_ALTCTL: u32 = 2;
/// ArduCopter's flight mode ALT_HOLD.
pub const ARDUCOPTER_MODE_ALT_HOLD: u32 = 2;
/// `GUID_OPTIONS` bit 3: SET_ATTITUDE_TARGET's `thrust` is a thrust, not a climb rate.
pub const GUID_OPTIONS_THRUST: u32 = 8;

/// The autopilot's parameters that matter to an attitude setpoint.
#[derive(Debug, Clone, PartialEq)]
pub struct Personality {
    /// PX4 or ArduCopter.
    pub autopilot: Autopilot,
    /// Normalized hover thrust (`MPC_THR_HOVER` / `MOT_THST_HOVER`).
    pub hover_throttle: f64,
    /// Yaw-angle P gain [1/s] (`MC_YAW_P` 2.8 / `ATC_ANG_YAW_P` 4.5).
    pub yaw_p_per_s: f64,
    /// Yaw-rate limit [rad/s] (`MC_YAWRATE_MAX` 200 deg/s / `ATC_RATE_Y_MAX` ~ 200 deg/s).
    pub yaw_rate_max_radps: f64,
    /// Without a setpoint for this long the offboard mode is lost [s] (`COM_OF_LOSS_T` 1 /
    /// `GUID_TIMEOUT` 3).
    pub setpoint_timeout_s: f64,
    /// ArduCopter's `GUID_OPTIONS` (bit 3 = 8: thrust is a thrust). Unused by PX4.
    pub guid_options: u32,
    /// Climb rate of thrust 1 [m/s] (`WPNAV_SPEED_UP` 2.5), ArduCopter without bit 3.
    pub speed_up_mps: f64,
    /// Descent rate of thrust 0 [m/s] (`WPNAV_SPEED_DN` 1.5), ArduCopter without bit 3.
    pub speed_down_mps: f64,
    /// Vertical-velocity P gain [1/s] of the climb-rate hold (`MPC_Z_VEL_P_ACC` 4).
    pub climb_p_per_s: f64,
    /// The simulated pilot arms and switches to the offboard mode once the stream runs.
    pub pilot_engages: bool,
}

impl Personality {
    /// The defaults of `autopilot`, with `GUID_OPTIONS = 8` for ArduCopter (what a
    /// thrust-commanding navigator needs; set 0 to fly the climb-rate semantics).
    pub fn new(autopilot: Autopilot, hover_throttle: f64) -> Self {
        let (yaw_p_per_s, setpoint_timeout_s) = match autopilot {
            Autopilot::Px4 => (2.8, 1.0),
            Autopilot::Ardupilot => (4.5, 3.0),
        };
        Personality {
            autopilot,
            hover_throttle,
            yaw_p_per_s,
            yaw_rate_max_radps: 200f64.to_radians(),
            setpoint_timeout_s,
            guid_options: GUID_OPTIONS_THRUST,
            speed_up_mps: 2.5,
            speed_down_mps: 1.5,
            climb_p_per_s: 4.0,
            pilot_engages: true,
        }
    }
}

/// What the autopilot makes the vehicle do for the next period (core FLU frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FcCommand {
    /// Roll [rad].
    pub roll_rad: f64,
    /// Pitch [rad] (positive: nose down).
    pub pitch_rad: f64,
    /// Yaw rate [rad/s] (CCW).
    pub yaw_rate_radps: f64,
    /// Mass-normalized thrust [m/s^2] (0 disarmed).
    pub thrust_mps2: f64,
}

/// Counters of the flight controller (written into the run's `metrics.json`).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct FcCounters {
    /// SET_ATTITUDE_TARGET messages accepted.
    pub setpoints: u64,
    /// Dropped: not a unit quaternion, attitude or thrust ignored, not finite.
    pub rejected_setpoints: u64,
    /// ArduCopter guided stops (mixed rate bits).
    pub guided_stops: u64,
    /// Offboard losses (no setpoint for the timeout while in the offboard mode).
    pub offboard_losses: u64,
    /// Times the offboard mode was entered (pilot or command).
    pub engagements: u64,
    /// Control periods flown in the failsafe hold.
    pub failsafe_periods: u64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Target {
    roll_rad: f64,
    pitch_rad: f64,
    yaw_rad: f64,
    yaw_rate_ff_radps: f64,
    thrust: f64,
    stop: bool,
}

/// The simulated autopilot's state.
#[derive(Debug, Clone)]
pub struct AutopilotSim {
    p: Personality,
    gravity_mps2: f64,
    armed: bool,
    offboard: bool,
    failsafe: bool,
    stream_since_s: Option<f64>,
    last_setpoint_s: Option<f64>,
    target: Option<Target>,
    counters: FcCounters,
}

impl AutopilotSim {
    /// Disarmed, not in the offboard mode.
    pub fn new(p: Personality, gravity_mps2: f64) -> Self {
        AutopilotSim {
            p,
            gravity_mps2,
            armed: false,
            offboard: false,
            failsafe: false,
            stream_since_s: None,
            last_setpoint_s: None,
            target: None,
            counters: FcCounters::default(),
        }
    }

    /// The personality.
    pub fn personality(&self) -> &Personality {
        &self.p
    }

    /// Armed and in the offboard mode (not in the failsafe).
    pub fn engaged(&self) -> bool {
        self.armed && self.offboard && !self.failsafe
    }

    /// The counters.
    pub fn counters(&self) -> FcCounters {
        self.counters
    }

    /// Whether the setpoint stream has run > 2 Hz for > 1 s at `t_s`.
    fn streaming(&self, t_s: f64) -> bool {
        match (self.stream_since_s, self.last_setpoint_s) {
            (Some(since), Some(last)) => t_s - last <= 0.5 && last - since > 1.0,
            _ => false,
        }
    }

    /// A SET_ATTITUDE_TARGET received at `t_s` (already addressed to us).
    pub fn on_set_attitude_target(&mut self, m: &SET_ATTITUDE_TARGET_DATA, t_s: f64) {
        let mask = m.type_mask;
        let ignore = |b: AttitudeTargetTypemask| mask.contains(b);
        let rates = [
            ignore(AttitudeTargetTypemask::ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE),
            ignore(AttitudeTargetTypemask::ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE),
            ignore(AttitudeTargetTypemask::ATTITUDE_TARGET_TYPEMASK_BODY_YAW_RATE_IGNORE),
        ];
        let q = m.q.map(f64::from);
        let norm = q.iter().map(|c| c * c).sum::<f64>().sqrt();
        let usable = norm.is_finite()
            && norm > 0.5
            && f64::from(m.thrust).is_finite()
            && f64::from(m.body_yaw_rate).is_finite()
            && !ignore(AttitudeTargetTypemask::ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE)
            && !ignore(AttitudeTargetTypemask::ATTITUDE_TARGET_TYPEMASK_THROTTLE_IGNORE)
            && (self.p.autopilot == Autopilot::Px4 || (norm - 1.0).abs() <= 1e-3);
        if !usable {
            self.counters.rejected_setpoints += 1;
            return;
        }
        // the stream (for OFFBOARD entry and loss) counts every usable setpoint
        match self.last_setpoint_s {
            Some(last) if t_s - last <= 0.5 => {}
            _ => self.stream_since_s = Some(t_s),
        }
        self.last_setpoint_s = Some(t_s);
        self.counters.setpoints += 1;
        let stop =
            self.p.autopilot == Autopilot::Ardupilot && !(rates[0] == rates[1] && rates[1] == rates[2]);
        if stop {
            self.counters.guided_stops += 1;
        }
        let (roll_rad, pitch_rad, yaw_rad) = frames::attitude_setpoint_from_quaternion(q.map(|c| c / norm));
        let yaw_rate_ff_radps = if rates[2] {
            0.0
        } else {
            frames::yaw_rate_frd_to_flu(f64::from(m.body_yaw_rate))
        };
        self.target = Some(Target {
            roll_rad,
            pitch_rad,
            yaw_rad,
            yaw_rate_ff_radps,
            thrust: f64::from(m.thrust).clamp(0.0, 1.0),
            stop,
        });
        if self.failsafe && self.p.autopilot == Autopilot::Ardupilot {
            // GUIDED takes the next setpoint after its time-out
            self.failsafe = false;
        }
    }

    /// A COMMAND_LONG addressed to us: DO_SET_MODE (the offboard mode) and
    /// COMPONENT_ARM_DISARM; the COMMAND_ACK to send back (`None`: not a command we take).
    pub fn on_command(
        &mut self,
        c: &COMMAND_LONG_DATA,
        t_s: f64,
        to_system: u8,
        to_component: u8,
    ) -> Option<MavMessage> {
        let result = match c.command {
            MavCmd::MAV_CMD_DO_SET_MODE => {
                let offboard = match self.p.autopilot {
                    Autopilot::Px4 => c.param2 as u32 == PX4_MAIN_MODE_OFFBOARD,
                    Autopilot::Ardupilot => c.param2 as u32 == ARDUCOPTER_MODE_GUIDED_NOGPS,
                };
                if !offboard {
                    MavResult::MAV_RESULT_UNSUPPORTED
                } else if self.p.autopilot == Autopilot::Px4 && !self.streaming(t_s) {
                    MavResult::MAV_RESULT_DENIED
                } else {
                    self.enter_offboard();
                    MavResult::MAV_RESULT_ACCEPTED
                }
            }
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM => {
                self.armed = c.param1 >= 0.5;
                MavResult::MAV_RESULT_ACCEPTED
            }
            _ => return None,
        };
        Some(MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
            command: c.command,
            result,
            progress: 0,
            result_param2: 0,
            target_system: to_system,
            target_component: to_component,
        }))
    }

    fn enter_offboard(&mut self) {
        if !self.offboard || self.failsafe {
            self.counters.engagements += 1;
        }
        self.offboard = true;
        self.failsafe = false;
    }

    /// Mode logic at `t_s`: the pilot engages; a silent stream is the offboard loss.
    pub fn update(&mut self, t_s: f64) {
        let silent = self
            .last_setpoint_s
            .is_none_or(|last| t_s - last > self.p.setpoint_timeout_s);
        if self.offboard && !self.failsafe && silent {
            self.failsafe = true;
            self.counters.offboard_losses += 1;
        }
        if self.p.pilot_engages && (!self.offboard || self.failsafe) && self.streaming(t_s) {
            self.enter_offboard();
            self.armed = true;
        }
    }

    /// The command the vehicle flies from `t_s` (after [`AutopilotSim::update`]), given the
    /// autopilot's yaw estimate (CCW) and vertical velocity (up).
    pub fn command(&mut self, t_s: f64, yaw_rad: f64, vz_up_mps: f64) -> FcCommand {
        self.update(t_s);
        let g = self.gravity_mps2;
        let climb = |rate: f64| g + self.p.climb_p_per_s * (rate - vz_up_mps);
        let hold = FcCommand {
            roll_rad: 0.0,
            pitch_rad: 0.0,
            yaw_rate_radps: 0.0,
            thrust_mps2: climb(0.0),
        };
        if !self.armed {
            return FcCommand {
                thrust_mps2: 0.0,
                ..hold
            };
        }
        let target = match self.target {
            Some(t) if self.offboard && !self.failsafe && !t.stop => t,
            _ => {
                self.counters.failsafe_periods += u64::from(self.failsafe);
                return hold;
            }
        };
        let yaw_error = wrap_angle_rad(target.yaw_rad - yaw_rad);
        let yaw_rate = (target.yaw_rate_ff_radps + self.p.yaw_p_per_s * yaw_error)
            .clamp(-self.p.yaw_rate_max_radps, self.p.yaw_rate_max_radps);
        let thrust_mps2 =
            if self.p.autopilot == Autopilot::Ardupilot && self.p.guid_options & GUID_OPTIONS_THRUST == 0 {
                let rate = if target.thrust >= 0.5 {
                    (target.thrust - 0.5) * 2.0 * self.p.speed_up_mps
                } else {
                    -(0.5 - target.thrust) * 2.0 * self.p.speed_down_mps
                };
                climb(rate)
            } else {
                target.thrust / self.p.hover_throttle * g
            };
        let finite = |v: f64| if v.is_finite() { v } else { 0.0 };
        FcCommand {
            roll_rad: finite(target.roll_rad),
            pitch_rad: finite(target.pitch_rad),
            yaw_rate_radps: finite(yaw_rate),
            thrust_mps2: if thrust_mps2.is_finite() {
                thrust_mps2.max(0.0)
            } else {
                g
            },
        }
    }

    /// The autopilot's HEARTBEAT: a quadrotor, PX4 or ArduPilot, the custom mode of its
    /// offboard mode when in it (else ALTCTL / ALT_HOLD), the armed flag.
    pub fn heartbeat(&self) -> MavMessage {
        let in_offboard = self.offboard && !self.failsafe;
        let (autopilot, custom_mode) = match self.p.autopilot {
            Autopilot::Px4 => (
                MavAutopilot::MAV_AUTOPILOT_PX4,
                if in_offboard {
                    PX4_MAIN_MODE_OFFBOARD
                } else {
                    PX4_MAIN_MODE_ALTCTL
                } << 16,
            ),
            Autopilot::Ardupilot => (
                MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
                if in_offboard {
                    ARDUCOPTER_MODE_GUIDED_NOGPS
                } else {
                    ARDUCOPTER_MODE_ALT_HOLD
                },
            ),
        };
        let mut base_mode = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED;
        if self.armed {
            base_mode |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
        }
        MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode,
            mavtype: MavType::MAV_TYPE_QUADROTOR,
            autopilot,
            base_mode,
            system_status: if self.armed {
                MavState::MAV_STATE_ACTIVE
            } else {
                MavState::MAV_STATE_STANDBY
            },
            mavlink_version: 3,
        })
    }
}
