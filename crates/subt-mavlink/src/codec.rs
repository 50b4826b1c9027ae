//! The companion side of the MAVLink conversation: incoming messages -> the onboard core
//! (through [`crate::frames`]), the core's attitude target -> SET_ATTITUDE_TARGET, the
//! autopilot rules (offboard mode, `type_mask`), our HEARTBEAT, STATUSTEXT, commands.
//! (The flight-controller side, for the simulator playing PX4/ArduCopter, belongs here too.)

use mavlink::dialects::common::{
    AttitudeTargetTypemask, MavAutopilot, MavCmd, MavFrame, MavMessage, MavModeFlag, MavResult,
    MavSensorOrientation, MavSeverity, MavState, MavType, COMMAND_ACK_DATA, COMMAND_LONG_DATA,
    HEARTBEAT_DATA, SET_ATTITUDE_TARGET_DATA, STATUSTEXT_DATA,
};
use subt_core::perception::RangeReading;
use subt_onboard::{AttitudeTarget, Flow, Imu, MissionEvent, Onboard, Rejection, Velocity};

use crate::frames;
use crate::settings::Autopilot;

/// PX4's custom main mode OFFBOARD (`custom_mode = main_mode << 16`).
pub const PX4_MAIN_MODE_OFFBOARD: u32 = 6;
/// ArduCopter's flight mode GUIDED_NOGPS.
pub const ARDUCOPTER_MODE_GUIDED_NOGPS: u32 = 20;

/// Whether a HEARTBEAT says armed, and whether it says the offboard mode of `autopilot`.
pub fn armed_and_offboard(hb: &HEARTBEAT_DATA, autopilot: Autopilot) -> (bool, bool) {
    let armed = hb.base_mode.contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED);
    let custom = hb
        .base_mode
        .contains(MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED);
    let offboard = custom
        && match autopilot {
            Autopilot::Px4 => (hb.custom_mode >> 16) & 0xff == PX4_MAIN_MODE_OFFBOARD,
            Autopilot::Ardupilot => hb.custom_mode == ARDUCOPTER_MODE_GUIDED_NOGPS,
        };
    (armed, offboard)
}

/// The `type_mask` of our SET_ATTITUDE_TARGET. PX4: attitude from `q`, roll and pitch
/// rates ignored, yaw rate kept as the feed-forward (mask 3). ArduCopter: all three rate bits
/// equal (a mix drops it to a guided stop): all ignored, the yaw comes from `q` (mask 7).
pub fn type_mask(autopilot: Autopilot) -> AttitudeTargetTypemask {
    let rp = AttitudeTargetTypemask::ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE
        | AttitudeTargetTypemask::ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE;
    match autopilot {
        Autopilot::Px4 => rp,
        Autopilot::Ardupilot => rp | AttitudeTargetTypemask::ATTITUDE_TARGET_TYPEMASK_BODY_YAW_RATE_IGNORE,
    }
}

/// The core's attitude target (FLU) -> SET_ATTITUDE_TARGET (NED -> FRD quaternion, FRD yaw
/// rate, thrust 0..1).
pub fn set_attitude_target(
    t: &AttitudeTarget,
    autopilot: Autopilot,
    time_boot_ms: u32,
    target_system: u8,
    target_component: u8,
) -> MavMessage {
    let q = frames::quaternion_ned_frd(t.roll_rad, t.pitch_rad, t.yaw_rad);
    let mask = type_mask(autopilot);
    let yaw_rate = if mask.contains(AttitudeTargetTypemask::ATTITUDE_TARGET_TYPEMASK_BODY_YAW_RATE_IGNORE) {
        0.0
    } else {
        frames::yaw_rate_flu_to_frd(t.yaw_rate_radps)
    };
    MavMessage::SET_ATTITUDE_TARGET(SET_ATTITUDE_TARGET_DATA {
        time_boot_ms,
        q: q.map(|c| c as f32),
        body_roll_rate: 0.0,
        body_pitch_rate: 0.0,
        body_yaw_rate: yaw_rate as f32,
        thrust: t.thrust.clamp(0.0, 1.0) as f32,
        target_system,
        target_component,
        type_mask: mask,
        thrust_body: [0.0; 3],
    })
}

/// Our HEARTBEAT: an onboard controller, not an autopilot.
pub fn heartbeat(active: bool) -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype: MavType::MAV_TYPE_ONBOARD_CONTROLLER,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        base_mode: MavModeFlag::empty(),
        system_status: if active {
            MavState::MAV_STATE_ACTIVE
        } else {
            MavState::MAV_STATE_STANDBY
        },
        mavlink_version: 3,
    })
}

/// A STATUSTEXT (cut to its 50 characters).
pub fn statustext(severity: MavSeverity, text: &str) -> MavMessage {
    let mut end = text.len().min(50);
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    MavMessage::STATUSTEXT(STATUSTEXT_DATA {
        severity,
        text: text[..end].into(),
        id: 0,
        chunk_seq: 0,
    })
}

/// A COMMAND_LONG to the flight controller.
pub fn command(command: MavCmd, params: [f32; 7], target_system: u8, target_component: u8) -> MavMessage {
    MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        param1: params[0],
        param2: params[1],
        param3: params[2],
        param4: params[3],
        param5: params[4],
        param6: params[5],
        param7: params[6],
        command,
        target_system,
        target_component,
        confirmation: 0,
    })
}

/// `--engage`: the commands that switch the autopilot to its offboard mode and arm it.
pub fn engage_commands(autopilot: Autopilot, target_system: u8, target_component: u8) -> [MavMessage; 2] {
    let mode = match autopilot {
        Autopilot::Px4 => PX4_MAIN_MODE_OFFBOARD,
        Autopilot::Ardupilot => ARDUCOPTER_MODE_GUIDED_NOGPS,
    } as f32;
    [
        command(
            MavCmd::MAV_CMD_DO_SET_MODE,
            [1.0, mode, 0.0, 0.0, 0.0, 0.0, 0.0],
            target_system,
            target_component,
        ),
        command(
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            target_system,
            target_component,
        ),
    ]
}

/// A mission command addressed to us -> the mission event (None: not ours to handle).
/// RETURN_TO_LAUNCH = the paper's `return`, LAND = land, LOITER_UNLIM / DO_PAUSE_CONTINUE(0)
/// / OVERRIDE_GOTO(hold) = hold, DO_PAUSE_CONTINUE(1) / OVERRIDE_GOTO(continue) = cruise.
pub fn mission_event(c: &COMMAND_LONG_DATA) -> Option<MissionEvent> {
    match c.command {
        MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH => Some(MissionEvent::Return),
        MavCmd::MAV_CMD_NAV_LAND => Some(MissionEvent::Land),
        MavCmd::MAV_CMD_NAV_LOITER_UNLIM => Some(MissionEvent::Hold),
        MavCmd::MAV_CMD_DO_PAUSE_CONTINUE | MavCmd::MAV_CMD_OVERRIDE_GOTO => {
            if c.param1 == 0.0 {
                Some(MissionEvent::Hold)
            } else {
                Some(MissionEvent::Cruise)
            }
        }
        _ => None,
    }
}

/// The COMMAND_ACK of a command addressed to us.
pub fn command_ack(c: &COMMAND_LONG_DATA, accepted: bool, to_system: u8, to_component: u8) -> MavMessage {
    MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
        command: c.command,
        result: if accepted {
            MavResult::MAV_RESULT_ACCEPTED
        } else {
            MavResult::MAV_RESULT_UNSUPPORTED
        },
        progress: 0,
        result_param2: 0,
        target_system: to_system,
        target_component: to_component,
    })
}

/// What feeding one message did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fed {
    /// A sensor sample went into the core.
    Sample,
    /// A sample was rejected (counted by the core).
    Rejected(Rejection),
    /// Not a sensor message (or not one we use).
    Ignored,
}

fn fed(r: Result<(), Rejection>) -> Fed {
    match r {
        Ok(()) => Fed::Sample,
        Err(e) => Fed::Rejected(e),
    }
}

/// Feeds one sensor message received at `t_s` into the core. `yaw_ned_rad` is the latest
/// autopilot yaw (for north-aligned scans and NED velocities; NaN when none yet).
pub fn feed(onboard: &mut Onboard, msg: &MavMessage, t_s: f64, yaw_ned_rad: f64) -> Fed {
    let f = |v: f32| f64::from(v);
    match msg {
        MavMessage::ATTITUDE(a) => fed(onboard.on_attitude(
            frames::attitude_from_ned(
                f(a.roll),
                f(a.pitch),
                f(a.yaw),
                [f(a.rollspeed), f(a.pitchspeed), f(a.yawspeed)],
            ),
            t_s,
        )),
        MavMessage::HIGHRES_IMU(m) => fed(onboard.on_imu(
            Imu {
                gyro_radps: frames::frd_to_flu([f(m.xgyro), f(m.ygyro), f(m.zgyro)]),
                accel_mps2: frames::frd_to_flu([f(m.xacc), f(m.yacc), f(m.zacc)]),
            },
            t_s,
        )),
        MavMessage::SCALED_IMU(m) => {
            let mg = 9.80665e-3;
            fed(onboard.on_imu(
                Imu {
                    gyro_radps: frames::frd_to_flu([m.xgyro, m.ygyro, m.zgyro].map(|v| f64::from(v) * 1e-3)),
                    accel_mps2: frames::frd_to_flu([m.xacc, m.yacc, m.zacc].map(|v| f64::from(v) * mg)),
                },
                t_s,
            ))
        }
        MavMessage::LOCAL_POSITION_NED(m) => {
            if !yaw_ned_rad.is_finite() {
                return Fed::Ignored;
            }
            let v = frames::velocity_ned_to_heading_flu([f(m.vx), f(m.vy), f(m.vz)], yaw_ned_rad);
            fed(onboard.on_velocity(Velocity { v_mps: v }, t_s))
        }
        MavMessage::ODOMETRY(m) => {
            let v = [f(m.vx), f(m.vy), f(m.vz)];
            let heading = match m.child_frame_id {
                MavFrame::MAV_FRAME_BODY_FRD => {
                    let Some(a) = onboard.sensors().attitude.as_ref() else {
                        return Fed::Ignored;
                    };
                    // the core's attitude is FLU: roll as FRD, pitch flipped
                    frames::velocity_frd_body_to_heading_flu(v, a.value.roll_rad, -a.value.pitch_rad)
                }
                MavFrame::MAV_FRAME_LOCAL_NED if yaw_ned_rad.is_finite() => {
                    frames::velocity_ned_to_heading_flu(v, yaw_ned_rad)
                }
                _ => return Fed::Ignored,
            };
            fed(onboard.on_velocity(Velocity { v_mps: heading }, t_s))
        }
        MavMessage::DISTANCE_SENSOR(m) => {
            let reading = RangeReading {
                range_m: if m.current_distance == u16::MAX {
                    f64::NAN
                } else {
                    f64::from(m.current_distance) / 100.0
                },
                range_min_m: f64::from(m.min_distance) / 100.0,
                range_max_m: f64::from(m.max_distance) / 100.0,
            };
            match m.orientation {
                MavSensorOrientation::MAV_SENSOR_ROTATION_PITCH_270 => {
                    fed(onboard.on_range_down(reading, t_s))
                }
                MavSensorOrientation::MAV_SENSOR_ROTATION_PITCH_90 => fed(onboard.on_range_up(reading, t_s)),
                _ => Fed::Ignored,
            }
        }
        MavMessage::OPTICAL_FLOW_RAD(m) => {
            let dt = f64::from(m.integration_time_us) * 1e-6;
            let distance = if m.distance > 0.0 {
                f(m.distance)
            } else {
                onboard
                    .sensors()
                    .range_down
                    .as_ref()
                    .map_or(f64::NAN, |r| r.value.range_m)
            };
            // PX4 convention: motion along +x gives positive flow about y, along +y negative
            // flow about x (gyro-compensated); FLU y is left
            // (a zero integration time gives NaN: rejected and counted by the core)
            let vx = (f(m.integrated_y) - f(m.integrated_ygyro)) / dt * distance;
            let vy_left = (f(m.integrated_x) - f(m.integrated_xgyro)) / dt * distance;
            fed(onboard.on_flow(
                Flow {
                    v_body_mps: [vx, vy_left],
                },
                t_s,
            ))
        }
        MavMessage::OBSTACLE_DISTANCE(m) => {
            let increment = if m.increment_f > 0.0 {
                f(m.increment_f)
            } else {
                f64::from(m.increment)
            };
            let north = match m.frame {
                MavFrame::MAV_FRAME_BODY_FRD => None,
                MavFrame::MAV_FRAME_GLOBAL | MavFrame::MAV_FRAME_LOCAL_NED => Some(yaw_ned_rad),
                _ => return reject_scan(onboard, t_s),
            };
            let Some(g) = frames::obstacle_geometry(
                increment,
                f(m.angle_offset),
                m.min_distance,
                m.max_distance,
                north,
            ) else {
                return reject_scan(onboard, t_s);
            };
            let max = m.max_distance;
            let bins = &m.distances[..g.bins];
            fed(onboard.on_scan(
                g.header,
                bins.iter().rev().map(|d| frames::obstacle_bin_m(*d, max)),
                t_s,
            ))
        }
        _ => Fed::Ignored,
    }
}

/// An OBSTACLE_DISTANCE that cannot be read (unknown frame, zero increment, bad limits):
/// handed to the core as an empty scan, which it rejects and counts.
fn reject_scan(onboard: &mut Onboard, t_s: f64) -> Fed {
    let header = subt_onboard::ScanHeader {
        angle_min_rad: f64::NAN,
        angle_increment_rad: f64::NAN,
        range_min_m: f64::NAN,
        range_max_m: f64::NAN,
    };
    fed(onboard.on_scan(header, std::iter::empty(), t_s))
}
