//! ROS 2 messages into the onboard core, as `subt node` receives them: arbitrary bytes
//! decoded as CDR (`subt_ros2::bag::cdr::decode`, the node's and the bag reader's format) to
//! `LaserScan`, `Range`, `Imu`, `TwistStamped`, `String` (commands) or `mavros_msgs/State`,
//! converted by `subt_ros2::convert` and handed to the core the way the node's `drain` does,
//! steps in between: no panic, every command finite and inside the OCP's box.
#![no_main]

use libfuzzer_sys::arbitrary::Unstructured;
use libfuzzer_sys::fuzz_target;
use subt_onboard::{Engagement, Onboard};
use subt_ros2::bag::cdr::decode;
use subt_ros2::convert;
use subt_ros2::msg::{Imu, LaserScan, MavrosState, RangeHumble, StringMsg, TwistStamped};
use subt_ros2::node::{command_event, state_engaged};

fuzz_target!(|data: &[u8]| {
    let mut u = Unstructured::new(data);
    let Ok((settings, onboard)) = subt_fuzz::settings(&mut u) else {
        return;
    };
    let mut core = Onboard::new(&settings, &onboard).expect("default settings are valid");
    let mut engagement = Engagement::new(1.0);
    let modes = ["OFFBOARD".to_string()];
    let (mut t_s, mut steps) = (0.0, 0);
    while !u.is_empty() && steps < 64 {
        let Ok(kind) = u.int_in_range(0u8..=8) else { break };
        if kind == 8 {
            subt_fuzz::healthy(&mut core, t_s);
            continue;
        }
        let len = u.int_in_range(0usize..=4096).unwrap_or(0);
        let Ok(bytes) = u.bytes(len.min(u.len())) else {
            break;
        };
        t_s += 0.01 * f64::from(u.int_in_range(0u8..=10).unwrap_or(5));
        match kind {
            0 => {
                if let Ok(m) = decode::<LaserScan>(bytes) {
                    let _ = core.on_scan(
                        convert::scan_header(&m),
                        m.ranges.iter().map(|r| f64::from(*r)),
                        t_s,
                    );
                }
            }
            1 | 2 => {
                if let Ok(r) = decode::<RangeHumble>(bytes) {
                    let reading = convert::range_reading(r.range, r.min_range, r.max_range);
                    let _ = if kind == 1 {
                        core.on_range_up(reading, t_s)
                    } else {
                        core.on_range_down(reading, t_s)
                    };
                }
            }
            3 => {
                if let Ok(m) = decode::<Imu>(bytes) {
                    if let Some(a) = convert::attitude_from_imu(&m) {
                        let _ = core.on_attitude(a, t_s);
                    }
                    let _ = core.on_imu(convert::imu_sample(&m), t_s);
                }
            }
            4 => {
                if let Ok(m) = decode::<TwistStamped>(bytes) {
                    let (roll, pitch) = core
                        .sensors()
                        .attitude
                        .as_ref()
                        .map_or((f64::NAN, f64::NAN), |a| (a.value.roll_rad, a.value.pitch_rad));
                    let v = convert::velocity_heading_from_body(m.twist.linear.to_array(), roll, pitch);
                    let _ = core.on_velocity(v, t_s);
                }
            }
            5 => {
                if let Some(e) = decode::<StringMsg>(bytes)
                    .ok()
                    .and_then(|m| command_event(&m.data))
                {
                    core.event(e);
                }
            }
            6 => {
                if let Ok(m) = decode::<MavrosState>(bytes) {
                    if let Some(e) = engagement.report(state_engaged(&m, &modes), t_s) {
                        core.event(e);
                    }
                }
            }
            _ => {
                let out = core.step(t_s);
                subt_fuzz::check_step(&out, &settings, core.settings());
                steps += 1;
            }
        }
    }
});
