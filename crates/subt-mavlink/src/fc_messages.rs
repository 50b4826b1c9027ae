//! The messages a flight controller sends from its vehicle, built from core-frame samples
//! through [`crate::frames`], for the simulator playing PX4 or ArduCopter
//! (`crates/subt-mavlink/src/autopilot_sim.rs` applies the setpoints;
//! `crates/subt-cli/src/sim_link.rs` sends these at each sensor's rate). Every message is
//! stamped with the flight controller's time `t_s` (`time_boot_ms` / `time_usec`), which
//! `subt fly --lockstep` steps on (`crates/subt-mavlink/src/lockstep.rs`).

use mavlink::dialects::common::{
    HighresImuUpdatedFlags, MavDistanceSensor, MavFrame, MavMessage, MavSensorOrientation, ATTITUDE_DATA,
    DISTANCE_SENSOR_DATA, HIGHRES_IMU_DATA, LOCAL_POSITION_NED_DATA, OBSTACLE_DISTANCE_DATA,
    OPTICAL_FLOW_RAD_DATA,
};
use subt_core::perception::RangeReading;
use subt_onboard::{Attitude, Imu};

use crate::frames;

/// `t_s` [s] -> `time_boot_ms`.
pub fn boot_ms(t_s: f64) -> u32 {
    (t_s * 1000.0).round().max(0.0) as u32
}

/// `t_s` [s] -> `time_usec`.
pub fn boot_us(t_s: f64) -> u64 {
    (t_s * 1e6).round().max(0.0) as u64
}

/// ATTITUDE from the autopilot's attitude estimate (core frame).
pub fn attitude(t_s: f64, a: &Attitude) -> MavMessage {
    let (roll, pitch, yaw, w) = frames::attitude_to_ned(a);
    MavMessage::ATTITUDE(ATTITUDE_DATA {
        time_boot_ms: boot_ms(t_s),
        roll: roll as f32,
        pitch: pitch as f32,
        yaw: yaw as f32,
        rollspeed: w[0] as f32,
        pitchspeed: w[1] as f32,
        yawspeed: w[2] as f32,
    })
}

/// HIGHRES_IMU from one IMU sample (core FLU: gyro, specific force `+g` up at rest).
pub fn highres_imu(t_s: f64, imu: &Imu) -> MavMessage {
    let gyro = frames::flu_to_frd(imu.gyro_radps);
    let acc = frames::flu_to_frd(imu.accel_mps2);
    MavMessage::HIGHRES_IMU(HIGHRES_IMU_DATA {
        time_usec: boot_us(t_s),
        xacc: acc[0] as f32,
        yacc: acc[1] as f32,
        zacc: acc[2] as f32,
        xgyro: gyro[0] as f32,
        ygyro: gyro[1] as f32,
        zgyro: gyro[2] as f32,
        fields_updated: HighresImuUpdatedFlags::from_bits_truncate(0x3f),
        ..HIGHRES_IMU_DATA::default()
    })
}

/// DISTANCE_SENSOR (orientation 24 = up, 25 = down) from a range reading: cm; a NaN reading
/// is `65535` (unknown), a no-return (`inf` or beyond the maximum) is `max + 1`.
pub fn distance_sensor(t_s: f64, r: &RangeReading, up: bool) -> MavMessage {
    let cm = |m: f64| (m * 100.0).round().clamp(0.0, 65534.0) as u16;
    let max = cm(r.range_max_m);
    let current = if r.range_m.is_nan() {
        u16::MAX
    } else if r.range_m >= r.range_max_m {
        max.saturating_add(1).min(65534)
    } else {
        cm(r.range_m)
    };
    MavMessage::DISTANCE_SENSOR(DISTANCE_SENSOR_DATA {
        time_boot_ms: boot_ms(t_s),
        min_distance: cm(r.range_min_m),
        max_distance: max,
        current_distance: current,
        mavtype: MavDistanceSensor::MAV_DISTANCE_SENSOR_LASER,
        id: u8::from(up),
        orientation: if up {
            MavSensorOrientation::MAV_SENSOR_ROTATION_PITCH_90
        } else {
            MavSensorOrientation::MAV_SENSOR_ROTATION_PITCH_270
        },
        covariance: 0,
        ..DISTANCE_SENSOR_DATA::default()
    })
}

/// LOCAL_POSITION_NED from the autopilot's estimate: no x-y position (NaN), height above
/// the floor as `-z`, the velocity (z-up world frame, x north) in NED.
pub fn local_position_ned(t_s: f64, height_m: f64, v_world_zup_mps: [f64; 3]) -> MavMessage {
    let v = frames::world_zup_to_ned(v_world_zup_mps);
    MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
        time_boot_ms: boot_ms(t_s),
        x: f32::NAN,
        y: f32::NAN,
        z: (-height_m) as f32,
        vx: v[0] as f32,
        vy: v[1] as f32,
        vz: v[2] as f32,
    })
}

/// OPTICAL_FLOW_RAD from a body velocity (FLU, x forward, y left) over `integration_s` at
/// `distance_m`, gyro-compensated (the inverse of the reading in `codec::feed`: motion along
/// +x is positive flow about y, motion to the left positive flow about x).
pub fn optical_flow_rad(t_s: f64, integration_s: f64, v_body_mps: [f64; 2], distance_m: f64) -> MavMessage {
    let k = integration_s / distance_m;
    MavMessage::OPTICAL_FLOW_RAD(OPTICAL_FLOW_RAD_DATA {
        time_usec: boot_us(t_s),
        integration_time_us: (integration_s * 1e6).round() as u32,
        integrated_x: (v_body_mps[1] * k) as f32,
        integrated_y: (v_body_mps[0] * k) as f32,
        distance: distance_m as f32,
        quality: 255,
        ..OPTICAL_FLOW_RAD_DATA::default()
    })
}

/// OBSTACLE_DISTANCE (BODY_FRD, 72 bins of 5 deg clockwise from forward, cm, `max + 1` =
/// clear) from a core scan (CCW).
pub fn obstacle_distance(
    t_s: f64,
    angle_min_rad: f64,
    angle_increment_rad: f64,
    ranges_m: &[f64],
    range_min_m: f64,
    range_max_m: f64,
) -> MavMessage {
    let min_cm = (range_min_m * 100.0).round().clamp(0.0, 65533.0) as u16;
    let max_cm = (range_max_m * 100.0).round().clamp(1.0, 65533.0) as u16;
    let mut distances = [u16::MAX; frames::OBSTACLE_BINS];
    frames::obstacle_bins_cm(
        angle_min_rad,
        angle_increment_rad,
        ranges_m,
        min_cm,
        max_cm,
        &mut distances,
    );
    MavMessage::OBSTACLE_DISTANCE(OBSTACLE_DISTANCE_DATA {
        time_usec: boot_us(t_s),
        distances,
        min_distance: min_cm,
        max_distance: max_cm,
        sensor_type: MavDistanceSensor::MAV_DISTANCE_SENSOR_LASER,
        increment: frames::OBSTACLE_INCREMENT_DEG as u8,
        increment_f: frames::OBSTACLE_INCREMENT_DEG as f32,
        angle_offset: 0.0,
        frame: MavFrame::MAV_FRAME_BODY_FRD,
    })
}
