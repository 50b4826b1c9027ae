//! Lockstep between the simulator playing the flight controller
//! (`crates/subt-cli/src/sim_link.rs`) and `subt fly --lockstep` (`flight.rs`): the flight
//! controller sends the sensor messages of one control period, each stamped with its
//! simulated time (`time_boot_ms` / `time_usec`), then a SYSTEM_TIME whose `time_boot_ms`
//! is the period's end (the *tick*), and waits for the SET_ATTITUDE_TARGET with that
//! `time_boot_ms`. The navigator steps on each tick, at the tick's time, instead of on its
//! wall clock: the flight is as fast as both sides compute and does not depend on the
//! scheduler. (A real PX4 also sends SYSTEM_TIME, about once a second: lockstep is for the
//! simulator only.)

use mavlink::dialects::common::{MavMessage, SYSTEM_TIME_DATA};

/// The tick that ends the control period at `time_boot_ms`.
pub fn tick(time_boot_ms: u32) -> MavMessage {
    MavMessage::SYSTEM_TIME(SYSTEM_TIME_DATA {
        time_unix_usec: 0,
        time_boot_ms,
    })
}

/// The time [s] of a tick, if `msg` is one.
pub fn tick_time_s(msg: &MavMessage) -> Option<f64> {
    match msg {
        MavMessage::SYSTEM_TIME(m) => Some(f64::from(m.time_boot_ms) / 1000.0),
        _ => None,
    }
}

/// The flight controller's time stamp [s] of a sensor message (`None`: it has none).
pub fn message_time_s(msg: &MavMessage) -> Option<f64> {
    let ms = |t: u32| f64::from(t) / 1000.0;
    let us = |t: u64| t as f64 / 1e6;
    match msg {
        MavMessage::ATTITUDE(m) => Some(ms(m.time_boot_ms)),
        MavMessage::HIGHRES_IMU(m) => Some(us(m.time_usec)),
        MavMessage::SCALED_IMU(m) => Some(ms(m.time_boot_ms)),
        MavMessage::LOCAL_POSITION_NED(m) => Some(ms(m.time_boot_ms)),
        MavMessage::DISTANCE_SENSOR(m) => Some(ms(m.time_boot_ms)),
        MavMessage::OPTICAL_FLOW_RAD(m) => Some(us(m.time_usec)),
        MavMessage::OBSTACLE_DISTANCE(m) => Some(us(m.time_usec)),
        _ => None,
    }
}

/// Whether a SET_ATTITUDE_TARGET's `time_boot_ms` answers the tick at `tick_ms` (the
/// navigator may round the tick's time down by a millisecond).
pub fn answers(setpoint_ms: u32, tick_ms: u32) -> bool {
    setpoint_ms.abs_diff(tick_ms) <= 1
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fc_messages::{boot_ms, highres_imu};

    #[test]
    fn ticks_and_stamps_round_trip() {
        let t = 12.35;
        assert_eq!(tick_time_s(&tick(boot_ms(t))), Some(12.35));
        let imu = subt_onboard::Imu {
            gyro_radps: [0.0; 3],
            accel_mps2: [0.0, 0.0, 9.81],
        };
        assert!((message_time_s(&highres_imu(t, &imu)).unwrap() - t).abs() < 1e-9);
        assert!(answers(12349, 12350) && !answers(12348, 12350));
    }
}
