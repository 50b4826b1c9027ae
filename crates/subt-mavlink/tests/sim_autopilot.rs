//! The simulated flight controller (`crates/subt-mavlink/src/autopilot_sim.rs`) applies the
//! companion's SET_ATTITUDE_TARGET (built by `codec::set_attitude_target`, as `subt fly`
//! sends it) the way PX4 and ArduCopter do: OFFBOARD only after > 2 Hz for > 1 s, the
//! offboard loss after COM_OF_LOSS_T / GUID_TIMEOUT, yaw from `q` with a P gain plus the
//! feed-forward, thrust normalization or ArduCopter's climb rate, mixed rate bits = guided
//! stop, non-unit quaternions dropped.

use mavlink::dialects::common::{
    AttitudeTargetTypemask, MavCmd, MavMessage, MavResult, COMMAND_LONG_DATA, SET_ATTITUDE_TARGET_DATA,
};
use subt_mavlink::autopilot_sim::{AutopilotSim, Personality};
use subt_mavlink::codec;
use subt_mavlink::Autopilot;
use subt_onboard::AttitudeTarget;

const G: f64 = 9.81;

fn target(yaw_rad: f64, yaw_rate_radps: f64, thrust: f64) -> AttitudeTarget {
    AttitudeTarget {
        roll_rad: 0.05,
        pitch_rad: 0.1,
        yaw_rad,
        yaw_rate_radps,
        thrust,
    }
}

fn setpoint(a: Autopilot, t: &AttitudeTarget) -> SET_ATTITUDE_TARGET_DATA {
    match codec::set_attitude_target(t, a, 0, 1, 1) {
        MavMessage::SET_ATTITUDE_TARGET(m) => m,
        other => panic!("{other:?}"),
    }
}

/// Streams `t` at `rate_hz` over `[from_s, to_s)`; returns the time after the last one.
fn stream(
    fc: &mut AutopilotSim,
    a: Autopilot,
    t: &AttitudeTarget,
    from_s: f64,
    to_s: f64,
    rate_hz: f64,
) -> f64 {
    let m = setpoint(a, t);
    let mut s = from_s;
    while s < to_s {
        fc.on_set_attitude_target(&m, s);
        fc.update(s);
        s += 1.0 / rate_hz;
    }
    s
}

fn engaged_in_heartbeat(fc: &AutopilotSim, a: Autopilot) -> (bool, bool) {
    match fc.heartbeat() {
        MavMessage::HEARTBEAT(hb) => codec::armed_and_offboard(&hb, a),
        other => panic!("{other:?}"),
    }
}

#[test]
fn px4_enters_offboard_only_after_a_second_of_setpoints_and_flies_them() {
    let a = Autopilot::Px4;
    let mut fc = AutopilotSim::new(Personality::new(a, 0.5), G);
    let t = target(0.3, 0.2, 0.6);
    // disarmed: motors off
    assert_eq!(fc.command(0.0, 0.0, 0.0).thrust_mps2, 0.0);
    stream(&mut fc, a, &t, 0.0, 0.95, 20.0);
    assert!(!fc.engaged(), "OFFBOARD before 1 s of stream");
    assert_eq!(engaged_in_heartbeat(&fc, a), (false, false));
    let s = stream(&mut fc, a, &t, 0.95, 1.2, 20.0);
    assert!(fc.engaged());
    assert_eq!(engaged_in_heartbeat(&fc, a), (true, true));
    assert_eq!(fc.counters().engagements, 1);
    let c = fc.command(s, 0.1, 0.0);
    assert!(
        (c.roll_rad - 0.05).abs() < 1e-6 && (c.pitch_rad - 0.1).abs() < 1e-6,
        "{c:?}"
    );
    // PX4: yaw from q with MC_YAW_P = 2.8, body_yaw_rate as the feed-forward
    assert!(
        (c.yaw_rate_radps - (0.2 + 2.8 * (0.3 - 0.1))).abs() < 1e-5,
        "{c:?}"
    );
    // thrust 0.6 at MPC_THR_HOVER 0.5 = 1.2 g
    assert!((c.thrust_mps2 - 1.2 * G).abs() < 1e-5, "{c:?}");
}

#[test]
fn a_slow_stream_never_engages() {
    let a = Autopilot::Px4;
    let mut fc = AutopilotSim::new(Personality::new(a, 0.5), G);
    stream(&mut fc, a, &target(0.0, 0.0, 0.5), 0.0, 5.0, 1.5);
    assert!(!fc.engaged());
    assert_eq!(fc.counters().engagements, 0);
}

#[test]
fn px4_offboard_loss_after_com_of_loss_t_is_a_level_hold_until_the_pilot_switches_back() {
    let a = Autopilot::Px4;
    let mut fc = AutopilotSim::new(Personality::new(a, 0.5), G);
    let t = target(0.0, 0.0, 0.7);
    let s = stream(&mut fc, a, &t, 0.0, 2.0, 20.0);
    assert!(fc.engaged());
    // silent: still the last setpoint at 0.9 s, the failsafe after COM_OF_LOSS_T = 1 s
    assert!((fc.command(s + 0.9, 0.0, 0.0).thrust_mps2 - 1.4 * G).abs() < 1e-5);
    let c = fc.command(s + 1.1, 0.0, -0.5);
    assert!(!fc.engaged());
    assert_eq!(fc.counters().offboard_losses, 1);
    assert_eq!((c.roll_rad, c.pitch_rad, c.yaw_rate_radps), (0.0, 0.0, 0.0));
    // holds the climb rate at 0: sinking at 0.5 m/s -> more than g
    assert!((c.thrust_mps2 - (G + 4.0 * 0.5)).abs() < 1e-9, "{c:?}");
    assert_eq!(engaged_in_heartbeat(&fc, a), (true, false));
    // the stream is back: one setpoint does not leave the failsafe, > 1 s of them does
    let back = s + 3.0;
    stream(&mut fc, a, &t, back, back + 0.5, 20.0);
    assert!(!fc.engaged());
    stream(&mut fc, a, &t, back + 0.5, back + 1.3, 20.0);
    assert!(fc.engaged());
    assert_eq!(fc.counters().engagements, 2);
    assert!(fc.counters().failsafe_periods >= 1);
}

#[test]
fn ardupilot_guided_timeout_mixed_bits_unit_quaternion_and_climb_rate() {
    let a = Autopilot::Ardupilot;
    let mut fc = AutopilotSim::new(Personality::new(a, 0.5), G);
    let t = target(0.2, 0.0, 0.55);
    let s = stream(&mut fc, a, &t, 0.0, 1.5, 20.0);
    assert!(fc.engaged());
    assert_eq!(engaged_in_heartbeat(&fc, a), (true, true));
    // ATC_ANG_YAW_P 4.5, yaw rate ignored (mask 7): no feed-forward
    let c = fc.command(s, 0.0, 0.0);
    assert!((c.yaw_rate_radps - 4.5 * 0.2).abs() < 1e-5, "{c:?}");
    assert!(
        (c.thrust_mps2 - 1.1 * G).abs() < 1e-5,
        "GUID_OPTIONS 8: thrust is a thrust"
    );
    // GUID_TIMEOUT = 3 s: still flying at 2.9 s, a level hold at 3.1 s, the next setpoint resumes
    assert!(fc.command(s + 2.9, 0.0, 0.0).pitch_rad > 0.05);
    assert_eq!(fc.command(s + 3.1, 0.0, 0.0).pitch_rad, 0.0);
    assert_eq!(fc.counters().offboard_losses, 1);
    fc.on_set_attitude_target(&setpoint(a, &t), s + 3.2);
    assert!(fc.command(s + 3.2, 0.0, 0.0).pitch_rad > 0.05);

    // mixed rate bits (PX4's mask 3) -> a guided stop
    let mut mixed = setpoint(a, &t);
    mixed.type_mask = AttitudeTargetTypemask::ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE
        | AttitudeTargetTypemask::ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE;
    fc.on_set_attitude_target(&mixed, s + 3.25);
    let c = fc.command(s + 3.25, 0.0, 0.0);
    assert_eq!((c.pitch_rad, c.yaw_rate_radps, c.thrust_mps2), (0.0, 0.0, G));
    assert_eq!(fc.counters().guided_stops, 1);
    // a quaternion off unit length by more than 1e-3 is dropped
    let mut long = setpoint(a, &t);
    long.q = long.q.map(|c| c * 1.01);
    let before = fc.counters().rejected_setpoints;
    fc.on_set_attitude_target(&long, s + 3.3);
    assert_eq!(fc.counters().rejected_setpoints, before + 1);

    // GUID_OPTIONS without bit 3: thrust is a climb rate (0.5 = hold, 1 = WPNAV_SPEED_UP)
    let mut p = Personality::new(a, 0.5);
    p.guid_options = 0;
    let mut fc = AutopilotSim::new(p, G);
    let s = stream(&mut fc, a, &target(0.0, 0.0, 0.75), 0.0, 1.5, 20.0);
    let c = fc.command(s, 0.0, 0.25);
    // climb 0.5 * 2.5 = 1.25 m/s, climbing at 0.25: g + 4 * 1.0
    assert!((c.thrust_mps2 - (G + 4.0)).abs() < 1e-5, "{c:?}");
}

fn command_long(command: MavCmd, param1: f32, param2: f32) -> COMMAND_LONG_DATA {
    COMMAND_LONG_DATA {
        param1,
        param2,
        command,
        target_system: 1,
        target_component: 1,
        ..COMMAND_LONG_DATA::default()
    }
}

#[test]
fn without_the_pilot_the_navigator_engages_by_command() {
    let a = Autopilot::Px4;
    let mut p = Personality::new(a, 0.5);
    p.pilot_engages = false;
    let mut fc = AutopilotSim::new(p, G);
    let result = |m: Option<MavMessage>| match m {
        Some(MavMessage::COMMAND_ACK(ack)) => ack.result,
        other => panic!("{other:?}"),
    };
    let mode = command_long(MavCmd::MAV_CMD_DO_SET_MODE, 1.0, 6.0);
    // PX4 refuses OFFBOARD without the stream
    assert_eq!(
        result(fc.on_command(&mode, 0.0, 1, 191)),
        MavResult::MAV_RESULT_DENIED
    );
    let s = stream(&mut fc, a, &target(0.0, 0.0, 0.5), 0.0, 2.0, 20.0);
    assert!(!fc.engaged(), "no pilot: nobody switched");
    assert_eq!(
        result(fc.on_command(&mode, s, 1, 191)),
        MavResult::MAV_RESULT_ACCEPTED
    );
    let arm = command_long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, 1.0, 0.0);
    assert_eq!(
        result(fc.on_command(&arm, s, 1, 191)),
        MavResult::MAV_RESULT_ACCEPTED
    );
    assert!(fc.engaged());
    assert!(fc
        .on_command(&command_long(MavCmd::MAV_CMD_NAV_LAND, 0.0, 0.0), s, 1, 191)
        .is_none());
}
