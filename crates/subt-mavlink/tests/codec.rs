//! MAVLink messages -> the onboard core and back (`crates/subt-mavlink/src/codec.rs`): the
//! lidar's clockwise bins land on the right side, malformed fields are rejected, the
//! autopilot rules hold.

use mavlink::dialects::common::{
    AttitudeTargetTypemask, MavCmd, MavDistanceSensor, MavFrame, MavMessage, MavModeFlag,
    MavSensorOrientation, ATTITUDE_DATA, COMMAND_LONG_DATA, DISTANCE_SENSOR_DATA, HEARTBEAT_DATA,
    OBSTACLE_DISTANCE_DATA,
};
use subt_core::perception::obstacle_distances;
use subt_core::Settings;
use subt_mavlink::codec::{self, Fed};
use subt_mavlink::frames::quaternion_to_euler;
use subt_mavlink::Autopilot;
use subt_onboard::{AttitudeTarget, MissionEvent, Onboard, OnboardSettings, Rejection, Sensor};

fn core() -> Onboard {
    Onboard::new(&Settings::default(), &OnboardSettings::default()).unwrap()
}

/// 72 bins of 5 deg clockwise from forward: a wall 0.6 m to the right (FRD +y), 3 m left.
fn scan_msg(frame: MavFrame) -> MavMessage {
    let mut distances = [0u16; 72];
    for (i, d) in distances.iter_mut().enumerate() {
        let cw = (5.0 * i as f64).to_radians();
        let right = cw.sin(); // FRD y component of the beam
        let r = if right > 1e-6 {
            0.6 / right
        } else if right < -1e-6 {
            3.0 / -right
        } else {
            20.0
        };
        *d = if r > 12.0 {
            1201
        } else {
            (r * 100.0).round() as u16
        };
    }
    MavMessage::OBSTACLE_DISTANCE(OBSTACLE_DISTANCE_DATA {
        time_usec: 0,
        distances,
        min_distance: 10,
        max_distance: 1200,
        sensor_type: MavDistanceSensor::MAV_DISTANCE_SENSOR_LASER,
        increment: 5,
        increment_f: 0.0,
        angle_offset: 0.0,
        frame,
    })
}

#[test]
fn a_wall_on_the_right_is_y_minus() {
    let mut c = core();
    assert_eq!(
        codec::feed(&mut c, &scan_msg(MavFrame::MAV_FRAME_BODY_FRD), 0.0, 0.0),
        Fed::Sample
    );
    let scan = &c.sensors().scan.as_ref().unwrap().value;
    let d = obstacle_distances(scan, None, &Settings::default().perception).unwrap();
    let [_, _, left, right, _] = d.distances_m;
    assert!((right.unwrap() - 0.6).abs() < 0.02, "right (y-) {right:?}");
    assert!((left.unwrap() - 3.0).abs() < 0.05, "left (y+) {left:?}");
    // north-aligned, heading north: the same
    let mut c = core();
    codec::feed(&mut c, &scan_msg(MavFrame::MAV_FRAME_LOCAL_NED), 0.0, 0.0);
    let scan = &c.sensors().scan.as_ref().unwrap().value;
    let d = obstacle_distances(scan, None, &Settings::default().perception).unwrap();
    assert!((d.distances_m[3].unwrap() - 0.6).abs() < 0.02);
    // north-aligned bins while heading south: the wall east of the vehicle is now on its left
    let mut c = core();
    codec::feed(
        &mut c,
        &scan_msg(MavFrame::MAV_FRAME_LOCAL_NED),
        0.0,
        std::f64::consts::PI,
    );
    let scan = &c.sensors().scan.as_ref().unwrap().value;
    let d = obstacle_distances(scan, None, &Settings::default().perception).unwrap();
    assert!(
        (d.distances_m[2].unwrap() - 0.6).abs() < 0.02,
        "{:?}",
        d.distances_m
    );
}

#[test]
fn malformed_fields_never_reach_the_core() {
    let mut c = core();
    let att = MavMessage::ATTITUDE(ATTITUDE_DATA {
        roll: f32::NAN,
        ..ATTITUDE_DATA::DEFAULT
    });
    assert_eq!(
        codec::feed(&mut c, &att, 0.0, 0.0),
        Fed::Rejected(Rejection::NonFinite)
    );
    let range = |cm: u16, orientation| {
        MavMessage::DISTANCE_SENSOR(DISTANCE_SENSOR_DATA {
            min_distance: 5,
            max_distance: 1200,
            current_distance: cm,
            orientation,
            ..DISTANCE_SENSOR_DATA::DEFAULT
        })
    };
    let down = MavSensorOrientation::MAV_SENSOR_ROTATION_PITCH_270;
    assert_eq!(
        codec::feed(&mut c, &range(0, down), 0.0, 0.0),
        Fed::Rejected(Rejection::OutOfRange)
    );
    assert_eq!(
        codec::feed(&mut c, &range(u16::MAX, down), 0.0, 0.0),
        Fed::Rejected(Rejection::NonFinite)
    );
    assert_eq!(codec::feed(&mut c, &range(100, down), 0.0, 0.0), Fed::Sample);
    let up = MavSensorOrientation::MAV_SENSOR_ROTATION_PITCH_90;
    assert_eq!(codec::feed(&mut c, &range(250, up), 0.0, 0.0), Fed::Sample);
    assert_eq!(c.sensors().range_up.as_ref().unwrap().value.range_m, 2.5);
    // a scan of 3 bins (the rest unknown), a zero increment, an unknown frame
    let MavMessage::OBSTACLE_DISTANCE(mut m) = scan_msg(MavFrame::MAV_FRAME_BODY_FRD) else {
        unreachable!()
    };
    let full = m.clone();
    m.distances[3..].fill(u16::MAX);
    assert_eq!(
        codec::feed(&mut c, &MavMessage::OBSTACLE_DISTANCE(m), 0.0, 0.0),
        Fed::Rejected(Rejection::ShortScan)
    );
    let mut z = full.clone();
    z.increment = 0;
    assert!(matches!(
        codec::feed(&mut c, &MavMessage::OBSTACLE_DISTANCE(z), 0.0, 0.0),
        Fed::Rejected(_)
    ));
    let mut f = full;
    f.frame = MavFrame::MAV_FRAME_LOCAL_FRD;
    assert!(matches!(
        codec::feed(&mut c, &MavMessage::OBSTACLE_DISTANCE(f), 0.0, 0.0),
        Fed::Rejected(_)
    ));
    assert!(c.sensors().scan.is_none());
    assert_eq!(c.sensors().rejected(Sensor::Scan), 3);
    assert_eq!(c.sensors().rejected(Sensor::RangeDown), 2);
}

#[test]
fn autopilot_modes_and_masks() {
    let hb = |custom_mode, armed: bool| HEARTBEAT_DATA {
        custom_mode,
        base_mode: if armed {
            MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED
        } else {
            MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        },
        ..HEARTBEAT_DATA::DEFAULT
    };
    assert_eq!(
        codec::armed_and_offboard(&hb(6 << 16, true), Autopilot::Px4),
        (true, true)
    );
    assert_eq!(
        codec::armed_and_offboard(&hb(3 << 16, true), Autopilot::Px4),
        (true, false)
    );
    assert_eq!(
        codec::armed_and_offboard(&hb(20, false), Autopilot::Ardupilot),
        (false, true)
    );
    assert_eq!(
        codec::armed_and_offboard(&hb(4, true), Autopilot::Ardupilot),
        (true, false)
    );
    assert_eq!(codec::type_mask(Autopilot::Px4).bits(), 3);
    assert_eq!(codec::type_mask(Autopilot::Ardupilot).bits(), 7);
    let t = AttitudeTarget {
        roll_rad: 0.1,
        pitch_rad: 0.2,
        yaw_rad: 0.5,
        yaw_rate_radps: 0.3,
        thrust: 1.7,
    };
    for (ap, rate) in [(Autopilot::Px4, -0.3f32), (Autopilot::Ardupilot, 0.0)] {
        let MavMessage::SET_ATTITUDE_TARGET(m) = codec::set_attitude_target(&t, ap, 10, 1, 1) else {
            unreachable!()
        };
        assert_eq!(
            m.body_yaw_rate, rate,
            "{ap:?}: yaw rate clockwise (FRD), or zero when ignored"
        );
        assert_eq!(m.thrust, 1.0, "clamped");
        assert!(!m
            .type_mask
            .contains(AttitudeTargetTypemask::ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE));
        let q = m.q.map(f64::from);
        let (r, p, y) = quaternion_to_euler(q);
        assert!((r - 0.1).abs() < 1e-6 && (p + 0.2).abs() < 1e-6 && (y + 0.5).abs() < 1e-6);
    }
}

#[test]
fn mission_commands() {
    let cmd = |command, param1| COMMAND_LONG_DATA {
        command,
        param1,
        ..COMMAND_LONG_DATA::DEFAULT
    };
    assert_eq!(
        codec::mission_event(&cmd(MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH, 0.0)),
        Some(MissionEvent::Return)
    );
    assert_eq!(
        codec::mission_event(&cmd(MavCmd::MAV_CMD_NAV_LAND, 0.0)),
        Some(MissionEvent::Land)
    );
    assert_eq!(
        codec::mission_event(&cmd(MavCmd::MAV_CMD_NAV_LOITER_UNLIM, 0.0)),
        Some(MissionEvent::Hold)
    );
    assert_eq!(
        codec::mission_event(&cmd(MavCmd::MAV_CMD_DO_PAUSE_CONTINUE, 1.0)),
        Some(MissionEvent::Cruise)
    );
    assert_eq!(
        codec::mission_event(&cmd(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, 1.0)),
        None
    );
}
