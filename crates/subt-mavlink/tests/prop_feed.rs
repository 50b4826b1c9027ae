//! MAVLink into the onboard core under bad input (`subt_mavlink::codec::feed`, the path of
//! every message `subt fly` receives): arbitrary payloads of the messages the codec reads
//! (decoded with `Message::parse`, so NaN and garbage reach the fields) and structured
//! messages with hostile fields (scans with any increment, offset, limits and bins; ranges;
//! attitudes), steps in between: no panic, every setpoint finite, every command inside the
//! OCP's input box. `PROPTEST_CASES` raises the case count.

use mavlink::dialects::common::{
    MavDistanceSensor, MavFrame, MavMessage, MavSensorOrientation, ATTITUDE_DATA, DISTANCE_SENSOR_DATA,
    LOCAL_POSITION_NED_DATA, OBSTACLE_DISTANCE_DATA,
};
use mavlink::{MavlinkVersion, Message};
use proptest::prelude::*;
use subt_core::solver::SolverBackend;
use subt_core::Settings;
use subt_mavlink::codec;
use subt_onboard::{MissionEvent, Onboard, OnboardSettings, VelocitySource};

#[path = "../../subt-onboard/tests/prop_support/mod.rs"]
mod prop_support;
use prop_support::{check_step, config, wild32};

/// The messages `codec` reads: HEARTBEAT, SCALED_IMU, ATTITUDE, LOCAL_POSITION_NED,
/// COMMAND_LONG, OPTICAL_FLOW, HIGHRES_IMU, OPTICAL_FLOW_RAD, DISTANCE_SENSOR,
/// OBSTACLE_DISTANCE, ODOMETRY.
const IDS: [u32; 11] = [0, 26, 30, 32, 76, 100, 105, 106, 132, 330, 331];

fn raw() -> impl Strategy<Value = Option<MavMessage>> {
    (
        prop::sample::select(&IDS[..]),
        prop::collection::vec(any::<u8>(), 0..260),
    )
        .prop_map(|(id, payload)| MavMessage::parse(MavlinkVersion::V2, id, &payload).ok())
}

fn frame() -> impl Strategy<Value = MavFrame> {
    prop::sample::select(vec![
        MavFrame::MAV_FRAME_BODY_FRD,
        MavFrame::MAV_FRAME_LOCAL_NED,
        MavFrame::MAV_FRAME_GLOBAL,
        MavFrame::MAV_FRAME_LOCAL_ENU,
    ])
}

fn scan() -> impl Strategy<Value = MavMessage> {
    (
        prop::collection::vec(
            prop_oneof![0u16..1500, Just(u16::MAX), Just(0u16), any::<u16>()],
            72,
        ),
        (
            any::<u16>(),
            any::<u16>(),
            prop_oneof![Just(10u16), any::<u16>()],
            prop_oneof![Just(1200u16), any::<u16>()],
        ),
        (
            prop_oneof![Just(5u8), any::<u8>()],
            prop_oneof![Just(0.0f32), wild32(0.1, 10.0)],
            wild32(-180.0, 180.0),
        ),
        frame(),
    )
        .prop_map(
            |(d, (_, _, min_distance, max_distance), (increment, increment_f, angle_offset), frame)| {
                let mut distances = [0u16; 72];
                distances.copy_from_slice(&d);
                MavMessage::OBSTACLE_DISTANCE(OBSTACLE_DISTANCE_DATA {
                    time_usec: 0,
                    distances,
                    min_distance,
                    max_distance,
                    sensor_type: MavDistanceSensor::MAV_DISTANCE_SENSOR_LASER,
                    increment,
                    increment_f,
                    angle_offset,
                    frame,
                })
            },
        )
}

fn range() -> impl Strategy<Value = MavMessage> {
    (
        any::<u16>(),
        any::<u16>(),
        prop_oneof![50u16..300, any::<u16>()],
        prop::sample::select(vec![
            MavSensorOrientation::MAV_SENSOR_ROTATION_PITCH_270,
            MavSensorOrientation::MAV_SENSOR_ROTATION_PITCH_90,
            MavSensorOrientation::MAV_SENSOR_ROTATION_NONE,
        ]),
    )
        .prop_map(|(min_distance, max_distance, current_distance, orientation)| {
            MavMessage::DISTANCE_SENSOR(DISTANCE_SENSOR_DATA {
                min_distance,
                max_distance,
                current_distance,
                orientation,
                ..DISTANCE_SENSOR_DATA::DEFAULT
            })
        })
}

fn attitude() -> impl Strategy<Value = MavMessage> {
    [
        wild32(-0.5, 0.5),
        wild32(-0.5, 0.5),
        wild32(-3.2, 3.2),
        wild32(-1.0, 1.0),
        wild32(-1.0, 1.0),
        wild32(-1.0, 1.0),
    ]
    .prop_map(|[roll, pitch, yaw, rollspeed, pitchspeed, yawspeed]| {
        MavMessage::ATTITUDE(ATTITUDE_DATA {
            time_boot_ms: 0,
            roll,
            pitch,
            yaw,
            rollspeed,
            pitchspeed,
            yawspeed,
        })
    })
}

/// A plausible attitude, NED velocity and downward range (a healthy state, so that the
/// hostile messages between meet a running NMPC).
fn healthy(core: &mut Onboard, t_s: f64) {
    let att = MavMessage::ATTITUDE(ATTITUDE_DATA {
        roll: 0.02,
        pitch: -0.03,
        yaw: 0.3,
        ..ATTITUDE_DATA::DEFAULT
    });
    let vel = MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
        vx: 0.4,
        vy: 0.1,
        ..LOCAL_POSITION_NED_DATA::DEFAULT
    });
    let down = MavMessage::DISTANCE_SENSOR(DISTANCE_SENSOR_DATA {
        min_distance: 5,
        max_distance: 1200,
        current_distance: 100,
        orientation: MavSensorOrientation::MAV_SENSOR_ROTATION_PITCH_270,
        ..DISTANCE_SENSOR_DATA::DEFAULT
    });
    for m in [att, vel, down] {
        let _ = codec::feed(core, &m, t_s, 0.3);
    }
    // the EKF source's IMU and flow, straight into the core
    let _ = core.on_imu(
        subt_onboard::Imu {
            gyro_rps: [0.0; 3],
            accel_mps2: [0.0, 0.0, 9.81],
        },
        t_s,
    );
    let _ = core.on_flow(
        subt_onboard::Flow {
            v_body_mps: [0.4, 0.1],
        },
        t_s,
    );
}

fn message() -> impl Strategy<Value = Option<MavMessage>> {
    prop_oneof![
        4 => raw(),
        2 => scan().prop_map(Some),
        2 => range().prop_map(Some),
        2 => attitude().prop_map(Some),
        3 => Just(None), // a control step
    ]
}

proptest! {
    #![proptest_config(config(48))]

    #[test]
    fn every_command_is_finite_and_in_the_box(
        ekf in any::<bool>(),
        stream in prop::collection::vec((message(), wild32(-3.2, 3.2), 0u8..10, any::<bool>()), 1..80),
    ) {
        let mut s = Settings::default();
        s.solver.backend = SolverBackend::Sqp;
        let mut o = OnboardSettings::default();
        if ekf {
            o.velocity_source = VelocitySource::Ekf;
        }
        let mut core = Onboard::new(&s, &o).unwrap();
        core.event(MissionEvent::Engaged(true));
        let mut t_s = 0.0;
        let mut nmpc = 0;
        for (msg, yaw, dt, fresh) in &stream {
            t_s += 0.01 * f64::from(*dt);
            if *fresh {
                healthy(&mut core, t_s);
            }
            match msg {
                Some(MavMessage::COMMAND_LONG(c)) => {
                    if let Some(e) = codec::mission_event(c) {
                        core.event(e);
                    }
                }
                Some(m) => {
                    let _ = codec::feed(&mut core, m, t_s, f64::from(*yaw));
                }
                None => {
                    let out = core.step(t_s);
                    check_step(&out, &s, core.settings())?;
                    nmpc += usize::from(out.row.solver_status != "none");
                }
            }
        }
        if std::env::var_os("PROP_STATS").is_some() {
            println!("NMPC ran in {nmpc} steps of {}", stream.len());
        }
    }
}
